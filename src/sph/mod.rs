//! Smoothed particle hydrodynamics for the target, in tested pieces:
//!
//! - [`kernel`]: the cubic-spline kernel;
//! - [`neighbours`]: the cell-list neighbour search, parallel over particles;
//! - [`eos`]: linear and Mie-Gruneisen equations of state;
//! - [`strength`]: the Jaumann-rate deviator with von Mises radial return,
//!   the hoop rate included;
//! - [`solid`]: the SPH solid in plane strain or axisymmetry (artificial
//!   viscosity and stress, midpoint predictor-corrector or one-evaluation
//!   velocity Verlet, CFL step, mirror
//!   ghosts at the axis and at a rigid punch's face, absorbing boundaries,
//!   Shaw and Reid's acceleration correction of the viscosity);
//! - [`nose_surface`]: any nose of the physics core as a sampled surface for
//!   the contact's mirror ghosts;
//! - [`penetration`]: a rigid projectile into an axisymmetric target,
//!   written out as a shot the loader reads (velocity Verlet at CFL 0.4 by
//!   default);
//! - [`stop_clock`]: when a running shot will stop, by the rigid model, for
//!   the progress bar's ETA;
//! - [`indentation`]: the projectile driven by a programme (a speed, a ramp
//!   to rest, a hold), for the at-rest interface stress;
//! - [`sweep`]: sweeps over targets and speeds split into shards (Slurm arrays);
//! - [`shock_library`]: Mie-Gruneisen constants by target name (data/sph_eos.csv);
//! - [`snapshot`]: the final state as CSV and the crater as an SVG chart.

pub mod convergence;
pub mod eos;
pub mod indentation;
pub mod kernel;
pub mod neighbours;
pub mod nose_surface;
pub mod penetration;
pub mod shock_library;
pub mod snapshot;
pub mod solid;
pub mod stop_clock;
pub mod strength;
pub mod sweep;

/// An SPH input that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SphError {
    /// A parameter outside its domain; the message names it, its value and unit.
    #[error("{0}")]
    Parameter(String),
    /// A numerical setting outside its domain: `field` is the setting's name
    /// in [`solid::Settings`] (`"alpha"`), so a caller can name where it came
    /// from.
    #[error("{what} {value}: expected {expected}")]
    Setting {
        /// The field of the settings.
        field: &'static str,
        /// What it is, in words.
        what: &'static str,
        /// The value given.
        value: f64,
        /// Its domain, and the usual values.
        expected: &'static str,
    },
    /// The integration broke down (a state stopped being finite).
    #[error("SPH run unstable: {0}")]
    Unstable(String),
}
