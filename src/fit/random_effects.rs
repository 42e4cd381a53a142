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

struct Work {
    mu: Vec<f64>,
    jac: Vec<f64>,
    scale: Vec<f64>,
}

impl Work {
    fn new(n: usize, p: usize) -> Self {
        Work {
            mu: vec![0.0; n],
            jac: vec![0.0; n * p],
            scale: vec![0.0; n],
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
    w: &mut Work,
) -> Option<Inner> {
    let (n, p) = (model.n(), model.p());
    let mut v = vec![0.0; n];
    if !model.eval(theta, &mut w.mu, &mut w.jac, &mut w.scale) {
        return None;
    }
    variances(obs, tau, &w.scale, &mut v);
    if v.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return None;
    }
    let mut cost = cost_at(obs, &w.mu, &v);
    let mut trial = vec![0.0; p];
    let mut tw = Work::new(n, p);
    let mut tv = vec![0.0; n];
    for _ in 0..200 {
        // Normal equations (J^T V^-1 J) d = J^T V^-1 r, in a p x p system.
        let mut a = DMatrix::<f64>::zeros(p, p);
        let mut b = DVector::<f64>::zeros(p);
        for (i, vi) in v.iter().enumerate() {
            let row = &w.jac[i * p..(i + 1) * p];
            let r = obs.y[i] - w.mu[i];
            for j in 0..p {
                b[j] += row[j] * r / vi;
                for k in 0..=j {
                    a[(j, k)] += row[j] * row[k] / vi;
                }
            }
        }
        for j in 0..p {
            for k in 0..j {
                a[(k, j)] = a[(j, k)];
            }
        }
        let step = match a.clone().cholesky() {
            Some(c) => c.solve(&b),
            None => a.clone().svd(true, true).solve(&b, 1e-14).ok()?,
        };
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for j in 0..p {
                trial[j] = theta[j] + lambda * step[j];
            }
            if model.eval(&trial, &mut tw.mu, &mut tw.jac, &mut tw.scale) {
                variances(obs, tau, &tw.scale, &mut tv);
                if tv.iter().all(|x| *x > 0.0 && x.is_finite()) {
                    let c = cost_at(obs, &tw.mu, &tv);
                    if c.is_finite() && c <= cost {
                        let done = cost - c <= 1e-13 * (1.0 + cost);
                        theta.copy_from_slice(&trial);
                        std::mem::swap(w, &mut tw);
                        std::mem::swap(&mut v, &mut tv);
                        cost = c;
                        accepted = true;
                        if done {
                            return finish(p, w, &v, cost);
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
            return finish(p, w, &v, cost);
        }
    }
    finish(p, w, &v, cost)
}

fn finish(p: usize, w: &Work, v: &[f64], chi2: f64) -> Option<Inner> {
    let mut a = DMatrix::<f64>::zeros(p, p);
    for (row, vi) in w.jac.chunks_exact(p).zip(v) {
        for j in 0..p {
            for k in 0..p {
                a[(j, k)] += row[j] * row[k] / vi;
            }
        }
    }
    let ln_det = match a.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::INFINITY,
    };
    Some(Inner {
        sum_ln_v: v.iter().map(|x| x.ln()).sum(),
        chi2,
        ln_det,
    })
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
    group: usize,
    likelihood: Likelihood,
}

impl Profile<'_> {
    fn at(&self, t: f64) -> f64 {
        let mut tau = self.tau.borrow_mut();
        tau[self.group] = t.max(0.0);
        let mut theta = self.theta.borrow_mut();
        let mut start = theta.clone();
        let mut w = Work::new(self.model.n(), self.model.p());
        match weighted_fit(self.model, self.obs, &tau, &mut start, &mut w) {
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
    let mut w = Work::new(n, p);
    // tau = 0 first: the residuals bound how large tau can be.
    let mut inner = weighted_fit(model, obs, &tau, &mut theta, &mut w)
        .ok_or_else(|| FitError::Degenerate("the model has no valid solution near its starting values".into()))?;
    let spread: f64 = {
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
                group: g,
                likelihood,
            };
            let at_zero = profile.at(0.0);
            let start_theta = profile.theta.borrow().clone();
            let result = Executor::new(profile, BrentOpt::new(0.0, tau_max).set_tolerance(1e-7, 1e-10))
                .configure(|s| s.max_iters(200))
                .run()
                .map_err(|e| FitError::Optimiser(e.to_string()))?;
            let best = result.state.get_best_param().copied().unwrap_or(0.0);
            let best_cost = result.state.get_best_cost();
            // A tau that lowers -2 l by less than rounding is no better than 0.
            if at_zero <= best_cost + 1e-9 * (1.0 + at_zero.abs()) || !best_cost.is_finite() {
                tau[g] = 0.0;
                theta = start_theta;
            } else {
                tau[g] = best;
            }
            // The solution at the new tau: the next group's start, and at the
            // end the estimate.
            inner = weighted_fit(model, obs, &tau, &mut theta, &mut w)
                .ok_or_else(|| FitError::Degenerate("the model lost its solution while tau was profiled".into()))?;
        }
    }
    let mut v = vec![0.0; n];
    variances(obs, &tau, &w.scale, &mut v);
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
        total_variance: v,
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
    let q = super::stats::chi2_quantile(level, 1.0);
    let (tau_cell, theta_cell) = (RefCell::new(fit.tau.clone()), RefCell::new(fit.theta.clone()));
    let profile = Profile {
        model,
        obs,
        tau: &tau_cell,
        theta: &theta_cell,
        group,
        likelihood: fit.likelihood,
    };
    let tau_hat = fit.tau[group];
    let best = profile.at(tau_hat);
    let excess = |t: f64| profile.at(t) - best - q;
    let lower = if tau_hat == 0.0 || excess(0.0) <= 0.0 {
        0.0
    } else {
        bisect(&excess, 0.0, tau_hat)
    };
    // Walk up until the profile has risen by q, then bisect.
    let mut hi = tau_hat.max(1e-6) * 2.0;
    let mut guard = 0;
    while excess(hi) < 0.0 {
        hi *= 2.0;
        guard += 1;
        if guard > 60 {
            return Ok((lower, f64::INFINITY));
        }
    }
    let upper = bisect(&excess, tau_hat, hi);
    Ok((lower, upper))
}

/// A root of `f` in [a, b] with f(a) and f(b) of opposite signs, to 1e-9 relative.
fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
        } else {
            b = m;
        }
        if (b - a) <= 1e-9 * b.abs().max(1e-300) {
            break;
        }
    }
    0.5 * (a + b)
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
