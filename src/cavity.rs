//! The quasi-static coefficient A0 of the cavity-expansion stress
//! sigma_n = A0*Y0 + b0*rho_t*(v.n)^2.
//!
//! ## Reference
//! Shaw (2012) eqs. 6 and 7; Bishop, Hill & Mott (1945); Tate (1986).

use crate::error::{ParamError, ParseError, ParseKind, PhysicsError};
use crate::target::Target;

/// How A0 is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum A0Law {
    /// Spherical cavity expansion in a compressible elastic-plastic solid
    /// (Bishop-Hill-Mott; Shaw's eq. 6, confirmed by his SPH):
    /// A0 = (2/3) (1 + ln(E / (3 (1 - nu) Y0))).
    Bishop,
    /// Tate (1986), Shaw's eq. 7: A0 = 2/3 + ln(2E / (3 Y0)).
    Tate,
    /// A value given by the user or fitted.
    Given(f64),
}

impl A0Law {
    /// The law's name as printed and parsed ("bishop", "tate", or the number).
    pub fn label(&self) -> String {
        match self {
            A0Law::Bishop => "bishop".into(),
            A0Law::Tate => "tate".into(),
            A0Law::Given(v) => format!("{v}"),
        }
    }

    /// Parses "bishop", "tate" or a number.
    ///
    /// # Errors
    /// [`ParseError`] listing the accepted forms.
    pub fn parse(text: &str) -> Result<Self, ParseError> {
        let refuse = |message: String| ParseError::new(ParseKind::A0Law, message);
        match text.trim().to_ascii_lowercase().as_str() {
            "bishop" | "spherical" => Ok(A0Law::Bishop),
            "tate" => Ok(A0Law::Tate),
            other => match other.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(A0Law::Given(v)),
                Ok(v) => Err(refuse(format!("A0 = {v} must be a finite number >= 0 (dimensionless)"))),
                Err(_) => Err(refuse(format!("A0 law '{text}' is not 'bishop', 'tate' or a number"))),
            },
        }
    }

    /// A0 for this target (dimensionless). For Y0 = 0 the logarithmic laws have no
    /// finite A0, so this is `None`; [`A0Law::strength`] still has the limit 0.
    ///
    /// # Errors
    /// [`PhysicsError`] if A0 would be negative (Y0/E so large the logarithm is
    /// below -1) or a given value is not finite and >= 0.
    pub fn a0(&self, target: &Target) -> Result<Option<f64>, PhysicsError> {
        self.a0_from(target.youngs_modulus(), target.poisson_ratio(), target.yield_stress())
    }

    /// A0 from E (Pa), nu and Y0 (Pa) directly, without building a [`Target`]
    /// (the Monte Carlo inner loop). Same rules as [`A0Law::a0`].
    ///
    /// # Errors
    /// As [`A0Law::a0`].
    pub fn a0_from(&self, e: f64, nu: f64, y: f64) -> Result<Option<f64>, PhysicsError> {
        let a0 = match self {
            A0Law::Given(v) => {
                return crate::error::non_negative("A0 (dimensionless)", *v)
                    .map(Some)
                    .map_err(Into::into)
            }
            _ if y == 0.0 => return Ok(None),
            // One logarithm of the ratio; in pieces only where E/Y0 could overflow.
            A0Law::Bishop if y > 1e-200 => 2.0 / 3.0 * (1.0 + (e / (3.0 * (1.0 - nu) * y)).ln()),
            A0Law::Bishop => 2.0 / 3.0 * (1.0 + e.ln() - (3.0 * (1.0 - nu)).ln() - y.ln()),
            A0Law::Tate if y > 1e-200 => 2.0 / 3.0 + (2.0 * e / (3.0 * y)).ln(),
            A0Law::Tate => 2.0 / 3.0 + (2.0 * e / 3.0).ln() - y.ln(),
        };
        if a0 >= 0.0 {
            Ok(Some(a0))
        } else {
            Err(ParamError::new(
                "yield stress Y0 (Pa)",
                y,
                "small enough against E that the cavity-expansion A0 is >= 0",
            )
            .into())
        }
    }

    /// The quasi-static stress A0*Y0 (Pa). Tends to 0 as Y0 -> 0 (Y0 ln Y0 -> 0).
    ///
    /// # Errors
    /// As [`A0Law::a0`].
    ///
    /// # Example
    /// Shaw (2012) Table 2, aluminium-1: the cavity-expansion stress is 1.4535 GPa.
    /// ```
    /// let al1 = penfit::Target::new("al1", 2710.0, 68.9e9, 0.33, 0.4e9).unwrap();
    /// let s = penfit::A0Law::Bishop.strength(&al1).unwrap();
    /// assert!((s / 1e9 - 1.4535).abs() < 5e-4);
    /// ```
    pub fn strength(&self, target: &Target) -> Result<f64, PhysicsError> {
        Ok(self.a0(target)?.map_or(0.0, |a0| a0 * target.yield_stress()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn al(y0: f64) -> Target {
        Target::new("al", 2710.0, 68.9e9, 0.33, y0).unwrap()
    }

    #[test]
    fn bishop_reproduces_physics_md() {
        // docs/physics.md, resistive force: A0 = 3.6339 (0.4 GPa), 3.1718 (0.8 GPa).
        assert!((A0Law::Bishop.a0(&al(0.4e9)).unwrap().unwrap() - 3.6339).abs() < 5e-5);
        assert!((A0Law::Bishop.a0(&al(0.8e9)).unwrap().unwrap() - 3.1718).abs() < 5e-5);
    }

    #[test]
    fn tate_formula() {
        let a0 = A0Law::Tate.a0(&al(0.4e9)).unwrap().unwrap();
        assert!((a0 - (2.0 / 3.0 + (2.0 * 68.9e9 / 1.2e9f64).ln())).abs() < 1e-12);
    }

    #[test]
    fn no_strength_is_zero_not_nan() {
        assert_eq!(A0Law::Bishop.strength(&al(0.0)).unwrap(), 0.0);
        assert_eq!(A0Law::Tate.strength(&al(0.0)).unwrap(), 0.0);
    }

    #[test]
    fn absurd_yield_is_refused() {
        let t = Target::new("x", 1000.0, 1e9, 0.3, 5e9).unwrap();
        assert!(A0Law::Bishop.a0(&t).is_err());
        assert!(A0Law::Given(f64::NAN).a0(&t).is_err());
        // A given A0 is checked where it is parsed, as a flag or a key.
        assert_eq!(A0Law::parse("1.2"), Ok(A0Law::Given(1.2)));
        assert_eq!(
            A0Law::parse("-1").unwrap_err(),
            ParseError::new(ParseKind::A0Law, "A0 = -1 must be a finite number >= 0 (dimensionless)")
        );
        assert!(A0Law::parse("inf").is_err() && A0Law::parse("NaN").is_err());
    }
}
