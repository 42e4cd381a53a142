//! Quantiles (statrs) and small linear-algebra helpers.

use nalgebra::{DMatrix, DVector};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// The two-sided quantile of Student's t with `dof` degrees of freedom for
/// confidence `level` (0.95 gives t_{0.975}); the normal quantile if `dof` is
/// infinite. `level` is clamped to (0, 1) so statrs never panics.
pub fn student_t_quantile(level: f64, dof: f64) -> f64 {
    let p = (0.5 + level.clamp(1e-12, 1.0 - 1e-12) / 2.0).clamp(1e-12, 1.0 - 1e-12);
    if dof.is_infinite() || dof > 1e7 {
        return Normal::new(0.0, 1.0).map_or(1.959_963_984_540_054, |n| n.inverse_cdf(p));
    }
    StudentsT::new(0.0, 1.0, dof.max(1e-3)).map_or(f64::NAN, |t| t.inverse_cdf(p))
}

/// The upper `level` quantile of the chi-square distribution with `dof` degrees
/// of freedom (0.95 and 1 give 3.8415). `level` is clamped to (0, 1) so statrs
/// never panics.
pub fn chi2_quantile(level: f64, dof: f64) -> f64 {
    let p = level.clamp(1e-12, 1.0 - 1e-12);
    ChiSquared::new(dof.max(1e-3)).map_or(f64::NAN, |c| c.inverse_cdf(p))
}

/// The standard normal quantile at probability `p`, clamped to (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    Normal::new(0.0, 1.0).map_or(f64::NAN, |n| n.inverse_cdf(p.clamp(1e-15, 1.0 - 1e-15)))
}

/// The Student-t CDF with `dof` degrees of freedom (the normal's if infinite).
pub fn student_t_cdf(x: f64, dof: f64) -> f64 {
    if dof.is_infinite() || dof > 1e7 {
        return Normal::new(0.0, 1.0).map_or(f64::NAN, |n| n.cdf(x));
    }
    StudentsT::new(0.0, 1.0, dof.max(1e-3)).map_or(f64::NAN, |t| t.cdf(x))
}

/// Weighted least squares by QR: minimises ||W^(1/2) (X c - y)||. Returns the
/// coefficients, (X^T W X)^-1, the weighted residual sum of squares and the
/// condition number of W^(1/2) X. None if X is rank-deficient.
pub(crate) fn weighted_least_squares(
    x: &DMatrix<f64>,
    y: &DVector<f64>,
    w: &DVector<f64>,
) -> Option<(DVector<f64>, DMatrix<f64>, f64, f64)> {
    let sw = w.map(f64::sqrt);
    let xw = DMatrix::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] * sw[i]);
    let yw = y.component_mul(&sw);
    let svd = xw.clone().svd(true, true);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    if smin.is_nan() || smin <= smax * 1e-12 {
        return None;
    }
    let qr = xw.clone().qr();
    let r_inv = qr.r().try_inverse()?;
    let c = &r_inv * (qr.q().transpose() * &yw);
    let inv = &r_inv * r_inv.transpose();
    let rss = (&xw * &c - &yw).norm_squared();
    Some((c, inv, rss, smax / smin))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tables() {
        assert!((student_t_quantile(0.95, f64::INFINITY) - 1.959964).abs() < 1e-6);
        assert!((student_t_quantile(0.95, 5.0) - 2.570582).abs() < 1e-6);
        assert!((student_t_quantile(0.95, 1.0) - 12.7062).abs() < 1e-3);
        assert!(student_t_quantile(2.0, 3.0).is_finite());
        // Chi-square(1) at 0.95 and chi-square(3) at 0.99 (Abramowitz and Stegun, Table 26.8).
        assert!((chi2_quantile(0.95, 1.0) - 3.841459).abs() < 1e-5);
        assert!((chi2_quantile(0.99, 3.0) - 11.344867).abs() < 1e-5);
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-6);
        // t with 4 dof: P(T < 2.776445) = 0.975.
        assert!((student_t_cdf(2.776445, 4.0) - 0.975).abs() < 1e-6);
        assert!((student_t_quantile(0.95, 4.0) - 2.776445).abs() < 1e-6);
    }

    #[test]
    fn past_1e7_degrees_of_freedom_t_is_the_normal_bit_for_bit() {
        // A stated noise gives dof = infinity; a huge finite dof takes the
        // same branch, so the two agree exactly.
        let z = student_t_quantile(0.95, f64::INFINITY);
        let normal_cdf = student_t_cdf(1.5, f64::INFINITY);
        for dof in [1e8, 1e12] {
            assert_eq!(student_t_quantile(0.95, dof).to_bits(), z.to_bits(), "dof {dof}");
            assert_eq!(student_t_cdf(1.5, dof).to_bits(), normal_cdf.to_bits(), "dof {dof}");
        }
        // Just below the switch, Student's t still differs from the normal.
        assert!(student_t_quantile(0.95, 10.0) > z + 0.2);
    }
}
