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

//!
//! `weighted` holds the solve at fixed tau and `tau` the profiling of each
//! group's tau.

mod tau;
mod weighted;

use nalgebra::DMatrix;
use std::cell::RefCell;

use super::error::FitError;
pub use tau::tau_interval;
use tau::{brent, newton_tau, polish, Profile};
use weighted::{deviance, weighted_fit, Inner, Scratch};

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
    let search = TauSearch {
        model,
        obs,
        scratch: &scratch,
        likelihood,
        tau_max,
        spread,
        newton: used.len() == 1,
    };
    for _ in 0..passes {
        for &g in &used {
            let hint = tau_hint
                .and_then(|h| h.get(g).copied())
                .filter(|h| *h > 0.0 && *h < tau_max);
            let (best, at_zero_theta) = search.group(g, &tau, &theta, hint)?;
            tau[g] = best;
            if let Some(t) = at_zero_theta {
                theta = t;
            }
            // The solution at the new tau: the next group's start, and at the
            // end the estimate.
            inner = weighted_fit(model, obs, &tau, &mut theta, &mut scratch.borrow_mut())
                .ok_or_else(|| FitError::Degenerate("the model lost its solution while tau was profiled".into()))?;
        }
    }
    finish((n, p), obs, &scratch.into_inner(), &inner, theta, tau, likelihood)
}

/// What the search for one group's tau needs besides the group.
struct TauSearch<'a> {
    model: &'a dyn MeanModel,
    obs: &'a Observations,
    scratch: &'a RefCell<Scratch>,
    likelihood: Likelihood,
    /// The top of the search range.
    tau_max: f64,
    /// The residuals' RMS at tau = 0, in units of the largest error scale.
    spread: f64,
    /// Newton's method first (one group; several are profiled by Brent).
    newton: bool,
}

impl TauSearch<'_> {
    /// Group `g`'s tau with the other groups at `tau`, from `theta`: Newton
    /// (polished for REML), Brent near `hint`, and Brent over [0, tau_max]
    /// as the last resort. A tau that lowers -2 l by less than rounding is no
    /// better than 0; then the theta fitted at 0 comes back as well.
    fn group(
        &self,
        g: usize,
        tau: &[f64],
        theta: &[f64],
        hint: Option<f64>,
    ) -> Result<(f64, Option<Vec<f64>>), FitError> {
        let (tau_cell, theta_cell) = (RefCell::new(tau.to_vec()), RefCell::new(theta.to_vec()));
        let profile = Profile {
            model: self.model,
            obs: self.obs,
            tau: &tau_cell,
            theta: &theta_cell,
            scratch: self.scratch,
            group: g,
            likelihood: self.likelihood,
        };
        let at_zero = profile.at(0.0);
        let start_theta = profile.theta.borrow().clone();
        let (mut best, mut best_cost) = (0.0, f64::INFINITY);
        if self.newton {
            // Newton from the hint, or from the moment estimate at tau = 0.
            let start = hint.unwrap_or_else(|| self.moment_estimate(g));
            if let Some(found) = newton_tau(profile, start.min(0.5 * self.tau_max), self.tau_max) {
                (best, best_cost) = match self.likelihood {
                    Likelihood::Ml => found,
                    Likelihood::Reml => polish(profile, found, self.tau_max),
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
            (best, best_cost) = brent(profile, 0.0, self.tau_max)?;
        }
        if at_zero <= best_cost + 1e-9 * (1.0 + at_zero.abs()) || !best_cost.is_finite() {
            Ok((0.0, Some(start_theta)))
        } else {
            Ok((best, None))
        }
    }

    /// The mean squared residual of group `g` beyond the shots' own variance,
    /// at the fit in the scratch's current point (tau = 0), as a tau.
    fn moment_estimate(&self, g: usize) -> f64 {
        let (obs, w) = (self.obs, &self.scratch.borrow().cur);
        let (mut excess, mut count) = (0.0, 0usize);
        for i in (0..obs.y.len()).filter(|&i| obs.group[i] == g) {
            excess += ((obs.y[i] - w.mu[i]).powi(2) - obs.known_variance[i]) / w.scale[i].powi(2).max(1e-300);
            count += 1;
        }
        (excess / count.max(1) as f64).max((0.05 * self.spread).powi(2)).sqrt()
    }
}

/// The fit at the final tau: the coefficients' covariance (X^T V^-1 X)^-1,
/// the likelihoods and the residuals; refuses a singular design.
fn finish(
    (n, p): (usize, usize),
    obs: &Observations,
    scratch: &Scratch,
    inner: &Inner,
    theta: Vec<f64>,
    tau: Vec<f64>,
    likelihood: Likelihood,
) -> Result<RandomEffectsFit, FitError> {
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
    let log_likelihood_ml = -0.5 * (deviance(inner, Likelihood::Ml) + n as f64 * two_pi);
    let log_likelihood = match likelihood {
        Likelihood::Ml => log_likelihood_ml,
        Likelihood::Reml => -0.5 * (deviance(inner, Likelihood::Reml) + (n - p) as f64 * two_pi),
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
