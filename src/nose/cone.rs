//! Conical nose of half-angle phi (between the surface and the axis).
//!
//! ```text
//! kA = 1 + mu cot(phi),   kB = sin(phi)^2 (1 + mu cot(phi))
//! ```
//! Shaw's eq. 29 as printed drops sin(phi)^2; without it the predicted depths of
//! his Table 7 come out about half as deep at 1.4 km/s (docs/physics.md, nose factors).
//!
//! Limits: phi -> 90 deg is the flat face (kA, kB -> 1). phi -> 0 is a needle of
//! infinite length: friction over its flank makes kA = 1 + mu cot(phi) grow without
//! bound, which is the model's answer, not a numerical failure.

use std::f64::consts::FRAC_PI_2;

use super::{NoseCurve, NoseFactors, NoseMethod};
use crate::error::ParamError;

/// A conical nose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    half_angle: f64,
}

impl Cone {
    /// A cone of half-angle phi (rad), 0 < phi <= pi/2.
    ///
    /// # Errors
    /// [`ParamError`] if phi is not in (0, pi/2].
    pub fn new(half_angle: f64) -> Result<Self, ParamError> {
        if half_angle.is_finite() && half_angle > 0.0 && half_angle <= FRAC_PI_2 {
            Ok(Cone { half_angle })
        } else {
            Err(ParamError::new(
                "cone half-angle phi (rad)",
                half_angle,
                "in (0, pi/2] (0 to 90 deg)",
            ))
        }
    }

    /// Half-angle phi (rad).
    pub fn half_angle(&self) -> f64 {
        self.half_angle
    }

    /// The closed-form factors for friction mu.
    pub fn factors(&self, mu: f64) -> NoseFactors {
        let (sin, cos) = self.half_angle.sin_cos();
        let friction = 1.0 + mu * cos / sin;
        NoseFactors {
            ka: friction,
            kb: sin * sin * friction,
            method: NoseMethod::ClosedForm,
            error: 4.0 * f64::EPSILON * friction,
        }
    }
}

impl NoseCurve for Cone {
    /// Parametrised by the radius s in [0, 1], a = 1: x = s cot(phi), r = s.
    fn span(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn point(&self, s: f64) -> [f64; 4] {
        let cot = 1.0 / self.half_angle.tan();
        [s * cot, s, cot, 1.0]
    }
}
