//! Dormand-Prince 5(4) explicit Runge-Kutta with step-size control, continuous
//! (dense) output of order 4 and location of a terminal event.
//!
//! ## Reference
//! Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19-26; dense output and step
//! control as in Hairer, Norsett & Wanner, *Solving ODEs I* (2nd ed.), II.5 and II.6
//! (code DOPRI5).

use thiserror::Error;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Options of the integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance per step.
    pub rel_tol: f64,
    /// Absolute tolerance per step, per component (in the component's SI unit).
    pub abs_tol: f64,
    /// First trial step (s); `None` picks one from the initial slope.
    pub first_step: Option<f64>,
    /// Maximum number of steps (accepted and rejected).
    pub max_steps: usize,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Dopri5Options {
            rel_tol: crate::tolerance::ODE_DEFAULT_REL,
            abs_tol: 0.0,
            first_step: None,
            max_steps: 100_000,
        }
    }
}

/// Failure of the integration.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Dopri5Error {
    /// The right-hand side returned NaN or an infinity.
    #[error("the ODE right-hand side is not finite at t = {t}")]
    NonFinite {
        /// The time (s) where it is not finite.
        t: f64,
    },
    /// The step budget ran out before the end time or the event.
    #[error("the ODE integrator used its budget of {steps} steps before reaching the end (t = {t})")]
    TooManySteps {
        /// The budget.
        steps: usize,
        /// The time (s) reached.
        t: f64,
    },
    /// The step became too small to make progress.
    #[error("the ODE step size underflowed at t = {t}")]
    StepUnderflow {
        /// The time (s) reached.
        t: f64,
    },
}

/// One accepted step with its dense-output coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Segment<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Step length.
    pub h: f64,
    rcont: [[f64; N]; 5],
}

impl<const N: usize> Dopri5Segment<N> {
    /// The state at `t` in [t0, t0 + h] (4th-order continuous extension).
    pub fn eval(&self, t: f64) -> [f64; N] {
        let theta = (t - self.t0) / self.h;
        let theta1 = 1.0 - theta;
        let r = &self.rcont;
        std::array::from_fn(|i| r[0][i] + theta * (r[1][i] + theta1 * (r[2][i] + theta * (r[3][i] + theta1 * r[4][i]))))
    }
}

/// The integrated trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5Solution<const N: usize> {
    /// Accepted steps, in time order; the last one may extend past `t_end`.
    pub segments: Vec<Dopri5Segment<N>>,
    /// Where the integration ended (the event time, if one occurred).
    pub t_end: f64,
    /// The state at `t_end`.
    pub y_end: [f64; N],
    /// Whether the terminal event ended the integration.
    pub event: bool,
    /// Sum of the absolute local error estimates, per component.
    pub local_error_sum: [f64; N],
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

impl<const N: usize> Dopri5Solution<N> {
    /// The state at `t` (clamped to the integrated interval).
    pub fn at(&self, t: f64) -> [f64; N] {
        if t >= self.t_end {
            return self.y_end;
        }
        let i = self.segments.partition_point(|s| s.t0 <= t).saturating_sub(1);
        self.segments[i].eval(t)
    }
}

/// Dormand-Prince 5(4) integrator for y' = f(t, y), y in R^N.
pub struct Dopri5 {
    options: Dopri5Options,
}

fn axpy<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    std::array::from_fn(|i| y[i] + h * terms.iter().map(|(c, k)| c * k[i]).sum::<f64>())
}

impl Dopri5 {
    /// An integrator with these options.
    pub fn new(options: Dopri5Options) -> Self {
        Dopri5 { options }
    }

