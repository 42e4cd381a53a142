//! Tangent-ogive nose of calibre-radius-head psi = s / D0 (s the ogive radius).
//!
//! With theta0 = asin((2 psi - 1) / (2 psi)) (docs/physics.md, nose factors):
//! ```text
//! kA = 1 + 4 mu psi^2 (pi/2 - theta0) - mu (2 psi - 1) sqrt(4 psi - 1)
//! kB = [ (8 psi - 1) + 24 mu psi^4 (pi/2 - theta0)
//!        - mu (2 psi - 1)(6 psi^2 + 4 psi - 1) sqrt(4 psi - 1) ] / (24 psi^2)
//! ```
//! pi/2 - theta0 is evaluated as 2 asin(1 / (2 sqrt(psi))), which keeps its
//! digits as psi grows. psi = 1/2 is the hemisphere.
//!
//! Limit: the friction terms cancel, by a factor of about psi in kA and 2 psi^2
//! in kB, so the closed form loses 2 log10(psi) digits in kB (measured: 2.6e-8
//! relative at psi = 1e4). Up to psi = [`CLOSED_FORM_MAX_CRH`] (error below
//! 5e-12) the closed form is used; above it, adaptive quadrature along the arc,
//! which keeps 1e-13.

use super::{integrate_curve, NoseCurve, NoseFactors, NoseMethod};
use crate::error::ParamError;

/// Largest CRH at which the closed form is used (its kB error there is about
/// 4e-12 relative).
pub const CLOSED_FORM_MAX_CRH: f64 = 100.0;

/// A tangent-ogive nose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ogive {
    crh: f64,
}

impl Ogive {
    /// An ogive of calibre-radius-head psi >= 1/2.
    ///
    /// # Errors
    /// [`ParamError`] if psi is not finite or below 1/2.
    pub fn new(crh: f64) -> Result<Self, ParamError> {
        if crh.is_finite() && crh >= 0.5 {
            Ok(Ogive { crh })
        } else {
            Err(ParamError::new(
                "ogive calibre-radius-head psi = s/D0",
                crh,
                "finite and >= 0.5",
            ))
        }
    }

    /// An ogive of radius s (m) on a shank of diameter D0 (m).
    ///
    /// # Errors
    /// As [`Ogive::new`], or if either length is not positive.
    pub fn from_radius(radius: f64, diameter: f64) -> Result<Self, ParamError> {
        crate::error::positive("ogive radius s (m)", radius)?;
        crate::error::positive("shank diameter D0 (m)", diameter)?;
        Ogive::new(radius / diameter)
    }

    /// Calibre-radius-head psi.
    pub fn crh(&self) -> f64 {
        self.crh
    }

    /// pi/2 - theta0, the arc's angular extent.
    fn arc(&self) -> f64 {
        2.0 * (0.5 / self.crh.sqrt()).asin()
    }

    /// The factors for friction mu: the closed form up to CRH
    /// [`CLOSED_FORM_MAX_CRH`], quadrature along the arc above it (see the module
    /// documentation).
    ///
    /// # Example
    /// docs/physics.md, nose factors: s = 21.3 mm on D0 = 7.1 mm is psi = 3; mu = 0.04.
    /// ```
    /// let f = penfit::nose::Ogive::new(3.0).unwrap().factors(0.04);
    /// assert!((f.ka - 1.18006).abs() < 5e-6 && (f.kb - 0.117717).abs() < 5e-7);
    /// ```
    pub fn factors(&self, mu: f64) -> NoseFactors {
        if self.crh > CLOSED_FORM_MAX_CRH {
            // The arc integrand is smooth and bounded, so the quadrature cannot fail;
            // fall back to the closed form only as a guard.
            if let Ok(f) = integrate_curve(self, mu, None) {
                return f;
            }
        }
        self.closed_form(mu)
    }

    /// The closed form alone, at any CRH (see the module documentation for its
    /// accuracy at large CRH).
    pub fn closed_form(&self, mu: f64) -> NoseFactors {
        let p = self.crh;
        let arc = self.arc();
        let root = (4.0 * p - 1.0).sqrt();
        let ka = 1.0 + 4.0 * mu * p * p * arc - mu * (2.0 * p - 1.0) * root;
        let kb = ((8.0 * p - 1.0) + 24.0 * mu * p.powi(4) * arc
            - mu * (2.0 * p - 1.0) * (6.0 * p * p + 4.0 * p - 1.0) * root)
            / (24.0 * p * p);
        NoseFactors {
            ka,
            kb,
            method: NoseMethod::ClosedForm,
            error: 4.0 * f64::EPSILON * p.max(1.0).powi(2) * ka,
        }
    }
}

impl NoseCurve for Ogive {
    /// Parametrised by the arc angle u in [0, pi/2 - theta0] from the tip, a = 1:
    /// with ogive radius S = 2 psi, nose length L = sqrt(4 psi - 1) and t = arc - u,
    /// x = L - S sin t, r = 1 - S + S cos t.
    fn span(&self) -> (f64, f64) {
        (0.0, self.arc())
    }
    fn point(&self, u: f64) -> [f64; 4] {
        let big_s = 2.0 * self.crh;
        let length = (4.0 * self.crh - 1.0).sqrt();
        let t = self.arc() - u;
        let (sin, cos) = t.sin_cos();
        // 1 - S + S cos t = S (cos t - cos t_max) with cos t_max = 1 - 1/S; written as a
        // difference of cosines to keep its digits near the tip.
        let r = 2.0 * big_s * (0.5 * (self.arc() + t)).sin() * (0.5 * u).sin();
        [length - big_s * sin, r, big_s * cos, big_s * sin]
    }
}
