//! Nonlinear regression with a between-shot (random-effects) variance, fitted
//! by restricted maximum likelihood (REML) or maximum likelihood (ML).
//!
//! # Model
//! ```text
//! y_i = mu_i(theta) + eta_i + eps_i,   eta_i ~ N(0, tau_g(i)^2 s_i(theta)^2),   eps_i ~ N(0, w_i)
//! ```
//! `w_i` is the known variance of observation i (its measurement or numerical
//! error), `g(i)` its group (a data source, each with its own `tau`), and `s_i`
//! a scale the mean model gives (1 when the model error is additive in `y`).
//! With `v_i = w_i + tau^2 s_i^2` and `X` the Jacobian of `mu` at `theta`:
//! ```text
//! -2 l_ML   = sum ln v_i + sum r_i^2 / v_i + n ln 2 pi
//! -2 l_REML = -2 l_ML + ln det(X^T V^-1 X) - p ln 2 pi
//! ```
//! For fixed `tau`, `theta` is the weighted least-squares estimate (Gauss-Newton
//! with step halving); `tau` is then profiled group by group with Brent
//! (argmin `BrentOpt`) on `[0, tau_max]`, so an estimate of exactly 0 is
//! reachable. For a nonlinear `mu` the REML term uses `X` at the estimate
//! (the linearisation of Lindstrom and Bates, 1990). The coefficients'
//! covariance is `(X^T V^-1 X)^-1`.
//!
//! ## Reference
//! Harville (1977), J. Am. Stat. Assoc. 72:320-338, for REML;
//! Viechtbauer (2005), J. Educ. Behav. Stat. 30:261-293, for the
//! random-effects meta-regression that this generalises.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;

use super::error::FitError;

/// A mean model `mu(theta)` with its Jacobian and model-error scale.
pub trait MeanModel {
    /// Number of observations.
    fn n(&self) -> usize;
    /// Number of coefficients.
    fn p(&self) -> usize;
    /// Fills `mu` (n), `jac` (n x p, row by row) and `scale` (n) at `theta`.
    /// Returns false when `theta` is outside the model's domain.
    fn eval(&self, theta: &[f64], mu: &mut [f64], jac: &mut [f64], scale: &mut [f64]) -> bool;
}

/// Which likelihood estimates the variances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Likelihood {
    /// Restricted maximum likelihood: unbiased variance with few observations.
    Reml,
    /// Maximum likelihood: comparable across mean models (AIC, BIC).
    Ml,
}

/// The observations of a random-effects fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    /// The observed values.
    pub y: Vec<f64>,
    /// Their known variances (measurement or numerical), >= 0.
    pub known_variance: Vec<f64>,
    /// The group of each observation, 0..groups.
    pub group: Vec<usize>,
    /// Number of groups (each has its own tau).
    pub groups: usize,
}

/// A fitted random-effects model.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomEffectsFit {
    /// Coefficients.
    pub theta: Vec<f64>,
    /// Their covariance, (X^T V^-1 X)^-1.
    pub covariance: DMatrix<f64>,
    /// Between-shot standard deviation of each group (0 for a group with no
    /// observation).
    pub tau: Vec<f64>,
    /// The likelihood the variances were estimated by.
    pub likelihood: Likelihood,
    /// The maximised log-likelihood (of `likelihood`).
    pub log_likelihood: f64,
    /// The ML log-likelihood at these estimates.
    pub log_likelihood_ml: f64,
    /// Residuals y - mu.
    pub residuals: Vec<f64>,
    /// Total variance of each observation, w_i + tau^2 s_i^2.
    pub total_variance: Vec<f64>,
    /// The model-error scale s_i at the estimate.
    pub scale: Vec<f64>,
    /// Jacobian of mu at the estimate (n x p).
    pub jacobian: DMatrix<f64>,
    /// Condition number of V^-1/2 X.
    pub condition: f64,
}

impl RandomEffectsFit {
    /// Sum of squared standardised residuals, sum r_i^2 / v_i (about n - p
    /// when the variances are right).
    pub fn chi2(&self) -> f64 {
        self.residuals
            .iter()
            .zip(&self.total_variance)
            .map(|(r, v)| r * r / v)
            .sum()
    }
}

