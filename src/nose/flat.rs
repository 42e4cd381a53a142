//! Flat face: theta = 0 everywhere, so kA = kB = 1 and friction does nothing.

use super::{NoseFactors, NoseMethod};

/// A flat-faced nose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Flat;

impl Flat {
    /// kA = 1, kB = 1 for any mu (no sliding on a face normal to the motion).
    pub fn factors(&self, _mu: f64) -> NoseFactors {
        NoseFactors {
            ka: 1.0,
            kb: 1.0,
            method: NoseMethod::ClosedForm,
            error: 0.0,
        }
    }
}
