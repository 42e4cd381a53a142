//! The rigid projectile: mass, shank diameter, nose and interface friction.

use crate::error::{non_negative, positive, ParamError};
use crate::nose::Nose;

/// A rigid projectile, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Projectile {
    mass: f64,
    diameter: f64,
    nose: Nose,
    friction: f64,
}

impl Projectile {
    /// A projectile of mass m (kg), shank diameter D0 (m), nose shape and Coulomb
    /// friction coefficient mu on the nose.
    ///
    /// # Errors
    /// [`ParamError`] if m or D0 is not positive and finite or mu is negative.
    pub fn new(mass: f64, diameter: f64, nose: Nose, friction: f64) -> Result<Self, ParamError> {
        positive("projectile mass m (kg)", mass)?;
        positive("shank diameter D0 (m)", diameter)?;
        non_negative("friction coefficient mu", friction)?;
        Ok(Projectile {
            mass,
            diameter,
            nose,
            friction,
        })
    }

    /// Mass m (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Shank diameter D0 (m).
    pub fn diameter(&self) -> f64 {
        self.diameter
    }
    /// Nose shape.
    pub fn nose(&self) -> &Nose {
        &self.nose
    }
    /// Friction coefficient mu.
    pub fn friction(&self) -> f64 {
        self.friction
    }
    /// Shank cross-section pi D0^2 / 4 (m^2).
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.diameter / 4.0
    }
}
