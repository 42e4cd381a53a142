//! One shot's b0 (and optionally A0) from its history or its final observations.
//!
//! Model: the closed-form motion with b0 constant during the shot (Shaw 2012),
//! L(t; b0, A0) and v(t; b0, A0), or Lf and tf. Residuals are scaled by each
//! block's noise sigma (stated, or estimated from the fit). Parameters are
//! theta = ln b0 (and ln A0), so both stay positive without bounds.
//!
//! Uncertainty: cov(theta) = s^2 (J^T J)^-1 with J the Jacobian of the scaled
//! residuals (s^2 = 1 when sigma is known, else SSE/(n-p)); intervals
//! exp(theta +- q se) with q the normal (known sigma) or Student-t (estimated)
//! quantile. Where the cost is visibly not quadratic over that interval, the
//! profile-likelihood interval is computed as well.
//!
//! Solver: a coarse grid and argmin's `BrentOpt` in ln b0 on an evenly spaced
//! subsample of at most ~64 rows find the basin cheaply; argmin's Gauss-Newton
//! with an Armijo backtracking line search then converges on all rows, using the
//! closed form's analytic derivatives in ln b0 and ln A0 (no finite differences).
//! Laws without a closed form fall back to central differences of the solver.
//!
//! The stages live in their own files: `model` builds the observation
//! blocks and evaluates residuals, `solve` holds the optimisers and
//! `uncertainty` the covariance and intervals.

mod model;
mod solve;
mod uncertainty;

use super::error::FitError;
use crate::cavity::A0Law;
use crate::data::Shot;
use model::Kind;
use uncertainty::Intervals;

/// Which observations to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FitData {
    /// The history if the shot has one, else the final observations.
    #[default]
    Auto,
    /// Depth and, if recorded, velocity against time.
    History,
    /// Depth against time only.
    Depth,
    /// Velocity against time only (the history must record velocity).
    Velocity,
    /// Final depth and stop time.
    Final,
}

/// Options of a per-shot fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShotFitOptions {
    /// A0 law (the starting value when A0 is fitted).
    pub a0: A0Law,
    /// Fit A0 too (only from a history).
    pub fit_a0: bool,
    /// Confidence level of the intervals.
    pub level: f64,
    /// What to fit.
    pub data: FitData,
    /// Compute profile intervals where the problem is visibly nonlinear.
    pub profile: bool,
}

impl Default for ShotFitOptions {
    fn default() -> Self {
        ShotFitOptions {
            a0: A0Law::Bishop,
            fit_a0: false,
            level: 0.95,
            data: FitData::Auto,
            profile: true,
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Best value.
    pub value: f64,
    /// Standard error (delta method: value * se of its logarithm).
    pub se: f64,
    /// Interval from the Jacobian: exp(theta +- q se_theta).
    pub interval: (f64, f64),
    /// Profile-likelihood interval, where computed.
    pub profile: Option<(f64, f64)>,
}

impl Estimate {
    /// The interval to report: the profile one where it was computed.
    pub fn best_interval(&self) -> (f64, f64) {
        self.profile.unwrap_or(self.interval)
    }
}

/// The result of one shot's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ShotFit {
    /// Shot id.
    pub shot_id: String,
    /// Impact speed (m/s).
    pub v0: f64,
    /// "history" or "final observations".
    pub data: &'static str,
    /// b0.
    pub b0: Estimate,
    /// A0, if fitted.
    pub a0: Option<Estimate>,
    /// Number of observations.
    pub n: usize,
    /// Degrees of freedom n - p.
    pub dof: usize,
    /// RMS of the first block's unscaled residuals (depth, or velocity for a
    /// velocity-only fit), in SI.
    pub residual_rms: f64,
    /// What `residual_rms` measures.
    pub residual_quantity: crate::units::Quantity,
    /// Whether the noise was stated (normal quantiles) or estimated (Student t).
    pub sigma_known: bool,
    /// Condition number of the scaled Jacobian.
    pub condition: f64,
    /// Correlation of ln b0 and ln A0, if both were fitted.
    pub correlation: Option<f64>,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Plain-language cautions.
    pub warnings: Vec<String>,
}

/// Fits one shot.
///
/// # Errors
/// [`FitError`] when the shot lacks the data (no history, no stated
/// uncertainty on a final observation), there are too few observations for the
/// parameters and the noise, the fit is degenerate, or the optimiser fails.
pub fn fit_shot(shot: &Shot, options: &ShotFitOptions) -> Result<ShotFit, FitError> {
    let (mut model, data) = model::build_model(shot, options)?;
    let p = if options.fit_a0 { 2 } else { 1 };
    let n = model.n();
    let mut evaluations = 0usize;
    let mut warnings = Vec::new();
    let sigma_known = solve::estimate_block_sigmas(&mut model, p, &mut evaluations)?;
    let ln_a0_fixed = model.fixed_ln_a0;
    // Brent on a subsample, then Gauss-Newton on every row (ln b0, or ln b0 and
    // ln A0). A change of 1e-8 in ||r|| (about sqrt(n)) moves the parameters by
    // under 1e-3 of their standard errors; a tighter stop costs passes and buys nothing.
    let start = solve::brent_b0(&model, ln_a0_fixed, &mut evaluations)?;
    let ((theta_b, theta_a), at_best) =
        solve::gauss_newton(&model, options.fit_a0, (start, ln_a0_fixed), 1e-8, &mut evaluations)?;
    // The pass at the optimum serves the cost, the residual RMS and the Jacobian.
    let cost = at_best.half_ssq();
    let dof = n - p;
    let s2 = uncertainty::noise_scale(&shot.id, sigma_known, cost, n, p)?;
    let (cov, condition) = uncertainty::covariance(&shot.id, &at_best, options.fit_a0, s2)?;
    let intervals = Intervals::new(&model, cost, options.level, sigma_known, dof);
    let se_b = cov[(0, 0)].max(0.0).sqrt();
    let ln_a0_for_profile = if options.fit_a0 { None } else { Some(theta_a) };
    let b0 = intervals.b0(
        theta_b,
        se_b,
        ln_a0_for_profile,
        options.profile,
        &mut evaluations,
        &mut warnings,
    );
    let (a0, correlation) = if options.fit_a0 {
        let (a0, corr) = intervals.a0((theta_b, theta_a), &cov, &mut warnings);
        (Some(a0), Some(corr))
    } else {
        (None, None)
    };
    Ok(ShotFit {
        shot_id: shot.id.clone(),
        v0: shot.impact_velocity,
        data,
        b0,
        a0,
        n,
        dof,
        residual_rms: model.first_block_rms(&at_best.r),
        residual_quantity: if model.blocks[0].kind == Kind::Velocity {
            crate::units::Quantity::Velocity
        } else {
            crate::units::Quantity::Length
        },
        sigma_known,
        condition,
        correlation,
        evaluations,
        warnings,
    })
}