/// The model's values at one theta: mean, Jacobian (row-major), error scale
/// and total variance of each observation.
struct Work {
    mu: Vec<f64>,
    jac: Vec<f64>,
    scale: Vec<f64>,
    v: Vec<f64>,
}

impl Work {
    fn new(n: usize, p: usize) -> Self {
        Work {
            mu: vec![0.0; n],
            jac: vec![0.0; n * p],
            scale: vec![0.0; n],
            v: vec![0.0; n],
        }
    }
}

/// The current point and a trial point, reused across Gauss-Newton solves.
/// The model's values do not depend on tau, so a solve that starts where the
/// last one ended (`cur_theta`) reuses them.
struct Scratch {
    cur: Work,
    trial: Work,
    theta: Vec<f64>,
    cur_theta: Option<Vec<f64>>,
}

impl Scratch {
    fn new(n: usize, p: usize) -> Self {
        Scratch {
            cur: Work::new(n, p),
            trial: Work::new(n, p),
            theta: vec![0.0; p],
            cur_theta: None,
        }
    }
}

/// One weighted least-squares solution at fixed tau: theta (updated in place)
/// and -2 log-likelihood terms. Returns None when no valid theta is found.
struct Inner {
    sum_ln_v: f64,
    chi2: f64,
    ln_det: f64,
}

fn variances(obs: &Observations, tau: &[f64], scale: &[f64], v: &mut [f64]) {
    for i in 0..obs.y.len() {
        let t = tau[obs.group[i]] * scale[i];
        v[i] = obs.known_variance[i] + t * t;
    }
}

fn cost_at(obs: &Observations, mu: &[f64], v: &[f64]) -> f64 {
    obs.y
        .iter()
        .zip(mu)
        .zip(v)
        .map(|((y, m), v)| (y - m) * (y - m) / v)
        .sum()
}

/// Gauss-Newton at fixed tau, from `theta`; leaves the solution in `theta` and
/// its Jacobian, mean and scale in `w`.
fn weighted_fit(
    model: &dyn MeanModel,
    obs: &Observations,
    tau: &[f64],
    theta: &mut [f64],
    s: &mut Scratch,
) -> Option<Inner> {
    let p = model.p();
    let w = &mut s.cur;
    if s.cur_theta.as_deref() != Some(&*theta) {
        s.cur_theta = None;
        if !model.eval(theta, &mut w.mu, &mut w.jac, &mut w.scale) {
            return None;
        }
        s.cur_theta = Some(theta.to_vec());
    }
    variances(obs, tau, &w.scale, &mut w.v);
    if w.v.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return None;
    }
    let mut cost = cost_at(obs, &w.mu, &w.v);
    for _ in 0..200 {
        // Normal equations (J^T V^-1 J) d = J^T V^-1 r, in a p x p system.
        let a = normal_matrix(p, &s.cur);
        let mut b = DVector::<f64>::zeros(p);
        for (i, vi) in s.cur.v.iter().enumerate() {
            let row = &s.cur.jac[i * p..(i + 1) * p];
            let r = (obs.y[i] - s.cur.mu[i]) / vi;
            for j in 0..p {
                b[j] += row[j] * r;
            }
        }
        let chol = a.clone().cholesky();
        let step = match &chol {
            Some(c) => c.solve(&b),
            None => a.clone().svd(true, true).solve(&b, 1e-14).ok()?,
        };
        // Gauss-Newton's predicted decrease of the cost is b . step; when it is
        // at rounding level the fit has converged, and a line search would
        // only halve a step that cannot lower the cost.
        let predicted = step.dot(&b);
        if predicted <= 1e-12 * (1.0 + cost) {
            return Some(terms(&s.cur, cost, chol));
        }
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for j in 0..p {
                s.theta[j] = theta[j] + lambda * step[j];
            }
            let t = &mut s.trial;
            if model.eval(&s.theta, &mut t.mu, &mut t.jac, &mut t.scale) {
                variances(obs, tau, &t.scale, &mut t.v);
                if t.v.iter().all(|x| *x > 0.0 && x.is_finite()) {
                    let c = cost_at(obs, &t.mu, &t.v);
                    if c.is_finite() && c <= cost {
                        // A full step that was already small leaves a
                        // next one at rounding level (Gauss-Newton converges
                        // about quadratically on these small residuals).
                        let done =
                            cost - c <= 1e-13 * (1.0 + cost) || (lambda == 1.0 && predicted <= 1e-10 * (1.0 + cost));
                        theta.copy_from_slice(&s.theta);
                        std::mem::swap(&mut s.cur, &mut s.trial);
                        if let Some(t) = s.cur_theta.as_mut() {
                            t.copy_from_slice(theta);
                        }
                        cost = c;
                        accepted = true;
                        if done {
                            let chol = normal_matrix(p, &s.cur).cholesky();
                            return Some(terms(&s.cur, cost, chol));
                        }
                        break;
                    }
                }
            }
            lambda *= 0.5;
        }
        if !accepted {
            // No descent along the Gauss-Newton direction: at the optimum to
            // rounding.
            return Some(terms(&s.cur, cost, chol));
        }
    }
    let chol = normal_matrix(p, &s.cur).cholesky();
    Some(terms(&s.cur, cost, chol))
}

