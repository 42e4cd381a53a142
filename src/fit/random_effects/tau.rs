//! Profiling one group's tau: the deviance as a function of it, Newton's
//! method on tau^2, Brent, and the profile-likelihood interval.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use nalgebra::DMatrix;
use std::cell::RefCell;

use super::weighted::{deviance, normal_matrix, weighted_fit, Scratch};
use super::{Likelihood, MeanModel, Observations, RandomEffectsFit};
use crate::fit::error::FitError;

/// The profile of -2 l over one group's tau, the others held.
#[derive(Clone, Copy)]
pub(super) struct Profile<'a> {
    pub(super) model: &'a dyn MeanModel,
    pub(super) obs: &'a Observations,
    pub(super) tau: &'a RefCell<Vec<f64>>,
    pub(super) theta: &'a RefCell<Vec<f64>>,
    pub(super) scratch: &'a RefCell<Scratch>,
    pub(super) group: usize,
    pub(super) likelihood: Likelihood,
}

impl Profile<'_> {
    pub(super) fn at(&self, t: f64) -> f64 {
        let mut tau = self.tau.borrow_mut();
        tau[self.group] = t.max(0.0);
        let mut theta = self.theta.borrow_mut();
        let mut start = theta.clone();
        let mut scratch = self.scratch.borrow_mut();
        match weighted_fit(self.model, self.obs, &tau, &mut start, &mut scratch) {
            Some(inner) => {
                // Warm start for the next evaluation.
                theta.copy_from_slice(&start);
                deviance(&inner, self.likelihood)
            }
            None => f64::INFINITY,
        }
    }
}

impl CostFunction for Profile<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, t: &f64) -> Result<f64, argmin::core::Error> {
        Ok(self.at(*t))
    }
}

/// The tau of one group by Newton's method on s = tau^2, from `start`. The
/// gradient of the profiled deviance is its partial derivative at the fitted
/// theta (the envelope theorem), so a root is the exact optimum:
///
/// - ML: sum a_i/v_i - sum a_i r_i^2/v_i^2, a_i the squared error scale;
/// - REML adds -tr(H^-1 M), H = J^T V^-1 J, M = J^T diag(a/v^2) J.
///
/// The curvature is the partial one (REML adds -tr(H^-1 M H^-1 M) +
/// 2 tr(H^-1 K), K = J^T diag(a^2/v^3) J). A step to s <= 0 is shortened to a
/// quarter of s. None when the curvature is not positive, an iterate reaches
/// tau_max or it does not converge in 40 steps: the caller then uses Brent.
pub(super) fn newton_tau(profile: Profile<'_>, start: f64, tau_max: f64) -> Option<(f64, f64)> {
    let mut s2 = start * start;
    let p = profile.model.p();
    for _ in 0..40 {
        let cost = profile.at(s2.sqrt());
        if !cost.is_finite() {
            return None;
        }
        let (mut grad, mut curv) = (0.0, 0.0);
        {
            let w = &profile.scratch.borrow().cur;
            let reml = profile.likelihood == Likelihood::Reml;
            let (mut m, mut k) = (DMatrix::<f64>::zeros(p, p), DMatrix::<f64>::zeros(p, p));
            for i in 0..profile.obs.y.len() {
                if profile.obs.group[i] != profile.group {
                    continue;
                }
                let (a, v) = (w.scale[i] * w.scale[i], w.v[i]);
                let r2 = (profile.obs.y[i] - w.mu[i]).powi(2);
                grad += a / v - a * r2 / (v * v);
                curv += -a * a / (v * v) + 2.0 * a * a * r2 / (v * v * v);
                if reml {
                    let row = &w.jac[i * p..(i + 1) * p];
                    for j in 0..p {
                        for l in 0..p {
                            m[(j, l)] += row[j] * row[l] * a / (v * v);
                            k[(j, l)] += row[j] * row[l] * a * a / (v * v * v);
                        }
                    }
                }
            }
            if reml {
                let h = normal_matrix(p, w).cholesky()?;
                let hm = h.solve(&m);
                let hk = h.solve(&k);
                grad -= hm.trace();
                curv += -(&hm * &hm).trace() + 2.0 * hk.trace();
            }
        }
        if !(curv > 0.0 && grad.is_finite()) {
            return None;
        }
        let mut next = s2 - grad / curv;
        if next <= 0.0 {
            next = 0.25 * s2;
        }
        if next.sqrt() >= tau_max {
            return None;
        }
        let done = (next - s2).abs() <= 1e-10 * s2;
        s2 = next;
        if done {
            let t = s2.sqrt();
            return Some((t, profile.at(t)));
        }
    }
    None
}

