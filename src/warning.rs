//! Warnings: results that are computed but deserve a word of caution.

use std::fmt;

/// A caution attached to a prediction.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A polynomial b0 law was evaluated outside the range it was fitted on.
    OutsideFittedRange {
        /// The law's name.
        law: String,
        /// Impact speed (m/s).
        v0: f64,
        /// Fitted range (m/s).
        lo: f64,
        /// Fitted range (m/s).
        hi: f64,
        /// The extrapolated b0.
        b0: f64,
    },
    /// v0/c is above the rigid-projectile limit.
    NotRigid {
        /// Impact speed (m/s).
        v0: f64,
        /// v0 / c.
        ratio: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::OutsideFittedRange { law, v0, lo, hi, b0 } => {
                write!(
                    f,
                    "b0 law '{law}' used at v0 = {:.3} km/s, outside its fitted range {:.3}-{:.3} km/s: \
                     extrapolated b0 = {b0:.4}",
                    v0 / 1e3,
                    lo / 1e3,
                    hi / 1e3
                )?;
                if *b0 < 0.5 && *v0 > *hi {
                    write!(f, ", below the modified-Bernoulli limit 0.5 that b0 tends to at high speed")?;
                } else if *v0 > *hi {
                    write!(f, "; a polynomial does not respect the high-speed limit b0 -> 0.5")?;
                }
                Ok(())
            }
            Warning::NotRigid { v0, ratio } => write!(
                f,
                "v0 = {:.3} km/s is {ratio:.3} of the elastic wave speed; above {} the projectile is unlikely to stay rigid",
                v0 / 1e3,
                crate::tolerance::RIGID_LIMIT_V_OVER_C
            ),
        }
    }
}
