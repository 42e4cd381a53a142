//! Why a fit could not be made.

use thiserror::Error;

/// A fit failed or was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FitError {
    /// Too little data for the parameters asked for.
    #[error("{what}: {needed} are needed, got {got}")]
    TooLittleData {
        /// What is counted.
        what: String,
        /// How many are needed.
        needed: usize,
        /// How many there are.
        got: usize,
    },
    /// The data determine the parameters exactly, so no interval can be honest.
    #[error("{0}")]
    Degenerate(String),
    /// A shot lacks what the fit needs.
    #[error("shot '{shot}': {message}")]
    Shot {
        /// The shot.
        shot: String,
        /// What it lacks.
        message: String,
    },
    /// The physics refused a value.
    #[error(transparent)]
    Physics(#[from] crate::PhysicsError),
    /// No b0 >= 0 reproduces the final depth: the strength term alone stops
    /// the projectile sooner.
    #[error("shot '{shot}': its final depth {depth_mm:.1} mm cannot be reached with any b0 >= 0 - the strength term alone (b0 = 0) stops it at {strength_only_mm:.1} mm at {v0:.0} m/s; the shot lies outside the rigid-projectile model with this A0")]
    Unreachable {
        /// The shot.
        shot: String,
        /// Its final depth (mm).
        depth_mm: f64,
        /// The depth with b0 = 0 (mm).
        strength_only_mm: f64,
        /// Its impact speed (m/s).
        v0: f64,
    },
    /// The data hold no shots.
    #[error("the data hold no shots")]
    NoShots,
    /// The data hold shots on several targets and none was named.
    #[error("the data hold shots on {} targets ({}); name one of them", targets.len(), targets.join(", "))]
    SeveralTargets {
        /// The targets present.
        targets: Vec<String>,
    },
    /// No shot of the named target is in the data.
    #[error("no shot in the data is on target '{target}' (targets present: {})", present.join(", "))]
    TargetAbsent {
        /// The target named.
        target: String,
        /// The targets present.
        present: Vec<String>,
    },
    /// The optimiser failed.
    #[error("the optimiser failed: {0}")]
    Optimiser(String),
}
