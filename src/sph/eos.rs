//! Equations of state: pressure from density and specific internal energy.
//!
//! - Linear (elastic tests): p = K (rho/rho0 - 1).
//! - Mie-Gruneisen about the principal Hugoniot of a linear Us-up fit,
//!   Us = c0 + s up, with Gamma rho = Gamma0 rho0 (Meyers 1994, Dynamic
//!   Behavior of Materials, eq. 5.19 and 5.22): with eta = 1 - rho0/rho,
//!   p_H = rho0 c0^2 eta / (1 - s eta)^2 in compression (its linear part in
//!   tension), and p = p_H (1 - Gamma0 eta / 2) + Gamma0 rho0 e.

use super::SphError;

/// An equation of state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Eos {
    /// p = K (rho/rho0 - 1).
    Linear {
        /// Reference density (kg/m^3).
        rho0: f64,
        /// Bulk modulus (Pa).
        bulk_modulus: f64,
    },
    /// Mie-Gruneisen with a linear Us-up Hugoniot.
    MieGruneisen {
        /// Reference density (kg/m^3).
        rho0: f64,
        /// Bulk sound speed c0 (m/s).
        c0: f64,
        /// Slope s of Us = c0 + s up.
        s: f64,
        /// Gruneisen coefficient Gamma0.
        gamma0: f64,
    },
}

impl Eos {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the parameter and what it must be.
    pub fn validate(&self) -> Result<(), SphError> {
        let bad = |what: &str, v: f64, want: &str| Err(SphError::Parameter(format!("{what} = {v}: expected {want}")));
        match *self {
            Eos::Linear { rho0, bulk_modulus } => {
                if !(rho0.is_finite() && rho0 > 0.0) {
                    return bad("rho0 (kg/m^3)", rho0, "a positive density");
                }
                if !(bulk_modulus.is_finite() && bulk_modulus > 0.0) {
                    return bad("bulk modulus (Pa)", bulk_modulus, "a positive modulus");
                }
            }
            Eos::MieGruneisen { rho0, c0, s, gamma0 } => {
                if !(rho0.is_finite() && rho0 > 0.0) {
                    return bad("rho0 (kg/m^3)", rho0, "a positive density");
                }
                if !(c0.is_finite() && c0 > 0.0) {
                    return bad("c0 (m/s)", c0, "a positive sound speed");
                }
                if !(s.is_finite() && (0.0..10.0).contains(&s)) {
                    return bad("Us-up slope s", s, "a value in [0, 10)");
                }
                if !(gamma0.is_finite() && (0.0..10.0).contains(&gamma0)) {
                    return bad("Gruneisen Gamma0", gamma0, "a value in [0, 10)");
                }
            }
        }
        Ok(())
    }

    /// The reference density rho0 (kg/m^3).
    pub fn rho0(&self) -> f64 {
        match *self {
            Eos::Linear { rho0, .. } | Eos::MieGruneisen { rho0, .. } => rho0,
        }
    }

    /// The bulk modulus at the reference state (Pa).
    pub fn bulk_modulus(&self) -> f64 {
        match *self {
            Eos::Linear { bulk_modulus, .. } => bulk_modulus,
            Eos::MieGruneisen { rho0, c0, .. } => rho0 * c0 * c0,
        }
    }

    /// Pressure (Pa) at density rho (kg/m^3) and specific internal energy e (J/kg).
    /// Compression beyond the Hugoniot's limit eta = 1/s is capped just below it,
    /// so the pressure stays finite.
    #[inline]
    pub fn pressure(&self, rho: f64, e: f64) -> f64 {
        match *self {
            Eos::Linear { rho0, bulk_modulus } => bulk_modulus * (rho / rho0 - 1.0),
            Eos::MieGruneisen { rho0, c0, s, gamma0 } => {
                let eta = 1.0 - rho0 / rho;
                let k = rho0 * c0 * c0;
                let ph = if eta > 0.0 {
                    let d = (1.0 - s * eta).max(0.05);
                    k * eta / (d * d)
                } else {
                    k * eta
                };
                ph * (1.0 - 0.5 * gamma0 * eta) + gamma0 * rho0 * e
            }
        }
    }

