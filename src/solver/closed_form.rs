//! The closed-form motion for constant F0 and k (docs/physics.md, motion), in forms
//! that stay accurate in the limits k -> 0 (no inertial term), F0 -> 0 (no
//! strength) and v0 >> alpha = sqrt(F0/k).
//!
//! With omega = sqrt(F0 k)/m and tau = tan(omega t)/(omega t):
//! ```text
//! v(t) = (v0 - (F0/m) t tau) / (1 + v0 (k/m) t tau)
//! L(t) = m (v0^2 - v^2) / (2 (F0 + k v^2)) * ln(1 + x)/x,   x = k (v0^2 - v^2)/(F0 + k v^2)
//! ```
//! which is alpha tan(gamma - alpha beta t) and ln(cos(..)/cos(gamma))/beta of Shaw
//! (2012) eqs. 13-14, rearranged by the tangent subtraction formula.

use super::{sample_times, Final, History, Inertia, Motion, Solver, Stop};
use crate::error::PhysicsError;
use crate::numerics::fastmath;
use crate::numerics::special::{atan_over_x, ln1p_over_x, tan_over_x};
use crate::tolerance::CLOSED_FORM_REL;

fn constant_k(motion: &Motion) -> f64 {
    match motion.inertia() {
        Inertia::Constant(k) => k,
        // Callers check the law first; a linear k is never routed here.
        Inertia::Linear { k0, .. } => k0,
    }
}

/// Lf and tf in closed form.
pub(super) fn final_state(motion: &Motion) -> Final {
    let (m, v0, f0, k) = (
        motion.mass(),
        motion.impact_velocity(),
        motion.strength_force(),
        constant_k(motion),
    );
    Final {
        stop: closed_form_stop(m, v0, f0, k),
        solver: Solver::ClosedForm,
        rel_error: CLOSED_FORM_REL,
        evaluations: 0,
    }
}

/// Lf and tf for mass m, impact speed v0, strength force F0 and inertia k.
#[inline]
pub fn closed_form_stop(m: f64, v0: f64, f0: f64, k: f64) -> Stop {
    if v0 == 0.0 {
        return Stop::At { depth: 0.0, time: 0.0 };
    }
    if f0 == 0.0 {
        return Stop::Never;
    }
    // For v0 >> alpha, ln(1 + x) is taken in pieces so a tiny F0 cannot overflow x.
    let depth = closed_form_depth(m, v0, f0, k).unwrap_or(f64::INFINITY);
    let y = v0 * (k.sqrt() / f0.sqrt());
    let time = if y < 1e15 {
        m * v0 / f0 * atan_over_x(y)
    } else {
        m * y.atan() / (f0.sqrt() * k.sqrt())
    };
    Stop::At { depth, time }
}

/// Lf alone (m) for mass m (kg), impact speed v0 (m/s), strength force F0 (N) and
/// constant inertia k (kg/m): the hot path of Monte Carlo and fitting. `None`
/// if the projectile never stops (F0 = 0). Inputs are not checked: callers pass
/// finite, non-negative values.
#[inline]
pub fn closed_form_depth(m: f64, v0: f64, f0: f64, k: f64) -> Option<f64> {
    DepthKernel::new(m, f0).depth(v0, k)
}

/// Lf for one projectile and target at many speeds and inertias: m/2 and 1/F0
/// are kept, so each depth costs one logarithm and one division that runs
/// beside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthKernel {
    half_mass: f64,
    f0: f64,
    inv_f0: f64,
    /// m/(2 F0), the common paths' factor.
    half_mass_per_f0: f64,
}

impl DepthKernel {
    /// For mass m (kg) and strength force F0 (N).
    #[inline]
    pub fn new(m: f64, f0: f64) -> Self {
        DepthKernel {
            half_mass: 0.5 * m,
            f0,
            inv_f0: 1.0 / f0,
            half_mass_per_f0: 0.5 * m * (1.0 / f0),
        }
    }

    /// Lf (m) in the common case only, from x/v0^2 (with x = k v0^2/F0), as few
    /// instructions as possible: Lf = (m/(2 F0)) ln(1 + x) / (x/v0^2), so the
    /// division runs beside the logarithm. Some when v0 >= 0 and x is in
    /// [1e-4, 1e15), which also implies that v0, k and F0 are finite and
    /// k, F0 > 0; otherwise None, and the caller takes its checked path. The
    /// prepared scene's b0 polynomial gives x/v0^2 directly.
    #[inline(always)]
    pub fn depth_common_x(&self, v0: f64, x_per_v2: f64) -> Option<f64> {
        let v2 = v0 * v0;
        let x = x_per_v2 * v2;
        if (1e-4..1e15).contains(&x) && v0 >= 0.0 {
            // v0^2/x = 1/(x/v0^2): the division waits for the polynomial only.
            Some(ln_1p_mid(x) * (self.half_mass_per_f0 / x_per_v2))
        } else {
            None
        }
    }

