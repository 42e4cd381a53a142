//! b0(v0) laws calibrated on final depths, with a model-error term.
//!
//! Each shot contributes one observation, its final depth: the measured one
//! with its stated uncertainty, or, for a shot that has only a history, the
//! depth its per-shot b0 implies, with that b0's standard error carried through.
//! The law's coefficients, each source's model error and, optionally, A0 and an
//! offset of each further source's b0 are fitted together by REML
//! ([`super::random_effects`]) on
//! ```text
//! ln Lf_i = ln Lf(v0_i; b0 = f(v0_i; theta) exp(delta_s(i)), A0 exp(phi)) + eta_i + eps_i
//! ```
//! with `eta_i ~ N(0, tau_s(i)^2)` (the model error, [`ModelErrorForm::LnDepth`])
//! or `eta_i ~ N(0, tau^2 (d ln Lf / d ln b0)^2)` ([`ModelErrorForm::LnB0`]: a
//! scatter of b0 itself), and `eps_i` the shot's own measurement or numerical
//! error. `Lf` is the closed form of Shaw (2012), section 3:
//! `Lf = m/(2k) ln(1 + k v0^2 / F0)`, `k = (pi D0^2/4) kB rho_t b0`,
//! `F0 = (pi D0^2/4) kA A0 Y0`, whose logarithmic derivatives are
//! `d ln Lf / d ln k = rho(x) - 1` and `d ln Lf / d ln F0 = -rho(x)` with
//! `x = k v0^2 / F0` and `rho(x) = x / ((1 + x) ln(1 + x))`.
//!
//! `observation` holds what one shot contributes, `model` the mean model and
//! its starting point, and `solve` the fit itself.

mod model;
mod observation;
mod solve;

pub use observation::{observations, DepthObservation};
pub(crate) use solve::fit_core;

use super::error::FitError;
use super::law::{LawFit, LawForm};
use super::random_effects::RandomEffectsFit;
use super::stats::student_t_quantile;
use crate::data::Source;
use model::Layout;

/// Where the model error enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelErrorForm {
    /// A scatter of ln Lf about the law (the default): shots scatter by a
    /// share of their depth.
    LnDepth,
    /// A scatter of ln b0 about the law, carried to ln Lf by its derivative.
    LnB0,
}

impl ModelErrorForm {
    /// Name as printed and parsed: `ln-depth` or `ln-b0`.
    pub fn label(self) -> &'static str {
        match self {
            ModelErrorForm::LnDepth => "ln-depth",
            ModelErrorForm::LnB0 => "ln-b0",
        }
    }

    /// Parses `ln-depth` (also `depth`) or `ln-b0` (also `b0`).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "ln-depth" | "depth" | "lnlf" => Some(ModelErrorForm::LnDepth),
            "ln-b0" | "b0" => Some(ModelErrorForm::LnB0),
            _ => None,
        }
    }
}

/// How a depth law is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthLawOptions {
    /// Fit a common factor on A0 (the strength term) with the law.
    pub fit_a0: bool,
    /// Give each source after the first an offset of ln b0.
    pub source_offsets: bool,
    /// Where the model error enters.
    pub model_error: ModelErrorForm,
    /// Confidence level of the intervals.
    pub level: f64,
}

impl Default for DepthLawOptions {
    fn default() -> Self {
        DepthLawOptions {
            fit_a0: false,
            source_offsets: false,
            model_error: ModelErrorForm::LnDepth,
            level: 0.95,
        }
    }
}

/// The sources of a set of observations, the reference first: experiments if
/// there are any, else the first source seen.
pub fn sources_of(obs: &[DepthObservation]) -> Vec<Source> {
    let mut s: Vec<Source> = Vec::new();
    if obs.iter().any(|o| o.source == Source::Experiment) {
        s.push(Source::Experiment);
    }
    for o in obs {
        if !s.contains(&o.source) {
            s.push(o.source);
        }
    }
    s
}

/// One source's model error.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The source.
    pub source: Source,
    /// Shots from it.
    pub shots: usize,
    /// Between-shot standard deviation (in ln Lf, or ln b0 for that form).
    pub tau: f64,
    /// Its profile-likelihood interval at the fit's level.
    pub interval: (f64, f64),
}

/// A fitted estimate with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficient {
    /// The value.
    pub value: f64,
    /// Its standard error.
    pub se: f64,
}