/// J^T V^-1 J at `w`.
fn normal_matrix(p: usize, w: &Work) -> DMatrix<f64> {
    let mut a = DMatrix::<f64>::zeros(p, p);
    for (row, vi) in w.jac.chunks_exact(p).zip(&w.v) {
        for j in 0..p {
            let rj = row[j] / vi;
            for k in 0..=j {
                a[(j, k)] += rj * row[k];
            }
        }
    }
    for j in 0..p {
        for k in 0..j {
            a[(k, j)] = a[(j, k)];
        }
    }
    a
}

/// The likelihood terms at `w`, with the Cholesky factor of J^T V^-1 J there
/// (None when it is singular: the REML term is then infinite).
fn terms(w: &Work, chi2: f64, chol: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>) -> Inner {
    let ln_det = match chol {
        Some(c) => 2.0 * c.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::INFINITY,
    };
    Inner {
        sum_ln_v: sum_ln(&w.v),
        chi2,
        ln_det,
    }
}

/// sum ln v_i, with one logarithm per 8 terms: a product of 8 variances stays
/// a normal number unless they are extreme, and then each is taken alone.
fn sum_ln(v: &[f64]) -> f64 {
    v.chunks(8)
        .map(|c| {
            let p: f64 = c.iter().product();
            if p.is_normal() {
                p.ln()
            } else {
                c.iter().map(|x| x.ln()).sum()
            }
        })
        .sum()
}

/// -2 log-likelihood without the 2 pi terms.
fn deviance(inner: &Inner, likelihood: Likelihood) -> f64 {
    let ml = inner.sum_ln_v + inner.chi2;
    match likelihood {
        Likelihood::Ml => ml,
        Likelihood::Reml => ml + inner.ln_det,
    }
}

/// The profile of -2 l over one group's tau, the others held.
#[derive(Clone, Copy)]
struct Profile<'a> {
    model: &'a dyn MeanModel,
    obs: &'a Observations,
    tau: &'a RefCell<Vec<f64>>,
    theta: &'a RefCell<Vec<f64>>,
    scratch: &'a RefCell<Scratch>,
    group: usize,
    likelihood: Likelihood,
}

