//! Typed errors.
//!
//! Each area has its own error type ([`ParamError`] and [`PhysicsError`] here
//! for the physics core, [`ParseError`] for text read from flags and files,
//! and one in each of `data`, `fit`, `mc`, `report`, `sph` and `io`);
//! [`enum@Error`] holds any of them. The binary turns them into one line each with
//! `anyhow`. Every message names the quantity, its unit and what was expected.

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
    NonPositiveForce {
        /// The speed (m/s).
        velocity: f64,
        /// The force there (N).
        force: f64,
    },
    /// The chosen solver cannot treat this law.
    #[error("the {solver} solver cannot be used here: {reason}")]
    SolverUnsuitable {
        /// The solver asked for.
        solver: &'static str,
        /// Why it cannot treat the law.
        reason: String,
    },
    /// The b0 law gives an unusable value at this speed.
    #[error("the b0 law '{law}' gives b0 = {b0} at v0 = {velocity} m/s; b0 must be finite and >= 0")]
    BadB0 {
        /// The law's name.
        law: String,
        /// The impact speed (m/s).
        velocity: f64,
        /// The b0 it gives.
        b0: f64,
    },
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

/// What a piece of text was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseKind {
    /// A number with its unit (`6.4mm`).
    Quantity,
    /// A list or range of impact speeds (`0.5:2.5:0.25km/s`).
    Speeds,
    /// A b0 law form (`quadratic`, `poly5`).
    LawForm,
    /// A nose (`ogive:3`).
    Nose,
    /// An A0 law (`bishop`, `tate` or a number).
    A0Law,
    /// A fixed value or a distribution (`normal(3.6g, 0.05g)`), or its
    /// parameters.
    Distribution,
    /// A solver's name.
    Solver,
}

/// Text that does not say what it should: the message names the text and
/// what was expected, with units.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{message}")]
pub struct ParseError {
    /// What the text was read as.
    pub kind: ParseKind,
    /// What is wrong and what was expected.
    pub message: String,
}

impl ParseError {
    /// A refusal of text read as `kind`.
    pub fn new(kind: ParseKind, message: impl Into<String>) -> Self {
        ParseError {
            kind,
            message: message.into(),
        }
    }
}

/// Any of penfit's errors, by area.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A constructor refused a value.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A penetration could not be computed.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// A run would need more memory than penfit allows.
    #[error(transparent)]
    Memory(#[from] MemoryError),
    /// Text from a flag or a file did not parse.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A scene file or its flags do not make a scene.
    #[error(transparent)]
    Scene(#[from] crate::scene_spec::SceneError),
    /// A target table is not readable.
    #[error(transparent)]
    Target(#[from] crate::target::TargetFileError),
    /// A b0 law of the library is not usable.
    #[error(transparent)]
    Law(#[from] crate::b0::LawError),
    /// A nose profile file is not readable.
    #[error(transparent)]
    Profile(#[from] crate::nose::ProfileError),
    /// A fit failed or was refused.
    #[error(transparent)]
    Fit(#[from] crate::fit::FitError),
    /// A saved fit is not readable or not valid.
    #[error(transparent)]
    Artifact(#[from] crate::fit::ArtifactError),
    /// A held-out validation could not be run.
    #[error(transparent)]
    Validation(#[from] crate::fit::validate::ValidationError),
    /// A Monte Carlo request was refused or failed.
    #[error(transparent)]
    Mc(#[from] crate::mc::McError),
    /// A report could not be built.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    /// A convergence study gives no discretisation error.
    #[error(transparent)]
    Convergence(#[from] crate::sph::convergence::ConvergenceError),
    /// An SPH run was refused or failed.
    #[error(transparent)]
    Sph(#[from] crate::sph::SphError),
    /// An output could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A caller can use `?` across areas into one [`Error`], keep each
    /// area's own message and still match on the area.
    #[test]
    fn every_area_converts_into_one_error_with_its_message() {
        fn chain(step: u8) -> Result<(), Error> {
            match step {
                0 => crate::units::parse_quantity("3.6", crate::units::Quantity::Mass).map(|_| ())?,
                1 => {
                    crate::Projectile::new(-1.0, 6.4e-3, crate::nose::Nose::Flat(crate::nose::Flat), 0.0).map(|_| ())?
                }
                2 => crate::fit::artifact::Artifact::load(std::path::Path::new("/nonexistent/fit.toml")).map(|_| ())?,
                3 => crate::mc::sobol_depth(&sample_inputs(), 1000.0, 1, 1).map(|_| ())?,
                _ => crate::fit::pick_target(&crate::data::Dataset::default(), None).map(|_| ())?,
            }
            Ok(())
        }
        let errors: Vec<Error> = (0..5).map(|k| chain(k).unwrap_err()).collect();
        assert!(matches!(&errors[0], Error::Parse(p) if p.kind == ParseKind::Quantity));
        assert_eq!(
            errors[0].to_string(),
            "'3.6' has no unit; a mass needs one of: g, mg, kg, t, gr, lb, oz"
        );
        assert!(matches!(&errors[1], Error::Param(p) if p.value == -1.0));
        assert!(matches!(
            &errors[2],
            Error::Artifact(crate::fit::ArtifactError::Read { .. })
        ));
        assert!(errors[2].to_string().starts_with("/nonexistent/fit.toml: "));
        assert!(matches!(&errors[3], Error::Mc(crate::mc::McError::Request(_))));
        assert!(matches!(&errors[4], Error::Fit(crate::fit::FitError::NoShots)));
        assert_eq!(errors[4].to_string(), "the data hold no shots");
    }

    fn sample_inputs() -> crate::mc::McInputs {
        let target = crate::TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
        let projectile =
            crate::Projectile::new(3.6e-3, 6.4e-3, crate::nose::Nose::Flat(crate::nose::Flat), 0.0).unwrap();
        let law = crate::b0::LawLibrary::shipped()
            .resolve("quartic", Some("aluminium-1"))
            .unwrap();
        crate::mc::McInputs::nominal(
            &target,
            &projectile,
            vec![1000.0],
            crate::A0Law::Bishop,
            crate::mc::LawDraw::Fixed(law),
        )
    }
}