/// A law calibrated on final depths.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthLawFit {
    /// The law, in the form the rest of penfit uses: its coefficients and
    /// their covariance (the law's block), Student-t intervals with n - p
    /// degrees of freedom, and `chi2` = sum r^2 / v.
    pub law: LawFit,
    /// The random-effects fit behind it (REML).
    pub fit: RandomEffectsFit,
    /// The sources, the reference first (its b0 is the law's).
    pub sources: Vec<Source>,
    /// Each source's model error.
    pub model_error: Vec<ModelError>,
    /// Where the model error enters.
    pub error_form: ModelErrorForm,
    /// The fitted factor exp(phi) on A0, if A0 was fitted.
    pub a0_factor: Option<Coefficient>,
    /// ln b0 offsets of the sources after the first, if fitted.
    pub offsets: Vec<(Source, Coefficient)>,
    /// The observations fitted, in order.
    pub observations: Vec<DepthObservation>,
    /// Shots left out because no b0 >= 0 reproduces their depth.
    pub unreachable: Vec<DepthObservation>,
    /// Maximised ML log-likelihood (for AICc and BIC).
    pub log_likelihood_ml: f64,
    /// Free parameters: coefficients and model-error terms.
    pub k: usize,
    /// Options used.
    pub options: DepthLawOptions,
}

/// A predictive distribution of ln Lf: normal (Student t) in ln Lf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthPrediction {
    /// The median depth, exp(mu) (m).
    pub median: f64,
    /// ln-depth mean.
    pub mu: f64,
    /// sd of the mean law in ln Lf (coefficients only).
    pub sd_confidence: f64,
    /// sd of the next shot in ln Lf (coefficients, model error and the
    /// shot's own measurement error).
    pub sd_prediction: f64,
    /// Degrees of freedom of the Student-t quantiles.
    pub dof: f64,
}

impl DepthPrediction {
    /// The central band at `level`, confidence (`prediction = false`) or
    /// prediction, in m.
    pub fn band(&self, level: f64, prediction: bool) -> (f64, f64) {
        let q = student_t_quantile(level, self.dof);
        let s = if prediction {
            self.sd_prediction
        } else {
            self.sd_confidence
        };
        ((self.mu - q * s).exp(), (self.mu + q * s).exp())
    }

    /// The predictive CDF at depth `d` (m): the PIT value of an observed depth.
    pub fn cdf(&self, d: f64) -> f64 {
        crate::fit::stats::student_t_cdf((d.ln() - self.mu) / self.sd_prediction, self.dof)
    }
}

/// Fits `form` to the observations.
///
/// # Errors
/// [`FitError::TooLittleData`] with too few shots or distinct speeds for the
/// form and the model-error terms; [`FitError::Degenerate`] when the
/// coefficients are not determined.
pub fn fit_depth_law(
    obs: &[DepthObservation],
    form: LawForm,
    options: &DepthLawOptions,
) -> Result<DepthLawFit, FitError> {
    fit_core(obs, form, options, None, true)
}

impl DepthLawFit {
    /// AICc from the ML likelihood; infinite when n <= k + 1.
    pub fn aicc(&self) -> f64 {
        let (n, k) = (self.law.n as f64, self.k as f64);
        let aic = -2.0 * self.log_likelihood_ml + 2.0 * k;
        if n - k - 1.0 <= 0.0 {
            f64::INFINITY
        } else {
            aic + 2.0 * k * (k + 1.0) / (n - k - 1.0)
        }
    }

    /// BIC from the ML likelihood.
    pub fn bic(&self) -> f64 {
        -2.0 * self.log_likelihood_ml + self.k as f64 * (self.law.n as f64).ln()
    }

    /// The model error of `source`, or of the reference source when the data
    /// held no shot from it.
    pub fn tau_for(&self, source: Source) -> f64 {
        self.model_error
            .iter()
            .find(|m| m.source == source)
            .or(self.model_error.first())
            .map_or(0.0, |m| m.tau)
    }

    /// The predictive distribution of a shot like `o` (its depth is not used).
    pub fn predict(&self, o: &DepthObservation) -> Option<DepthPrediction> {
        let layout = Layout {
            form: self.law.form,
            center: self.law.center,
            scale: self.law.scale,
            fit_a0: self.options.fit_a0,
            error_form: self.error_form,
        };
        let offset = self.offsets.iter().position(|(s, _)| *s == o.source);
        let mut g = nalgebra::DVector::zeros(self.fit.theta.len());
        let (mu, scale) = layout.row(&self.fit.theta, o, o.ln_work_ratio(), offset, g.as_mut_slice())?;
        let var_conf = (g.transpose() * &self.fit.covariance * &g)[(0, 0)].max(0.0);
        let tau = self.tau_for(o.source) * scale;
        let own = (o.depth_sd / o.depth).powi(2);
        let own = if own.is_finite() { own } else { 0.0 };
        Some(DepthPrediction {
            median: mu.exp(),
            mu,
            sd_confidence: var_conf.sqrt(),
            sd_prediction: (var_conf + tau * tau + own).sqrt(),
            dof: (self.law.n - self.fit.theta.len()).max(1) as f64,
        })
    }

    /// Standardised residual of each observation, r / sqrt(v).
    pub fn standardised_residuals(&self) -> Vec<f64> {
        self.fit
            .residuals
            .iter()
            .zip(&self.fit.total_variance)
            .map(|(r, v)| r / v.sqrt())
            .collect()
    }
}