    /// [`DepthKernel::depth_common_x`] with the fused-multiply-add logarithm
    /// for x >= 0.5 ([`fastmath::ln_above_1_5_fma`], inlined): for callers
    /// compiled with the `fma` target feature only.
    #[inline(always)]
    pub fn depth_common_x_fma(&self, v0: f64, x_per_v2: f64) -> Option<f64> {
        // 1.5 <= 1 + x < 1e15 (x >= 0.5 is the fused logarithm's domain),
        // tested on the bits: for positive doubles their order is the bits'
        // order, and NaN and negative values fall outside, so one unsigned
        // comparison replaces three floating ones.
        const LO: u64 = 0x3FF8_0000_0000_0000; // 1.5
        const HI: u64 = 0x430C_6BF5_2634_0000; // 1e15

        // 1 + x in one rounding (the fused form is also the more exact), with
        // v0 |v0| for v0^2: the same number for v0 >= 0, and for a negative v0
        // (or -0) 1 + x falls below 1.5, so the range test also refuses it.
        let u = x_per_v2.mul_add(v0 * v0.abs(), 1.0);
        if u.to_bits().wrapping_sub(LO) < HI - LO {
            Some(fastmath::ln_above_1_5_fma(u) * (self.half_mass_per_f0 / x_per_v2))
        } else {
            self.depth_common_x(v0, x_per_v2)
        }
    }

    /// 1/F0 (1/N).
    pub fn inverse_strength_force(&self) -> f64 {
        self.inv_f0
    }

    /// Lf for 1e-4 <= x < 1e15. m/(2k) does not depend on the logarithm, so its
    /// division runs beside it.
    #[inline(always)]
    fn depth_mid(&self, x: f64, k: f64) -> f64 {
        let ln = if x < 0.5 {
            fastmath::ln_1p(x)
        } else {
            // 1 + x is exact to half an ulp here: no correction term is needed,
            // and the table logarithm needs no division. Inlined, it overlaps
            // with the stop time's arctangent when both are wanted (with the C
            // library's logarithm, Lf and tf together take 52 ns against 49).
            fastmath::ln_above_1_5(1.0 + x)
        };
        ln * (self.half_mass / k)
    }

    /// Lf (m) at impact speed v0 (m/s) and inertia k (kg/m); None if F0 = 0 and v0 > 0.
    ///
    /// ```text
    /// Lf = m v0^2 / (2 F0) * ln(1 + x)/x,  x = k v0^2 / F0
    /// ```
    /// Below x = 1e-4 the series of ln(1 + x)/x is used; above, the inlined
    /// [`fastmath`] logarithm (2 ulp); for x >= 1e15 the logarithm is taken in
    /// pieces so a tiny F0 cannot overflow x.
    #[inline]
    pub fn depth(&self, v0: f64, k: f64) -> Option<f64> {
        if self.f0 == 0.0 {
            return (v0 == 0.0).then_some(0.0);
        }
        let v2 = v0 * v0;
        let x = k * v2 * self.inv_f0;
        Some(if x < 1e-4 {
            self.half_mass * v2 * self.inv_f0 * ln1p_over_x(x)
        } else if x < 1e15 {
            self.depth_mid(x, k)
        } else {
            self.half_mass / k * (k.ln() + 2.0 * v0.ln() - self.f0.ln() + (self.f0 / (k * v2)).ln_1p())
        })
    }
}

/// ln(1 + x) for 1e-4 <= x < 1e15, for Lf alone on a processor without FMA
/// (with it, [`DepthKernel::depth_common_x_fma`] runs instead). Below 0.5,
/// where 1 + x loses digits, [`fastmath::ln_1p`] with its correction term.
/// Above, 1 + x is exact to half an ulp and the C library's logarithm is the
/// fastest scalar one without FMA: the prepared Lf took 15.8 ns with it against
/// 20.2 with the portable inlined table logarithm (`benches/physics.rs`, run
/// back to back). The vectorised loops keep [`fastmath`], which the compiler
/// can inline into them.
#[inline(always)]
fn ln_1p_mid(x: f64) -> f64 {
    if x < 0.5 {
        fastmath::ln_1p(x)
    } else {
        (1.0 + x).ln()
    }
}

/// The closed-form motion prepared for many time evaluations: the stop and
/// omega = sqrt(F0 k)/m are computed once, so each state costs one tan and one
/// ln_1p (the inner loop of the history fits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedFormMotion {
    m: f64,
    v0: f64,
    f0: f64,
    k: f64,
    omega: f64,
    stop: Stop,
}

impl ClosedFormMotion {
    /// Mass m (kg), impact speed v0 (m/s), F0 (N), k (kg/m). Inputs are not checked.
    #[inline]
    pub fn new(m: f64, v0: f64, f0: f64, k: f64) -> Self {
        ClosedFormMotion {
            m,
            v0,
            f0,
            k,
            omega: f0.sqrt() * k.sqrt() / m,
            stop: closed_form_stop(m, v0, f0, k),
        }
    }

    /// Lf and tf.
    pub fn stop(&self) -> Stop {
        self.stop
    }

