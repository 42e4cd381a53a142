//! Functions of the form f(x)/x that stay accurate as x -> 0.
//!
//! The closed-form motion contains ln(1+x)/x, atan(x)/x and tan(x)/x, whose naive
//! evaluation loses all digits (or divides 0 by 0) in the limits of no inertial
//! term and of no strength. Below the switch-over point the Taylor series is used;
//! its first omitted term is below 1e-17 relative there.

const SERIES_BELOW: f64 = 1e-4;

/// ln(1 + x) / x, with the limit 1 at x = 0. Defined for x > -1.
///
/// Series: 1 - x/2 + x^2/3 - x^3/4.
pub fn ln1p_over_x(x: f64) -> f64 {
    if x.abs() < SERIES_BELOW {
        1.0 - x * (0.5 - x * (1.0 / 3.0 - x * 0.25))
    } else {
        x.ln_1p() / x
    }
}

/// atan(x) / x, with the limit 1 at x = 0.
///
/// Series: 1 - x^2/3 + x^4/5.
pub fn atan_over_x(x: f64) -> f64 {
    if x.abs() < SERIES_BELOW {
        let x2 = x * x;
        1.0 - x2 * (1.0 / 3.0 - x2 * 0.2)
    } else {
        x.atan() / x
    }
}

/// tan(x) / x, with the limit 1 at x = 0. Defined for |x| < pi/2.
///
/// Series: 1 + x^2/3 + 2 x^4/15.
pub fn tan_over_x(x: f64) -> f64 {
    if x.abs() < SERIES_BELOW {
        let x2 = x * x;
        1.0 + x2 * (1.0 / 3.0 + x2 * (2.0 / 15.0))
    } else {
        x.tan() / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn series_and_direct_forms_agree_at_the_switch() {
        for &x in &[SERIES_BELOW * 0.999_999, SERIES_BELOW * 1.000_001] {
            assert!(rel(ln1p_over_x(x), x.ln_1p() / x) < 1e-15);
            assert!(rel(atan_over_x(x), x.atan() / x) < 1e-15);
            assert!(rel(tan_over_x(x), x.tan() / x) < 1e-15);
        }
    }

    #[test]
    fn limits_at_zero_are_one() {
        assert_eq!(ln1p_over_x(0.0), 1.0);
        assert_eq!(atan_over_x(0.0), 1.0);
        assert_eq!(tan_over_x(0.0), 1.0);
    }

    #[test]
    fn large_arguments_are_finite() {
        assert!(ln1p_over_x(1e300) > 0.0);
        assert!(atan_over_x(1e300) > 0.0);
    }
}
