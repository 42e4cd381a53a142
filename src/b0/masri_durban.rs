//! Masri & Durban (2005): dynamic spherical cavity expansion in a compressible
//! elastic-plastic solid, sigma_z / E = Pc0 + Pc1 (v/c)^2 + Pc2 (v/c)^3 with
//! c = sqrt(E / rho_t), so b0(v) = Pc1 + Pc2 v / c at the instantaneous speed v.
//!
//! ```text
//! Pc1 = 3/2 - (1/3)^(5/3) (1 - 2nu)(13 - 5nu) / (1 - nu)^(5/3) (Y0/E)^(1/3)
//! Pc2 = -(2/9) sqrt((1 - 2nu) ((1 + nu)/(1 - nu))^5)
//! ```
//! Shaw's (2012) print of Pc1 and Pc2 is garbled; these forms were reconstructed
//! and reproduce his Table 3 Masri-Durban column within about 5% (docs/physics.md
//! section 1). Aluminium-1: Pc1 = 1.2833, Pc2 = -0.7194, c = 5042 m/s.
//!
//! Pc0 is the Bishop A0*Y0/E; the strength term is taken from the A0 law of the
//! scene, so Bishop A0 with this law is the Masri-Durban model in full.

use crate::target::Target;

/// The Masri-Durban law (its coefficients come from the target).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MasriDurban;

impl MasriDurban {
    /// Pc1 and Pc2 for `target`.
    ///
    /// # Example
    /// ```
    /// let al1 = penfit::Target::new("al1", 2710.0, 68.9e9, 0.33, 0.4e9).unwrap();
    /// let (pc1, pc2) = penfit::b0::MasriDurban.pc(&al1);
    /// assert!((pc1 - 1.2833).abs() < 5e-5 && (pc2 + 0.7194).abs() < 5e-5);
    /// ```
    pub fn pc(&self, target: &Target) -> (f64, f64) {
        self.pc_from(target.poisson_ratio(), target.yield_stress() / target.youngs_modulus())
    }

    /// Pc1 and Pc2 from Poisson's ratio nu and Y0/E (the Monte Carlo inner loop,
    /// which has no [`Target`] to hand).
    pub fn pc_from(&self, nu: f64, yield_over_modulus: f64) -> (f64, f64) {
        let pc1 = 1.5
            - (1.0f64 / 3.0).powf(5.0 / 3.0) * (1.0 - 2.0 * nu) * (13.0 - 5.0 * nu) / (1.0 - nu).powf(5.0 / 3.0)
                * yield_over_modulus.cbrt();
        let pc2 = -(2.0 / 9.0) * ((1.0 - 2.0 * nu) * ((1.0 + nu) / (1.0 - nu)).powi(5)).sqrt();
        (pc1, pc2)
    }

    /// b0(v) = b0_at_rest + slope * v: (Pc1, Pc2 / c) with slope in s/m.
    pub fn coefficients(&self, target: &Target) -> (f64, f64) {
        let (pc1, pc2) = self.pc(target);
        (pc1, pc2 / target.wave_speed())
    }
}
