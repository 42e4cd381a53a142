//! Typed errors of the physics core.
//!
//! Each area has its own error type; the binary turns them into one line each with
//! `anyhow`. Every message names the quantity, its SI unit and what was expected.

use thiserror::Error;

use crate::numerics::{Dopri5Error, QuadratureError};

/// A constructor refused a value.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{name} must be {expected}, got {value}")]
pub struct ParamError {
    /// The quantity, with its unit, e.g. "yield stress Y0 (Pa)".
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// What is accepted, e.g. "finite and >= 0".
    pub expected: &'static str,
}

impl ParamError {
    /// A new refusal.
    pub fn new(name: &'static str, value: f64, expected: &'static str) -> Self {
        ParamError { name, value, expected }
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(name: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(name, value, "finite and > 0"))
    }
}

/// Checks that `value` is finite and non-negative.
pub fn non_negative(name: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(name, value, "finite and >= 0"))
    }
}

/// The most memory one run may plan to allocate for its samples (bytes): a
/// third of the 24 GB machine penfit is built and tested on.
pub const MEMORY_LIMIT_BYTES: f64 = 8.0 * 1024.0 * 1024.0 * 1024.0;

/// A run would need more memory than [`MEMORY_LIMIT_BYTES`]. It is refused
/// before anything is allocated, instead of aborting part-way.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{what} would need about {} of memory, above penfit's limit of {}; use fewer samples or speeds",
    gigabytes(*.bytes),
    gigabytes(MEMORY_LIMIT_BYTES)
)]
pub struct MemoryError {
    /// What would be allocated, e.g. "20000 samples at each of 1000000 speeds".
    pub what: String,
    /// The estimate (bytes).
    pub bytes: f64,
}

fn gigabytes(bytes: f64) -> String {
    let g = bytes / (1024.0 * 1024.0 * 1024.0);
    if g >= 10.0 {
        format!("{g:.0} GB")
    } else {
        format!("{g:.1} GB")
    }
}

/// Checks that a planned allocation of `bytes` stays within
/// [`MEMORY_LIMIT_BYTES`].
///
/// # Errors
/// [`MemoryError`] naming `what` with the estimate and the limit.
pub fn check_memory(what: impl FnOnce() -> String, bytes: f64) -> Result<(), MemoryError> {
    if bytes.is_finite() && bytes <= MEMORY_LIMIT_BYTES {
        Ok(())
    } else {
        Err(MemoryError { what: what(), bytes })
    }
}

/// Failure to compute a penetration.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PhysicsError {
    /// An input was out of its domain.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The resistive force is not positive somewhere in [0, v0].
    #[error("the resistive force is {force} N at v = {velocity} m/s; the model needs a positive force over [0, v0]")]
    NonPositiveForce { velocity: f64, force: f64 },
    /// The chosen solver cannot treat this law.
    #[error("the {solver} solver cannot be used here: {reason}")]
    SolverUnsuitable { solver: &'static str, reason: String },
    /// The b0 law gives an unusable value at this speed.
    #[error("the b0 law '{law}' gives b0 = {b0} at v0 = {velocity} m/s; b0 must be finite and >= 0")]
    BadB0 { law: String, velocity: f64, b0: f64 },
    /// A history of a projectile that never stops needs an end time.
    #[error("the projectile never stops (no strength term): give an end time for the history")]
    NeedsEndTime,
    /// Quadrature failed.
    #[error("quadrature failed: {0}")]
    Quadrature(#[from] QuadratureError),
    /// ODE integration failed.
    #[error("ODE integration failed: {0}")]
    Ode(#[from] Dopri5Error),
    /// The run would need more memory than penfit allows.
    #[error(transparent)]
    Memory(#[from] MemoryError),
}