    /// Depth (m) and velocity (m/s) at t; after the stop the projectile rests at Lf.
    #[inline]
    pub fn state(&self, t: f64) -> (f64, f64) {
        if let Stop::At { depth, time } = self.stop {
            if t >= time {
                return (depth, 0.0);
            }
        }
        state_with_omega(self.m, self.v0, self.f0, self.k, self.omega, t.max(0.0))
    }
}

/// Depth (m) and velocity (m/s) at time t for constant F0 (N) and k (kg/m);
/// after the stop (t >= tf) the projectile rests at Lf. Inputs are not checked.
#[inline]
pub fn closed_form_state(m: f64, v0: f64, f0: f64, k: f64, t: f64) -> (f64, f64) {
    ClosedFormMotion::new(m, v0, f0, k).state(t)
}

/// Depth (m) and velocity (m/s) at time t, 0 <= t <= tf.
#[inline]
pub(super) fn state_at(m: f64, v0: f64, f0: f64, k: f64, t: f64) -> (f64, f64) {
    state_with_omega(m, v0, f0, k, f0.sqrt() * k.sqrt() / m, t)
}

#[inline]
fn state_with_omega(m: f64, v0: f64, f0: f64, k: f64, omega: f64, t: f64) -> (f64, f64) {
    let omega_t = omega * t;
    let tau = tan_over_x(omega_t);
    let a = f0 / m * t * tau;
    let b = v0 * (k / m) * t * tau;
    let v = ((v0 - a) / (1.0 + b)).max(0.0);
    let lost = ((a + v0 * b) / (1.0 + b)).min(v0); // v0 - v, without cancellation
    let resisting = f0 + k * v * v;
    if resisting == 0.0 {
        return (v0 * t, v0); // no resistance at all
    }
    let sum = v0 + v;
    let x = k * lost * sum / resisting;
    (m * lost * sum / (2.0 * resisting) * ln1p_over_x(x), v)
}

/// A history in closed form.
pub(super) fn history(motion: &Motion, samples: usize, t_end: Option<f64>) -> Result<History, PhysicsError> {
    let (m, v0, f0, k) = (
        motion.mass(),
        motion.impact_velocity(),
        motion.strength_force(),
        constant_k(motion),
    );
    let stopped = closed_form_stop(m, v0, f0, k);
    let t_last = match (stopped, t_end) {
        (Stop::At { time, .. }, Some(t)) => time.min(t),
        (Stop::At { time, .. }, None) => time,
        (Stop::Never, Some(t)) => t,
        (Stop::Never, None) => return Err(PhysicsError::NeedsEndTime),
    };
    let mut h = History {
        time: Vec::with_capacity(samples),
        depth: Vec::with_capacity(samples),
        velocity: Vec::with_capacity(samples),
        deceleration: Vec::with_capacity(samples),
        solver: Solver::ClosedForm,
        rel_error: CLOSED_FORM_REL,
    };
    for t in sample_times(samples, t_last) {
        // At the stop itself the state is known exactly: (tf, Lf, 0).
        let (l, v) = match stopped {
            Stop::At { depth, time } if t == time => (depth, 0.0),
            _ => state_at(m, v0, f0, k, t),
        };
        h.time.push(t);
        h.depth.push(l);
        h.velocity.push(v);
        h.deceleration.push((f0 + k * v * v) / m);
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_common_paths_equal_the_checked_depth() {
        // The prepared Lf runs `depth_common_x_fma` where the processor has FMA
        // and `depth_common_x` elsewhere: both are checked here on any machine
        // (without FMA, `mul_add` is the library's exact fma).
        let kernel = DepthKernel::new(3.6e-3, 4.7e4);
        let mut n = 0;
        for i in 0..2000 {
            let v0 = 1e-2 * 1.02f64.powi(i);
            let x_per_v2 = 3.0e-6 * (1.0 + 0.3 * (i as f64).sin());
            let k = x_per_v2 * 4.7e4;
            let Some(want) = kernel.depth(v0, k) else {
                panic!("F0 > 0 stops")
            };
            for got in [
                kernel.depth_common_x(v0, x_per_v2),
                kernel.depth_common_x_fma(v0, x_per_v2),
            ] {
                match got {
                    Some(d) => {
                        n += 1;
                        assert!(((d - want) / want).abs() < 8.0 * f64::EPSILON, "v0 {v0}: {d} vs {want}");
                    }
                    None => {
                        let x = x_per_v2 * v0 * v0;
                        assert!(!(1e-4..1e15).contains(&x), "v0 {v0}: x = {x} is in the common range");
                    }
                }
            }
        }
        assert!(n > 1000, "{n} common-path depths checked");
        for v0 in [-1.0, -1e3, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(kernel.depth_common_x_fma(v0, 1e-3), None, "v0 {v0}");
            assert_eq!(kernel.depth_common_x(v0, 1e-3), None, "v0 {v0}");
        }
        for x_per_v2 in [-1e-3, -0.0, f64::NAN, f64::INFINITY] {
            assert_eq!(kernel.depth_common_x_fma(1e3, x_per_v2), None, "x/v0^2 {x_per_v2}");
        }
    }
}