/// The minimum of the profile itself near a Newton estimate `(t, cost)`.
/// With a nonlinear mean the REML term ln det(J^T V^-1 J) moves with theta,
/// which Newton's gradient leaves out, so its root can sit a little off the
/// profile's minimum. Newton steps on central differences of the profile
/// (step 1e-3 t) close that gap; a step that does not lower the profile ends
/// them, and a profile without positive curvature there falls back to Brent
/// on [0.8 t, 1.25 t].
pub(super) fn polish(profile: Profile<'_>, (mut t, mut cost): (f64, f64), tau_max: f64) -> (f64, f64) {
    for _ in 0..4 {
        let h = 1e-3 * t;
        let (down, up) = (profile.at(t - h), profile.at(t + h));
        let curv = (up - 2.0 * cost + down) / (h * h);
        if curv.is_nan() || curv <= 0.0 {
            return brent(profile, 0.8 * t, (1.25 * t).min(tau_max)).unwrap_or((t, cost));
        }
        let next = (t - (up - down) / (2.0 * h) / curv).clamp(0.5 * t, (2.0 * t).min(tau_max));
        let at_next = profile.at(next);
        if at_next.is_nan() || at_next >= cost {
            return (t, cost);
        }
        let done = (next - t).abs() <= 1e-6 * t;
        (t, cost) = (next, at_next);
        if done {
            break;
        }
    }
    (t, cost)
}

/// The minimum of `profile` on [lo, hi] by Brent's method (argmin `BrentOpt`).
pub(super) fn brent(profile: Profile<'_>, lo: f64, hi: f64) -> Result<(f64, f64), FitError> {
    let result = Executor::new(profile, BrentOpt::new(lo, hi).set_tolerance(1e-6, 1e-10))
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| FitError::Optimiser(e.to_string()))?;
    Ok((
        result.state.get_best_param().copied().unwrap_or(lo),
        result.state.get_best_cost(),
    ))
}

/// The profile-likelihood interval of one group's tau at `level` (the other
/// groups' tau held at their estimates): the taus where -2 l rises by the
/// chi-square(1) quantile. The lower end is 0 when tau = 0 lies inside.
///
/// # Errors
/// As [`super::fit_random_effects`].
pub fn tau_interval(
    model: &dyn MeanModel,
    obs: &Observations,
    fit: &RandomEffectsFit,
    group: usize,
    level: f64,
) -> Result<(f64, f64), FitError> {
    // chi-square(1) quantile as a squared normal one: the same number, cheaper.
    let q = crate::fit::stats::normal_quantile(0.5 + 0.5 * level.clamp(1e-12, 1.0 - 1e-12)).powi(2);
    let (tau_cell, theta_cell) = (RefCell::new(fit.tau.clone()), RefCell::new(fit.theta.clone()));
    let profile = Profile {
        model,
        obs,
        tau: &tau_cell,
        theta: &theta_cell,
        scratch: &RefCell::new(Scratch::new(model.n(), model.p())),
        group,
        likelihood: fit.likelihood,
    };
    let tau_hat = fit.tau[group];
    let best = profile.at(tau_hat);
    // The signed root of the deviance's rise is close to linear in tau, so
    // regula falsi on it converges in a few steps.
    let root_q = q.sqrt();
    let excess = |t: f64| (profile.at(t) - best).max(0.0).sqrt() - root_q;
    let at_zero = if tau_hat == 0.0 { 0.0 } else { excess(0.0) };
    let lower = if tau_hat == 0.0 || at_zero <= 0.0 {
        0.0
    } else {
        bracketed_root(&excess, 0.0, at_zero, tau_hat, -root_q)
    };
    let mut hi = tau_hat.max(1e-6) * 2.0;
    let mut at_hi = excess(hi);
    let mut guard = 0;
    while at_hi < 0.0 {
        hi *= 2.0;
        at_hi = excess(hi);
        guard += 1;
        if guard > 60 {
            return Ok((lower, f64::INFINITY));
        }
    }
    let upper = bracketed_root(&excess, tau_hat, -root_q, hi, at_hi);
    Ok((lower, upper))
}

