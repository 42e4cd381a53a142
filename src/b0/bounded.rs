//! A bounded b0 law that tends to the modified-Bernoulli limit at high speed:
//!
//! ```text
//! b0(v0) = b_inf + d exp(-v0 / v_s),   b_inf = 0.5 unless stated
//! ```
//!
//! Unlike a polynomial it cannot run away outside its data: b0 stays between
//! b_inf and b_inf + d for every v0 >= 0, and tends to b_inf as v0 grows
//! (docs/physics.md, resistive force: b0 -> 0.5 as v0 approaches the elastic wave speed).

use crate::error::{non_negative, positive, ParamError};

/// b_inf + d exp(-v0 / v_s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounded {
    limit: f64,
    amplitude: f64,
    speed_scale: f64,
}

impl Bounded {
    /// The law with high-speed limit `limit` (usually 0.5), excess `amplitude` d
    /// at v0 = 0, and decay speed `speed_scale` v_s (m/s).
    ///
    /// # Errors
    /// [`ParamError`] if the limit or amplitude is negative or not finite, or the
    /// speed scale is not positive.
    pub fn new(limit: f64, amplitude: f64, speed_scale: f64) -> Result<Self, ParamError> {
        non_negative("bounded-law limit b_inf", limit)?;
        non_negative("bounded-law amplitude d", amplitude)?;
        positive("bounded-law speed scale v_s (m/s)", speed_scale)?;
        Ok(Bounded {
            limit,
            amplitude,
            speed_scale,
        })
    }

    /// b0 at impact speed v0 (m/s).
    pub fn eval(&self, v0: f64) -> f64 {
        self.limit + self.amplitude * (-v0 / self.speed_scale).exp()
    }

    /// b_inf.
    pub fn limit(&self) -> f64 {
        self.limit
    }
    /// d.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// v_s (m/s).
    pub fn speed_scale(&self) -> f64 {
        self.speed_scale
    }
}