    /// Integrates from (t0, y0) until `t_max` or until `event(y)` falls from a
    /// positive value to zero or below, whichever comes first. The event time is
    /// located on the dense output to within a few ulps of the step.
    ///
    /// # Errors
    /// [`Dopri5Error`] if the right-hand side is not finite, the steps run out, or
    /// the step size underflows.
    pub fn integrate<const N: usize, F, G>(
        &self,
        f: F,
        t0: f64,
        y0: [f64; N],
        t_max: f64,
        event: G,
    ) -> Result<Dopri5Solution<N>, Dopri5Error>
    where
        F: Fn(f64, &[f64; N]) -> [f64; N],
        G: Fn(&[f64; N]) -> f64,
    {
        let o = &self.options;
        let scale = |a: &[f64; N], b: &[f64; N], i: usize| o.abs_tol + o.rel_tol * a[i].abs().max(b[i].abs());
        let mut evaluations = 0usize;
        let mut rhs = |t: f64, y: &[f64; N]| -> Result<[f64; N], Dopri5Error> {
            evaluations += 1;
            let k = f(t, y);
            if k.iter().all(|x| x.is_finite()) {
                Ok(k)
            } else {
                Err(Dopri5Error::NonFinite { t })
            }
        };
        let mut t = t0;
        let mut y = y0;
        let mut k1 = rhs(t, &y)?;
        let span = t_max - t0;
        let mut h = match o.first_step {
            Some(h) => h,
            None => {
                // Hairer's first guess: h = 0.01 * |y| / |y'| in the scaled norm.
                let d0 = (0..N).map(|i| (y[i] / scale(&y, &y, i)).powi(2)).sum::<f64>().sqrt();
                let d1 = (0..N).map(|i| (k1[i] / scale(&y, &y, i)).powi(2)).sum::<f64>().sqrt();
                if d0 < 1e-5 || d1 < 1e-5 {
                    1e-6 * span
                } else {
                    0.01 * d0 / d1
                }
            }
        }
        .min(span);
        let mut segments = Vec::new();
        let mut local_error_sum = [0.0; N];
        let (mut accepted, mut rejected) = (0usize, 0usize);
        let mut g_old = event(&y);
        loop {
            if accepted + rejected >= o.max_steps {
                return Err(Dopri5Error::TooManySteps { steps: o.max_steps, t });
            }
            if h.abs() <= 8.0 * f64::EPSILON * t.abs().max(span.abs() * 1e-300) || h == 0.0 {
                return Err(Dopri5Error::StepUnderflow { t });
            }
            let last = t + h >= t_max;
            if last {
                h = t_max - t;
            }
            let k2 = rhs(t + C2 * h, &axpy(&y, h, &[(A21, &k1)]))?;
            let k3 = rhs(t + C3 * h, &axpy(&y, h, &[(A31, &k1), (A32, &k2)]))?;
            let k4 = rhs(t + C4 * h, &axpy(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]))?;
            let k5 = rhs(
                t + C5 * h,
                &axpy(&y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
            )?;
            let k6 = rhs(
                t + h,
                &axpy(&y, h, &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)]),
            )?;
            let y_new = axpy(&y, h, &[(A71, &k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)]);
            let k7 = rhs(t + h, &y_new)?;
            let err_vec: [f64; N] = std::array::from_fn(|i| {
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            });
            let err = ((0..N).map(|i| (err_vec[i] / scale(&y, &y_new, i)).powi(2)).sum::<f64>() / N as f64).sqrt();
            let factor = if err == 0.0 {
                10.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 10.0)
            };
            if err > 1.0 {
                rejected += 1;
                h *= factor.min(1.0);
                continue;
            }
            accepted += 1;
            for (s, e) in local_error_sum.iter_mut().zip(err_vec.iter()) {
                *s += e.abs();
            }
            let r2: [f64; N] = std::array::from_fn(|i| y_new[i] - y[i]);
            let r3: [f64; N] = std::array::from_fn(|i| h * k1[i] - r2[i]);
            let r4: [f64; N] = std::array::from_fn(|i| r2[i] - h * k7[i] - r3[i]);
            let r5: [f64; N] = std::array::from_fn(|i| {
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
            });
            let segment = Dopri5Segment {
                t0: t,
                h,
                rcont: [y, r2, r3, r4, r5],
            };
            segments.push(segment);
            let g_new = event(&y_new);
            if g_old > 0.0 && g_new <= 0.0 {
                let t_event = locate_event(&segment, &event, t, t + h, g_old, g_new);
                let y_event = segment.eval(t_event);
                return Ok(Dopri5Solution {
                    segments,
                    t_end: t_event,
                    y_end: y_event,
                    event: true,
                    local_error_sum,
                    evaluations,
                    accepted,
                    rejected,
                });
            }
            g_old = g_new;
            t += h;
            y = y_new;
            k1 = k7;
            if last {
                return Ok(Dopri5Solution {
                    segments,
                    t_end: t,
                    y_end: y,
                    event: false,
                    local_error_sum,
                    evaluations,
                    accepted,
                    rejected,
                });
            }
            h *= factor;
        }
    }
}

/// Illinois-modified regula falsi for event(segment(t)) = 0 on [a, b].
fn locate_event<const N: usize, G: Fn(&[f64; N]) -> f64>(
    segment: &Dopri5Segment<N>,
    event: &G,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
) -> f64 {
    let mut side = 0i8;
    for _ in 0..200 {
        if gb == 0.0 || (b - a).abs() <= 4.0 * f64::EPSILON * b.abs() {
            break;
        }
        let c = (a * gb - b * ga) / (gb - ga);
        let gc = event(&segment.eval(c));
        if gc > 0.0 {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            gb = gc;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_decay_is_accurate_with_dense_output() {
        let opts = Dopri5Options {
            rel_tol: 1e-10,
            abs_tol: 1e-14,
            ..Default::default()
        };
        let sol = Dopri5::new(opts)
            .integrate(|_, y: &[f64; 1]| [-y[0]], 0.0, [1.0], 5.0, |_| 1.0)
            .unwrap();
        for &t in &[0.1, 0.77, 2.5, 4.999] {
            let y = sol.at(t)[0];
            assert!((y - (-t).exp()).abs() < 1e-9, "t={t} y={y}");
        }
        assert!(!sol.event);
    }

    #[test]
    fn event_is_located_precisely() {
        // y' = -1, y(0) = 1: y hits zero at t = 1.
        let opts = Dopri5Options {
            rel_tol: 1e-10,
            abs_tol: 1e-14,
            ..Default::default()
        };
        let sol = Dopri5::new(opts)
            .integrate(|_, _: &[f64; 1]| [-1.0], 0.0, [1.0], 10.0, |y| y[0])
            .unwrap();
        assert!(sol.event);
        assert!((sol.t_end - 1.0).abs() < 1e-13);
    }

    #[test]
    fn non_finite_rhs_is_an_error() {
        let e = Dopri5::new(Dopri5Options::default())
            .integrate(|_, _: &[f64; 1]| [f64::NAN], 0.0, [1.0], 1.0, |_| 1.0)
            .unwrap_err();
        assert!(matches!(e, Dopri5Error::NonFinite { .. }));
    }
}
