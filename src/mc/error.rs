//! Why a Monte Carlo run was refused or failed.

use thiserror::Error;

use crate::error::{MemoryError, ParseError};
use crate::fit::ArtifactError;
use crate::PhysicsError;

/// A Monte Carlo request was refused, or its inputs cannot be sampled.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum McError {
    /// The request cannot give bands: no speeds, a percentile outside
    /// (0, 100), a precision that is not a positive length, or too few
    /// Sobol samples.
    #[error("{0}")]
    Request(String),
    /// An input's distribution is not valid.
    #[error("{input}: {source}")]
    Input {
        /// The input, e.g. "mass".
        input: &'static str,
        /// What is wrong with its distribution.
        source: ParseError,
    },
    /// The saved fit cannot be drawn from.
    #[error(transparent)]
    Artifact(#[from] ArtifactError),
    /// The saved fit's covariance is not positive definite.
    #[error("the artifact's covariance is not positive definite, so its coefficients cannot be drawn")]
    Covariance,
    /// The physics refused the inputs (nose factors at the given friction).
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// Draws fall outside the model's domain, where an index needs all of them.
    #[error("at v0 = {speed} m/s some draws fall outside the model's domain (or never stop); narrow the input distributions")]
    Domain {
        /// The impact speed (m/s).
        speed: f64,
    },
    /// The run would need more memory than penfit allows.
    #[error(transparent)]
    Memory(#[from] MemoryError),
}