    /// The isentropic bulk sound speed squared, dp/drho at constant entropy =
    /// dp/drho|_e + (p/rho^2) dp/de (m^2/s^2), at density rho and specific
    /// energy e. A hot particle is stiffer than the reference state: its thermal
    /// pressure Gamma0 rho0 e adds (p/rho^2) Gamma0 rho0, so a step limited by
    /// the reference speed alone is too long for it. Never below 0.
    pub fn sound_speed_squared(&self, rho: f64, e: f64) -> f64 {
        match *self {
            Eos::Linear { rho0, bulk_modulus } => bulk_modulus / rho0,
            Eos::MieGruneisen { rho0, c0, s, gamma0 } => {
                let eta = 1.0 - rho0 / rho;
                let k = rho0 * c0 * c0;
                // The Hugoniot term and its derivative in eta, as in `pressure`.
                let (ph, dph) = if eta > 0.0 {
                    let d = 1.0 - s * eta;
                    if d > 0.05 {
                        (k * eta / (d * d), k * (1.0 + s * eta) / (d * d * d))
                    } else {
                        (k * eta / 0.0025, k / 0.0025)
                    }
                } else {
                    (k * eta, k)
                };
                let dp_drho_e = rho0 / (rho * rho) * (dph * (1.0 - 0.5 * gamma0 * eta) - 0.5 * gamma0 * ph);
                // The pressure from the same Hugoniot term, as `pressure` forms it.
                let p = ph * (1.0 - 0.5 * gamma0 * eta) + gamma0 * rho0 * e;
                (dp_drho_e + p / (rho * rho) * gamma0 * rho0).max(0.0)
            }
        }
    }

    /// The Hugoniot pressure and specific energy at eta = 1 - rho0/rho (Mie-Gruneisen:
    /// e_H = p_H eta / (2 rho0), the Rankine-Hugoniot energy jump from rest).
    pub fn hugoniot(&self, rho: f64) -> (f64, f64) {
        let eta = 1.0 - self.rho0() / rho;
        let p = match *self {
            Eos::Linear { .. } => self.pressure(rho, 0.0),
            Eos::MieGruneisen { rho0, c0, s, .. } => rho0 * c0 * c0 * eta / (1.0 - s * eta).powi(2),
        };
        (p, p * eta / (2.0 * self.rho0()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Aluminium 6061 (Meyers 1994, Table 5.2 / Steinberg): rho0 2703, c0 5350 m/s,
    /// s 1.34, Gamma0 2.0.
    const AL: Eos = Eos::MieGruneisen {
        rho0: 2703.0,
        c0: 5350.0,
        s: 1.34,
        gamma0: 2.0,
    };

    #[test]
    fn mie_gruneisen_reproduces_its_hugoniot_and_the_shock_relations() {
        for up in [50.0, 300.0, 1000.0, 2000.0] {
            // From the Us-up line: Us, then rho = rho0 Us/(Us - up), p = rho0 Us up.
            let us = 5350.0 + 1.34 * up;
            let rho = 2703.0 * us / (us - up);
            let p_shock = 2703.0 * us * up;
            let (ph, eh) = AL.hugoniot(rho);
            assert!((ph / p_shock - 1.0).abs() < 1e-12, "p_H at up = {up}");
            assert!((eh / (0.5 * up * up) - 1.0).abs() < 1e-12, "e_H = up^2/2 at up = {up}");
            // On the Hugoniot's energy, the EOS returns the Hugoniot pressure.
            assert!((AL.pressure(rho, eh) / ph - 1.0).abs() < 1e-12);
        }
        assert_eq!(AL.pressure(2703.0, 0.0), 0.0);
        // Tension is linear in eta, and a huge compression stays finite.
        assert!(AL.pressure(2600.0, 0.0) < 0.0);
        assert!(AL.pressure(1e6, 0.0).is_finite());
    }

    #[test]
    fn the_sound_speed_is_the_isentropic_derivative_of_the_pressure() {
        // At rest it is c0.
        assert!((AL.sound_speed_squared(2703.0, 0.0).sqrt() / 5350.0 - 1.0).abs() < 1e-12);
        // Along an isentrope de = p/rho^2 drho, so c^2 = dp/drho there: a
        // central difference along it, compressed, expanded and hot.
        for (rho, e) in [(3200.0, 2e5), (2500.0, 1e4), (1200.0, 4e7), (2800.0, 1e6)] {
            let c2 = AL.sound_speed_squared(rho, e);
            let h = 1e-3 * rho;
            let p0 = AL.pressure(rho, e);
            let de = p0 / (rho * rho) * h;
            let slope = (AL.pressure(rho + h, e + de) - AL.pressure(rho - h, e - de)) / (2.0 * h);
            assert!(
                (slope / c2 - 1.0).abs() < 1e-3,
                "rho {rho}, e {e}: {slope} against {c2}"
            );
        }
        // A particle heated to 40 MJ/kg (seen near a punch's face before the
        // step took this into account) is far stiffer than the reference.
        assert!(AL.sound_speed_squared(1200.0, 4e7).sqrt() > 2.0 * 5350.0);
    }

    #[test]
    fn the_linear_eos_and_validation() {
        let l = Eos::Linear {
            rho0: 2710.0,
            bulk_modulus: 67.5e9,
        };
        assert!(l.validate().is_ok());
        assert!((l.pressure(2710.0 * 1.001, 0.0) - 67.5e6).abs() < 1e-3);
        assert!(AL.validate().is_ok());
        let bad = Eos::MieGruneisen {
            rho0: 2703.0,
            c0: -1.0,
            s: 1.34,
            gamma0: 2.0,
        };
        assert!(bad.validate().unwrap_err().to_string().contains("c0 (m/s)"));
    }
}
