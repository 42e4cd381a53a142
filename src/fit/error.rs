//! Why a fit could not be made.

use thiserror::Error;

/// A fit failed or was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FitError {
    /// Too little data for the parameters asked for.
    #[error("{what}: {needed} are needed, got {got}")]
    TooLittleData { what: String, needed: usize, got: usize },
    /// The data determine the parameters exactly, so no interval can be honest.
    #[error("{0}")]
    Degenerate(String),
    /// A shot lacks what the fit needs.
    #[error("shot '{shot}': {message}")]
    Shot { shot: String, message: String },
    /// The physics refused a value.
    #[error(transparent)]
    Physics(#[from] crate::PhysicsError),
    /// The optimiser failed.
    #[error("the optimiser failed: {0}")]
    Optimiser(String),
}
