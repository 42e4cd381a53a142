//! Hemispherical nose of the shank's radius a.
//!
//! ```text
//! kA = 1 + mu pi / 2,   kB = 1/2 + mu pi / 8
//! ```
//! (Shaw 2012 section 4; verified against the profile quadrature to 1e-12.)

use std::f64::consts::PI;

use super::{NoseCurve, NoseFactors, NoseMethod};

/// A hemispherical nose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hemisphere;

impl Hemisphere {
    /// The closed-form factors for friction mu.
    ///
    /// # Example
    /// ```
    /// let f = penfit::nose::Hemisphere.factors(0.125);
    /// assert!((f.kb - (0.5 + 0.125 * std::f64::consts::PI / 8.0)).abs() < 1e-15);
    /// ```
    pub fn factors(&self, mu: f64) -> NoseFactors {
        NoseFactors {
            ka: 1.0 + mu * PI / 2.0,
            kb: 0.5 + mu * PI / 8.0,
            method: NoseMethod::ClosedForm,
            error: 2.0 * f64::EPSILON,
        }
    }
}

impl NoseCurve for Hemisphere {
    /// Parametrised by the polar angle s in [0, pi/2], a = 1:
    /// r = sin s, x = 1 - cos s.
    fn span(&self) -> (f64, f64) {
        (0.0, PI / 2.0)
    }
    fn point(&self, s: f64) -> [f64; 4] {
        let (sin, cos) = s.sin_cos();
        [1.0 - cos, sin, sin, cos]
    }
}