impl Profile<'_> {
    fn at(&self, t: f64) -> f64 {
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
fn newton_tau(profile: Profile<'_>, start: f64, tau_max: f64) -> Option<(f64, f64)> {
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
fn polish(profile: Profile<'_>, (mut t, mut cost): (f64, f64), tau_max: f64) -> (f64, f64) {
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
fn brent(profile: Profile<'_>, lo: f64, hi: f64) -> Result<(f64, f64), FitError> {
    let result = Executor::new(profile, BrentOpt::new(lo, hi).set_tolerance(1e-6, 1e-10))
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| FitError::Optimiser(e.to_string()))?;
    Ok((
        result.state.get_best_param().copied().unwrap_or(lo),
        result.state.get_best_cost(),
    ))
}

/// Fits `model` to `obs` from `theta0`, estimating each group's tau by
/// `likelihood`.
///
/// # Errors
/// [`FitError::TooLittleData`] with no degree of freedom left;
/// [`FitError::Degenerate`] when the mean model has no valid solution or its
/// coefficients are not determined.
pub fn fit_random_effects(
    model: &dyn MeanModel,
    obs: &Observations,
    theta0: &[f64],
    likelihood: Likelihood,
) -> Result<RandomEffectsFit, FitError> {
    fit_random_effects_near(model, obs, theta0, likelihood, None)
}

/// [`fit_random_effects`], searching each group's tau first near `tau_hint`
/// (0.5 to 1.2 times it: where an ML tau lies given the REML one), and over
/// the whole range only when the optimum is at an end of that bracket.
///
/// # Errors
/// As [`fit_random_effects`].
pub fn fit_random_effects_near(
    model: &dyn MeanModel,
    obs: &Observations,
    theta0: &[f64],
    likelihood: Likelihood,
    tau_hint: Option<&[f64]>,
) -> Result<RandomEffectsFit, FitError> {
    let (n, p) = (model.n(), model.p());
    let used: Vec<usize> = (0..obs.groups).filter(|g| obs.group.contains(g)).collect();
    if n < p + used.len() {
        return Err(FitError::TooLittleData {
            what: format!(
                "a fit with {p} coefficient(s) and {} model-error term(s): shots",
                used.len()
            ),
            needed: p + used.len(),
            got: n,
        });
    }
    let mut tau = vec![0.0; obs.groups];
    let mut theta = theta0.to_vec();
    let scratch = RefCell::new(Scratch::new(n, p));
    // tau = 0 first: the residuals bound how large tau can be.
    let mut inner = weighted_fit(model, obs, &tau, &mut theta, &mut scratch.borrow_mut())
        .ok_or_else(|| FitError::Degenerate("the model has no valid solution near its starting values".into()))?;
    let spread: f64 = {
        let w = &scratch.borrow().cur;
        let ss: f64 = obs.y.iter().zip(&w.mu).map(|(y, m)| (y - m) * (y - m)).sum();
        let smax = w.scale.iter().copied().fold(0.0, f64::max).max(1e-300);
        ((ss / n as f64).sqrt() / smax).max(1e-9)
    };
    let tau_max = 4.0 * spread + 1e-6;
    // Coordinate-wise profiling: one pass for one group, a few for several.
    let passes = if used.len() > 1 { 6 } else { 1 };
    for _ in 0..passes {
        for &g in &used {
            let (tau_cell, theta_cell) = (RefCell::new(tau.clone()), RefCell::new(theta.clone()));
            let profile = Profile {
                model,
                obs,
                tau: &tau_cell,
                theta: &theta_cell,
                scratch: &scratch,
                group: g,
                likelihood,
            };
            let at_zero = profile.at(0.0);
            let start_theta = profile.theta.borrow().clone();
            let hint = tau_hint
                .and_then(|h| h.get(g).copied())
                .filter(|h| *h > 0.0 && *h < tau_max);
            let (mut best, mut best_cost) = (0.0, f64::INFINITY);
            if used.len() == 1 {
                // Newton from the hint, or from the moment estimate at tau = 0
                // (the mean squared residual beyond the shots' own variance).
                let start = hint.unwrap_or_else(|| {
                    let w = &scratch.borrow().cur;
                    let (mut excess, mut count) = (0.0, 0usize);
                    for i in (0..n).filter(|&i| obs.group[i] == g) {
                        excess +=
                            ((obs.y[i] - w.mu[i]).powi(2) - obs.known_variance[i]) / w.scale[i].powi(2).max(1e-300);
                        count += 1;
                    }
                    (excess / count.max(1) as f64).max((0.05 * spread).powi(2)).sqrt()
                });
                if let Some(found) = newton_tau(profile, start.min(0.5 * tau_max), tau_max) {
                    (best, best_cost) = match likelihood {
                        Likelihood::Ml => found,
                        Likelihood::Reml => polish(profile, found, tau_max),
                    };
                }
            }
            if let (Some(h), false) = (hint, best_cost.is_finite()) {
                let (lo, hi) = (0.5 * h, 1.2 * h);
                (best, best_cost) = brent(profile, lo, hi)?;
                if (best - lo).min(hi - best) <= 1e-3 * (hi - lo) {
                    best_cost = f64::INFINITY;
                }
            }
            if !best_cost.is_finite() {
                (best, best_cost) = brent(profile, 0.0, tau_max)?;
            }
            // A tau that lowers -2 l by less than rounding is no better than 0.
            if at_zero <= best_cost + 1e-9 * (1.0 + at_zero.abs()) || !best_cost.is_finite() {
                tau[g] = 0.0;
                theta = start_theta;
            } else {
                tau[g] = best;
            }
            // The solution at the new tau: the next group's start, and at the
            // end the estimate.
            inner = weighted_fit(model, obs, &tau, &mut theta, &mut scratch.borrow_mut())
                .ok_or_else(|| FitError::Degenerate("the model lost its solution while tau was profiled".into()))?;
        }
    }
    let scratch = scratch.into_inner();
    let (w, v) = (&scratch.cur, &scratch.cur.v);
    let jacobian = DMatrix::from_row_slice(n, p, &w.jac);
    let scaled = DMatrix::from_fn(n, p, |i, j| jacobian[(i, j)] / v[i].sqrt());
    let svd = scaled.clone().svd(false, false);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    if smin.is_nan() || smin <= smax * 1e-13 {
        return Err(FitError::Degenerate(
            "the data do not determine every coefficient (the design is singular)".into(),
        ));
    }
    let covariance = (scaled.transpose() * &scaled)
        .try_inverse()
        .filter(|c| c.iter().all(|x| x.is_finite()))
        .ok_or_else(|| FitError::Degenerate("the coefficients' covariance is singular".into()))?;
    let two_pi = (2.0 * std::f64::consts::PI).ln();
    let log_likelihood_ml = -0.5 * (deviance(&inner, Likelihood::Ml) + n as f64 * two_pi);
    let log_likelihood = match likelihood {
        Likelihood::Ml => log_likelihood_ml,
        Likelihood::Reml => -0.5 * (deviance(&inner, Likelihood::Reml) + (n - p) as f64 * two_pi),
    };
    Ok(RandomEffectsFit {
        residuals: obs.y.iter().zip(&w.mu).map(|(y, m)| y - m).collect(),
        theta,
        covariance,
        tau,
        likelihood,
        log_likelihood,
        log_likelihood_ml,
        total_variance: v.clone(),
        scale: w.scale.clone(),
        jacobian,
        condition: smax / smin,
    })
}

/// The profile-likelihood interval of one group's tau at `level` (the other
/// groups' tau held at their estimates): the taus where -2 l rises by the
/// chi-square(1) quantile. The lower end is 0 when tau = 0 lies inside.
///
/// # Errors
/// As [`fit_random_effects`].
pub fn tau_interval(
    model: &dyn MeanModel,
    obs: &Observations,
    fit: &RandomEffectsFit,
    group: usize,
    level: f64,
) -> Result<(f64, f64), FitError> {
    // chi-square(1) quantile as a squared normal one: the same number, cheaper.
    let q = super::stats::normal_quantile(0.5 + 0.5 * level.clamp(1e-12, 1.0 - 1e-12)).powi(2);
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

/// A linear mean `mu = X theta` with the model error additive in `y`: the
/// random-effects meta-regression.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearMean {
    x: DMatrix<f64>,
}

impl LinearMean {
    /// The design matrix, one row per observation.
    ///
    /// # Errors
    /// [`FitError::Degenerate`] if X has no column or a value that is not finite.
    pub fn new(x: DMatrix<f64>) -> Result<Self, FitError> {
        if x.ncols() == 0 || x.iter().any(|v| !v.is_finite()) {
            return Err(FitError::Degenerate(
                "the design matrix needs a column and finite values".into(),
            ));
        }
        Ok(LinearMean { x })
    }
}

impl MeanModel for LinearMean {
    fn n(&self) -> usize {
        self.x.nrows()
    }

    fn p(&self) -> usize {
        self.x.ncols()
    }

    fn eval(&self, theta: &[f64], mu: &mut [f64], jac: &mut [f64], scale: &mut [f64]) -> bool {
        let p = self.x.ncols();
        for i in 0..self.x.nrows() {
            mu[i] = (0..p).map(|j| self.x[(i, j)] * theta[j]).sum();
            for j in 0..p {
                jac[i * p + j] = self.x[(i, j)];
            }
            scale[i] = 1.0;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
