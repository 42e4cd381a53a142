//! One shot's equation of motion, prepared for the solvers.

use crate::error::{non_negative, positive, PhysicsError};

/// The inertial coefficient k(v) = (pi D0^2 / 4) kB b0(v) rho_t (kg/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inertia {
    /// Constant during the shot (b0 set by v0).
    Constant(f64),
    /// k(v) = k0 + k1 v (Masri-Durban), k1 in kg s/m^2.
    Linear {
        /// k at v = 0 (kg/m).
        k0: f64,
        /// dk/dv (kg s / m^2).
        k1: f64,
    },
}

impl Inertia {
    /// k at speed v (kg/m).
    #[inline]
    pub fn at(&self, v: f64) -> f64 {
        match *self {
            Inertia::Constant(k) => k,
            Inertia::Linear { k0, k1 } => k0 + k1 * v,
        }
    }
}

/// A rigid projectile of mass m decelerated by F(v) = F0 + k(v) v^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    mass: f64,
    impact_velocity: f64,
    strength_force: f64,
    inertia: Inertia,
}

impl Motion {
    /// The motion of mass m (kg) entering at v0 (m/s) against the strength force
    /// F0 = (pi D0^2/4) kA A0 Y0 (N) and the inertial coefficient k(v) (kg/m).
    ///
    /// # Errors
    /// [`PhysicsError`] if m is not positive, v0 or F0 is negative or not finite,
    /// or k(v) is negative anywhere on [0, v0].
    pub fn new(mass: f64, impact_velocity: f64, strength_force: f64, inertia: Inertia) -> Result<Self, PhysicsError> {
        positive("projectile mass m (kg)", mass)?;
        non_negative("impact velocity v0 (m/s)", impact_velocity)?;
        non_negative("strength force F0 (N)", strength_force)?;
        for v in [0.0, impact_velocity] {
            let k = inertia.at(v);
            if !(k.is_finite() && k >= 0.0) {
                return Err(PhysicsError::NonPositiveForce {
                    velocity: v,
                    force: strength_force + k * v * v,
                });
            }
        }
        Ok(Motion {
            mass,
            impact_velocity,
            strength_force,
            inertia,
        })
    }

    /// Mass m (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Impact velocity v0 (m/s).
    pub fn impact_velocity(&self) -> f64 {
        self.impact_velocity
    }
    /// Strength force F0 (N).
    pub fn strength_force(&self) -> f64 {
        self.strength_force
    }
    /// Inertial coefficient.
    pub fn inertia(&self) -> Inertia {
        self.inertia
    }

    /// Resistive force F(v) = F0 + k(v) v^2 (N).
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        self.strength_force + self.inertia.at(v) * v * v
    }

    /// A copy with another impact velocity, checked again.
    ///
    /// # Errors
    /// As [`Motion::new`].
    pub fn with_impact_velocity(&self, v0: f64) -> Result<Self, PhysicsError> {
        Motion::new(self.mass, v0, self.strength_force, self.inertia)
    }
}
