//! The solid's material: equation of state, shear modulus, yield and tension limits.

use crate::sph::eos::Eos;
use crate::sph::SphError;

/// An elastic-perfectly-plastic solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// The equation of state.
    pub eos: Eos,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Yield stress Y0 (Pa); infinity for an elastic solid.
    pub yield_stress: f64,
    /// The most tension the equation of state may give (Pa, > 0): the pressure
    /// is floored at minus this, as a hydrocode's spall or "hydro tensile"
    /// limit. Infinity for none (a penetration scene's default is
    /// `penetration::DEFAULT_TENSION_CUTOFF`). Mie-Gruneisen's expansion branch
    /// is unbounded: an axis particle torn to 13% of its density under a flat
    /// face at 2.5 km/s reached -4 TPa and took the run down.
    pub tension_cutoff: f64,
}

impl Material {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the first bad one.
    pub fn validate(&self) -> Result<(), SphError> {
        self.eos.validate()?;
        if !(self.shear_modulus.is_finite() && self.shear_modulus > 0.0) {
            return Err(SphError::Parameter(format!(
                "shear modulus G = {} Pa: expected a positive modulus",
                self.shear_modulus
            )));
        }
        if self.tension_cutoff.is_nan() || self.tension_cutoff <= 0.0 {
            return Err(SphError::Parameter(format!(
                "tension cutoff = {} Pa: expected a positive pressure (infinity for none)",
                self.tension_cutoff
            )));
        }
        if self.yield_stress.is_nan() || self.yield_stress <= 0.0 {
            return Err(SphError::Parameter(format!(
                "yield stress Y0 = {} Pa: expected a positive stress (infinity for elastic)",
                self.yield_stress
            )));
        }
        Ok(())
    }

    /// The pressure (Pa) at density rho and specific energy e: the equation of
    /// state's, but no more tensile than the cutoff.
    #[inline]
    pub fn pressure(&self, rho: f64, e: f64) -> f64 {
        self.eos.pressure(rho, e).max(-self.tension_cutoff)
    }

    /// The longitudinal (P-wave) speed at density rho and specific energy e,
    /// sqrt(c_bulk^2 + 4G/(3 rho)) (m/s), with the EOS's isentropic bulk speed
    /// at that state, but never below the reference bulk modulus's K/rho (so a
    /// particle in tension does not lengthen the step).
    pub fn wave_speed(&self, rho: f64, e: f64) -> f64 {
        let bulk = self.eos.sound_speed_squared(rho, e).max(self.eos.bulk_modulus() / rho);
        (bulk + 4.0 / 3.0 * self.shear_modulus / rho).sqrt()
    }
}
