//! The cubic B-spline smoothing kernel in two dimensions (Monaghan and
//! Lattanzio 1985), support radius 2h, normalised by 10/(7 pi h^2).

use super::SphError;

/// W(r, h) and its radial derivative for one smoothing length h (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    norm: f64,
}

impl CubicSpline {
    /// For smoothing length h > 0 (m).
    ///
    /// # Errors
    /// [`SphError::Parameter`] if h is not positive and finite.
    pub fn new(h: f64) -> Result<Self, SphError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SphError::Parameter(format!(
                "smoothing length h = {h} m: expected a positive, finite length"
            )));
        }
        Ok(CubicSpline {
            h,
            inv_h: 1.0 / h,
            norm: 10.0 / (7.0 * std::f64::consts::PI * h * h),
        })
    }

    /// The smoothing length h (m).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The support radius 2h (m).
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W at distance r (1/m^2).
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        // The spline as (2 - q)+^3 / 4 - (1 - q)+^3, the textbook pieces
        // (1 - 3q^2/2 + 3q^3/4 below q = 1, (2 - q)^3/4 to q = 2) in one
        // expression: no branch for the pair loop to mispredict.
        let q = r * self.inv_h;
        let (a, b) = ((2.0 - q).max(0.0), (1.0 - q).max(0.0));
        self.norm * (0.25 * a * a * a - b * b * b)
    }

    /// dW/dr at distance r (1/m^3); the gradient with respect to the first
    /// particle is dW/dr times the unit vector from the second to the first.
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        // 3 (1 - q)+^2 - 3/4 (2 - q)+^2: -3q + 9q^2/4 below q = 1 and
        // -3/4 (2 - q)^2 to q = 2, without a branch (as `w`).
        let q = r * self.inv_h;
        let (a, b) = ((2.0 - q).max(0.0), (1.0 - q).max(0.0));
        self.norm * self.inv_h * (3.0 * b * b - 0.75 * a * a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_integrates_to_one_and_its_derivative_is_consistent() {
        // Integral over the plane, 2 pi r W(r) dr, by the midpoint rule.
        let k = CubicSpline::new(0.7).unwrap();
        let n = 200_000;
        let dr = k.support() / n as f64;
        let total: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                2.0 * std::f64::consts::PI * r * k.w(r) * dr
            })
            .sum();
        assert!((total - 1.0).abs() < 1e-9, "integral {total}");
        // dW/dr against central differences, across both branches.
        for i in 1..40 {
            let r = i as f64 * 0.035;
            let fd = (k.w(r + 1e-7) - k.w(r - 1e-7)) / 2e-7;
            assert!((fd - k.dw_dr(r)).abs() < 1e-6 * k.dw_dr(0.7).abs(), "r = {r}");
        }
        // The branch-free form against the textbook pieces (Monaghan and
        // Lattanzio 1985) on both sides of q = 1 and q = 2.
        for i in 0..=300 {
            let r = i as f64 * 0.005;
            let q = r / 0.7;
            let (w, dw) = if q < 1.0 {
                (1.0 - 1.5 * q * q + 0.75 * q * q * q, -3.0 * q + 2.25 * q * q)
            } else if q < 2.0 {
                (0.25 * (2.0 - q).powi(3), -0.75 * (2.0 - q).powi(2))
            } else {
                (0.0, 0.0)
            };
            let norm = 10.0 / (7.0 * std::f64::consts::PI * 0.49);
            assert!((k.w(r) - norm * w).abs() < 1e-14 * norm, "W at r = {r}");
            assert!((k.dw_dr(r) - norm / 0.7 * dw).abs() < 1e-14 * norm, "dW/dr at r = {r}");
        }
        assert_eq!(k.w(1.4), 0.0);
        assert_eq!(k.dw_dr(1.5), 0.0);
        assert!(CubicSpline::new(0.0).is_err() && CubicSpline::new(f64::NAN).is_err());
    }

    #[test]
    fn a_lattice_sum_of_the_kernel_is_close_to_one() {
        // Particles on a square lattice of spacing dx with h = 1.3 dx: the
        // discrete sum dx^2 sum W is the SPH unit (zeroth moment).
        let dx = 1e-3;
        let k = CubicSpline::new(1.3 * dx).unwrap();
        let mut sum = 0.0;
        for i in -5..=5 {
            for j in -5..=5 {
                let r = dx * ((i * i + j * j) as f64).sqrt();
                sum += dx * dx * k.w(r);
            }
        }
        assert!((sum - 1.0).abs() < 5e-3, "lattice sum {sum}");
    }
}
