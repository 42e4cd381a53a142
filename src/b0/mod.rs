//! Laws for the hydrodynamic coefficient b0 of sigma_n = A0*Y0 + b0*rho_t*(v.n)^2.
//!
//! Two kinds (docs/physics.md, resistive force):
//! - b0 set by the impact velocity v0 and constant during a shot (constant,
//!   polynomial, linear, bounded). The motion then has a closed form.
//! - b0 set by the instantaneous velocity v (Masri-Durban). The motion needs
//!   quadrature or an ODE.

mod bounded;
mod constant;
mod library;
mod masri_durban;
mod polynomial;

pub use bounded::Bounded;
pub use constant::Constant;
pub use library::{LawError, LawLibrary, LawSpec, NamedLaw, SHIPPED_LAWS_TOML};
pub use masri_durban::MasriDurban;
pub use polynomial::Polynomial;

use crate::error::PhysicsError;
use crate::target::Target;
use crate::warning::Warning;

/// A b0 law.
#[derive(Debug, Clone, PartialEq)]
pub enum B0Law {
    /// One value for every shot.
    Constant(Constant),
    /// Polynomial in v0 (linear is degree 1), with the range it was fitted on.
    Polynomial(Polynomial),
    /// 0.5 + d exp(-v0 / v_s): tends to the modified-Bernoulli limit 0.5.
    Bounded(Bounded),
    /// Masri & Durban (2005): b0 = Pc1 + Pc2 v / c at the instantaneous v.
    MasriDurban(MasriDurban),
}

/// b0 for one shot, in the form the solvers need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum B0AtShot {
    /// Constant during the shot.
    Impact(f64),
    /// b0(v) = b0_at_rest + slope * v (slope in s/m), v the instantaneous speed.
    Instantaneous {
        /// b0 at v = 0.
        b0_at_rest: f64,
        /// d b0 / d v (s/m).
        slope: f64,
    },
}

impl B0AtShot {
    /// b0 at speed v (m/s).
    pub fn at(&self, v: f64) -> f64 {
        match *self {
            B0AtShot::Impact(b) => b,
            B0AtShot::Instantaneous { b0_at_rest, slope } => b0_at_rest + slope * v,
        }
    }
}

impl B0Law {
    /// Whether b0 changes during a shot (so no closed form exists).
    pub fn is_instantaneous(&self) -> bool {
        matches!(self, B0Law::MasriDurban(_))
    }

    /// The law's form as a word: constant, polynomial, linear, bounded, masri-durban.
    pub fn form(&self) -> &'static str {
        match self {
            B0Law::Constant(_) => "constant",
            B0Law::Polynomial(p) if p.degree() == 1 => "linear",
            B0Law::Polynomial(_) => "polynomial",
            B0Law::Bounded(_) => "bounded",
            B0Law::MasriDurban(_) => "masri-durban",
        }
    }

    /// b0 for a shot at impact speed v0 (m/s) into `target`, with any warnings
    /// (a polynomial used outside its fitted range). `name` labels messages.
    ///
    /// # Errors
    /// [`PhysicsError::BadB0`] if b0 is negative or not finite at v0, or (for an
    /// instantaneous law) anywhere in [0, v0].
    pub fn at_shot(&self, name: &str, v0: f64, target: &Target) -> Result<(B0AtShot, Vec<Warning>), PhysicsError> {
        let mut warnings = Vec::new();
        let value = match self {
            B0Law::Constant(c) => B0AtShot::Impact(c.value()),
            B0Law::Polynomial(p) => {
                let b = p.eval(v0);
                if let Some((lo, hi)) = p.range() {
                    if v0 < lo || v0 > hi {
                        warnings.push(Warning::OutsideFittedRange {
                            law: name.into(),
                            v0,
                            lo,
                            hi,
                            b0: b,
                        });
                    }
                }
                B0AtShot::Impact(b)
            }
            B0Law::Bounded(b) => B0AtShot::Impact(b.eval(v0)),
            B0Law::MasriDurban(m) => {
                let (b0_at_rest, slope) = m.coefficients(target);
                B0AtShot::Instantaneous { b0_at_rest, slope }
            }
        };
        for v in [v0, 0.0] {
            let b = value.at(v);
            if !(b.is_finite() && b >= 0.0) {
                return Err(PhysicsError::BadB0 {
                    law: name.into(),
                    velocity: v,
                    b0: b,
                });
            }
        }
        Ok((value, warnings))
    }
}