/// A root of `f` in [a, b], where f(a) = `fa` and f(b) = `fb` have opposite
/// signs, by the Illinois variant of regula falsi: superlinear on smooth
/// profiles, and the bracket always shrinks. It stops when the bracket is 1e-6
/// of the root wide (the interval is quoted to 3 digits) or |f| is below 1e-8.
fn bracketed_root(f: &dyn Fn(f64) -> f64, mut a: f64, mut fa: f64, mut b: f64, mut fb: f64) -> f64 {
    let mut side = 0;
    for _ in 0..100 {
        let mut c = (fa * b - fb * a) / (fa - fb);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if fc.abs() <= 1e-8 {
            return c;
        }
        if (fc < 0.0) == (fb < 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-300) {
            break;
        }
    }
    if fa.abs() < fb.abs() {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::random_effects::{fit_random_effects, Likelihood, MeanModel, Observations};

    /// mu = c0 exp(-c1 x): nonlinear, so the REML term moves with theta.
    struct Decay(Vec<f64>);

    impl MeanModel for Decay {
        fn n(&self) -> usize {
            self.0.len()
        }
        fn p(&self) -> usize {
            2
        }
        fn eval(&self, theta: &[f64], mu: &mut [f64], jac: &mut [f64], scale: &mut [f64]) -> bool {
            for (i, x) in self.0.iter().enumerate() {
                let e = (-theta[1] * x).exp();
                mu[i] = theta[0] * e;
                jac[2 * i] = e;
                jac[2 * i + 1] = -theta[0] * x * e;
                scale[i] = 1.0;
            }
            true
        }
    }

    #[test]
    fn the_reml_tau_is_the_minimum_of_the_profile_brent_sees() {
        let x: Vec<f64> = (0..7).map(|i| 0.3 * f64::from(i)).collect();
        let wiggle = [0.11, -0.07, 0.05, -0.13, 0.09, 0.02, -0.06];
        let y: Vec<f64> = x.iter().zip(wiggle).map(|(x, w)| 2.0 * (-0.8 * x).exp() + w).collect();
        let obs = Observations {
            // Unequal own variances, so the GLS theta moves with tau.
            known_variance: (0..7).map(|i| (0.01 + 0.03 * f64::from(i)).powi(2)).collect(),
            y,
            group: vec![0; 7],
            groups: 1,
        };
        let model = Decay(x);
        let fit = fit_random_effects(&model, &obs, &[1.5, 0.5], Likelihood::Reml).unwrap();
        let tau = fit.tau[0];
        assert!(tau > 0.05, "{tau}");
        let (tau_cell, theta_cell) = (RefCell::new(fit.tau.clone()), RefCell::new(fit.theta.clone()));
        let scratch = RefCell::new(Scratch::new(7, 2));
        let profile = Profile {
            model: &model,
            obs: &obs,
            tau: &tau_cell,
            theta: &theta_cell,
            scratch: &scratch,
            group: 0,
            likelihood: Likelihood::Reml,
        };
        let at = profile.at(tau);
        for f in [0.99, 0.999, 1.001, 1.01] {
            assert!(profile.at(tau * f) >= at - 1e-10, "{f}: {} < {at}", profile.at(tau * f));
        }
        // Brent over the whole range finds the same tau.
        let (t, _) = brent(profile, 0.0, 4.0 * tau).unwrap();
        assert!((t / tau - 1.0).abs() < 1e-4, "Brent {t} against {tau}");
    }
}
