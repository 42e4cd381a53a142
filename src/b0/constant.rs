//! Constant b0, as in Forrestal, Okajima & Luk (1988), who use b0 = 1.041 for
//! 6061-T6 aluminium.

use crate::error::{non_negative, ParamError};

/// A constant b0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    value: f64,
}

impl Constant {
    /// b0 = `value` (>= 0; 0 is the no-inertia limit B = 0).
    ///
    /// # Errors
    /// [`ParamError`] if the value is negative or not finite.
    pub fn new(value: f64) -> Result<Self, ParamError> {
        Ok(Constant {
            value: non_negative("constant b0", value)?,
        })
    }

    /// The value.
    pub fn value(&self) -> f64 {
        self.value
    }
}
