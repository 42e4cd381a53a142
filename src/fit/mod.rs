//! Fitting b0 (and A0) to penetration data, with honest uncertainties.
//!
//! - [`fit_shot`]: one shot, from its depth-time (and velocity-time) history or
//!   from its final depth and stop time. Brent (argmin `BrentOpt`) locates the
//!   optimum on a subsample of the history, then Gauss-Newton with a line search
//!   (argmin `GaussNewtonLS`, nalgebra) polishes it on every row with the analytic
//!   Jacobian of the closed form ([`crate::solver::Sensitivity`]); b0 alone or b0
//!   and A0 together, fitted as logarithms so they stay positive. Standard errors
//!   from sigma^2 (J^T J)^-1, Wald and profile-likelihood intervals.
//! - [`fit_law`]: b0(v0) across shots as a constant, linear, polynomial or bounded
//!   law, weighted by each shot's b0 uncertainty, with covariance and Student-t
//!   intervals; [`compare_laws`] ranks the forms by AIC, AICc, BIC and
//!   leave-one-out cross-validation.
//! - [`artifact`]: fits saved under fits/ as TOML, atomically, never overwritten
//!   without being asked.

pub mod artifact;
mod calibration;
mod chain;
mod depth_law;
mod error;
mod law;
pub mod random_effects;
mod select;
pub mod selection_study;
mod shot;
mod stats;
pub mod validate;

pub use artifact::ArtifactError;
pub use calibration::{calibrate, Calibration, FormCalibration, SelectionRule};
pub use chain::{check_against, pick_target, refit, BandCheck, Refit, DEFAULT_FORMS};
pub use depth_law::{
    fit_depth_law, observations, sources_of, Coefficient, DepthLawFit, DepthLawOptions, DepthObservation,
    DepthPrediction, ModelError, ModelErrorForm,
};
pub use error::FitError;
pub use law::{fit_law, B0Point, LawFit, LawForm, MAX_DEGREE};
pub use select::{compare_laws, Comparison, FormScore};
pub use shot::{fit_shot, Estimate, FitData, ShotFit, ShotFitOptions};
pub use stats::{chi2_quantile, normal_quantile, student_t_cdf, student_t_quantile};
