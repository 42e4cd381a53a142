//! b0 as a polynomial in the impact velocity, with the range it was fitted on.
//!
//! The coefficients are for the scaled speed u = (v0 - center) / scale (m/s; the
//! paper's laws in km/s have center 0 and scale 1000, a fitted law is centred on
//! its data), ascending powers: b0 = sum c_i u^i, evaluated by Horner's rule.
//! Keeping the basis scaled makes the coefficients O(1) and well conditioned
//! while v0 stays SI.
//!
//! Shaw (2012) eq. 19 (0.4 GPa): b0 = 0.0019 v^4 - 0.0373 v^3 + 0.2860 v^2 - 1.0059 v + 1.8603,
//! v in km/s, fitted on 0.5-2.5 km/s. Outside that range a quartic does not tend to
//! the physical limit 0.5, so penfit warns whenever it is used there.

use crate::error::{positive, ParamError};

/// A polynomial b0(v0).
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    coefficients: Vec<f64>,
    center: f64,
    scale: f64,
    /// 1/scale, so evaluation multiplies instead of dividing.
    inv_scale: f64,
    range: Option<(f64, f64)>,
}

impl Polynomial {
    /// `b0 = sum coefficients[i] (v0/scale)^i`; `range` (m/s) is where it was fitted.
    ///
    /// # Errors
    /// [`ParamError`] if there are no coefficients, one is not finite, the scale is
    /// not positive, or the range is not an increasing pair of finite speeds.
    ///
    /// # Example
    /// ```
    /// // The paper's linear law for 0.4 GPa, v in km/s.
    /// let p = penfit::b0::Polynomial::new(vec![1.2854, -0.1971], 1000.0, Some((500.0, 2500.0))).unwrap();
    /// assert!((p.eval(1000.0) - 1.0883).abs() < 1e-12);
    /// ```
    pub fn new(coefficients: Vec<f64>, scale: f64, range: Option<(f64, f64)>) -> Result<Self, ParamError> {
        if coefficients.is_empty() {
            return Err(ParamError::new("number of polynomial coefficients", 0.0, "at least 1"));
        }
        if let Some(c) = coefficients.iter().find(|c| !c.is_finite()) {
            return Err(ParamError::new("polynomial coefficient", *c, "finite"));
        }
        positive("polynomial velocity scale (m/s)", scale)?;
        if let Some((lo, hi)) = range {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(ParamError::new(
                    "upper end of the fitted range (m/s)",
                    hi,
                    "finite and above the lower end (>= 0)",
                ));
            }
        }
        Ok(Polynomial {
            coefficients,
            center: 0.0,
            scale,
            inv_scale: 1.0 / scale,
            range,
        })
    }

    /// As [`Polynomial::new`] in the basis u = (v0 - center)/scale.
    ///
    /// # Errors
    /// As [`Polynomial::new`], or a center that is not finite.
    pub fn centered(
        coefficients: Vec<f64>,
        center: f64,
        scale: f64,
        range: Option<(f64, f64)>,
    ) -> Result<Self, ParamError> {
        if !center.is_finite() {
            return Err(ParamError::new("polynomial center (m/s)", center, "finite"));
        }
        Ok(Polynomial {
            center,
            ..Polynomial::new(coefficients, scale, range)?
        })
    }

    /// Center of the basis (m/s).
    pub fn center(&self) -> f64 {
        self.center
    }

    /// b0 at impact speed v0 (m/s).
    #[inline]
    pub fn eval(&self, v0: f64) -> f64 {
        let u = (v0 - self.center) * self.inv_scale;
        match self.coefficients[..] {
            // Estrin's scheme up to quartics: half the dependent multiply-adds of
            // Horner's rule, the same value to a few ulps (u is O(1) in this basis).
            [c0] => c0,
            [c0, c1] => c0 + c1 * u,
            [c0, c1, c2] => c0 + c1 * u + c2 * (u * u),
            [c0, c1, c2, c3] => (c0 + c1 * u) + (u * u) * (c2 + c3 * u),
            [c0, c1, c2, c3, c4] => {
                let u2 = u * u;
                (c0 + c1 * u) + u2 * (c2 + c3 * u) + (u2 * u2) * c4
            }
            ref c => c.iter().rev().fold(0.0, |acc, k| acc * u + k),
        }
    }

    /// Degree (number of coefficients - 1).
    pub fn degree(&self) -> usize {
        self.coefficients.len() - 1
    }

    /// Coefficients of (v0/scale)^i, ascending.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Velocity scale (m/s).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The fitted range (m/s), if known.
    pub fn range(&self) -> Option<(f64, f64)> {
        self.range
    }
}
