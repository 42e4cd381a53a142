//! Smoothed particle hydrodynamics for the target (issue 6), built up in
//! tested pieces: the kernel, the cell-list neighbour search, the equations of
//! state, the elastic-perfectly-plastic deviator, and a plane-strain solid
//! solver that these validate (elastic wave speed, energy balance). The
//! axisymmetric penetration solver with a rigid projectile is not built yet.

pub mod eos;
pub mod kernel;
pub mod neighbours;
pub mod penetration;
pub mod solid;
pub mod strength;

/// An SPH input that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SphError {
    /// A parameter outside its domain; the message names it, its value and unit.
    #[error("{0}")]
    Parameter(String),
    /// The integration broke down (a state stopped being finite).
    #[error("SPH run unstable: {0}")]
    Unstable(String),
}
