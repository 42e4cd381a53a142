//! The discretisation error of a simulated number from runs at three
//! spacings: the observed order of convergence, Richardson's extrapolation
//! and Roache's grid convergence index (GCI), as in the procedure of Celik,
//! Ghia, Roache, Freitas, Coleman and Raad (2008), J. Fluids Eng.
//! 130:078001, eqs. 1-7.
//!
//! With spacings `h1 < h2 < h3` (fine to coarse), ratios `r21 = h2/h1`,
//! `r32 = h3/h2` and values `f1, f2, f3`, the differences `e21 = f2 - f1`
//! and `e32 = f3 - f2` give the observed order `p` as the fixed point of
//!
//! ```text
//! p = (ln|e32/e21| + q(p)) / ln r21,   q(p) = ln((r21^p - s)/(r32^p - s)),
//! s = sign(e32/e21)
//! ```
//!
//! (q = 0 when the ratios are equal; an order that is not positive, the
//! finer pair differing more than the coarser, is refused as divergence),
//! the extrapolated value
//! `f_ext = (r21^p f1 - f2)/(r21^p - 1)` and the fine value's index
//! `GCI = 1.25 |e21/f1| / (r21^p - 1)`, a band that holds the converged
//! value about 95% of the time. A negative `s` is oscillatory convergence:
//! the index is still given, and flagged.

/// Roache's safety factor for a three-grid study.
pub const SAFETY_FACTOR: f64 = 1.25;

/// The convergence of one number over three spacings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridConvergence {
    /// The spacing ratios r21 and r32 (> 1).
    pub ratios: (f64, f64),
    /// The observed order p.
    pub order: f64,
    /// Richardson's extrapolation of the value to zero spacing.
    pub extrapolated: f64,
    /// |f1 - f2| / |f1|: the fine pair's relative change.
    pub relative_change: f64,
    /// |f_ext - f1| / |f_ext|: the fine value's relative distance from the
    /// extrapolation.
    pub extrapolated_error: f64,
    /// The fine value's grid convergence index, relative (0.022 for 2.2%).
    pub gci_fine: f64,
    /// The differences alternate in sign (oscillatory convergence).
    pub oscillatory: bool,
    /// The fine value f1.
    pub fine: f64,
}

impl GridConvergence {
    /// The fine value's standard uncertainty, in its unit: the GCI read as
    /// a 95% band, `GCI |f1| / 1.96`.
    pub fn standard_uncertainty(&self) -> f64 {
        self.gci_fine * self.fine.abs() / 1.96
    }
}

/// Why a convergence study gives no index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConvergenceError {
    /// A spacing or a value is not a finite number, or a spacing is not > 0.
    #[error("spacings and values must be finite, the spacings > 0; got spacings {spacings:?}, values {values:?}")]
    NotFinite {
        /// The spacings, fine to coarse.
        spacings: [f64; 3],
        /// The values.
        values: [f64; 3],
    },
    /// The spacings do not refine: each must be smaller than the next.
    #[error("the spacings must go from fine to coarse, each smaller than the next; got {0:?}")]
    NotRefined([f64; 3]),
    /// Two successive values are equal, so no order can be observed.
    #[error("two successive values are equal ({values:?}): the differences give no order of convergence")]
    NoChange {
        /// The values.
        values: [f64; 3],
    },
    /// The order's fixed-point iteration found no order.
    #[error("no order of convergence fits the values {values:?} at spacing ratios {r21:.4} and {r32:.4}")]
    NoOrder {
        /// The values.
        values: [f64; 3],
        /// r21.
        r21: f64,
        /// r32.
        r32: f64,
    },
}

/// The convergence of `values` computed at `spacings`, both fine to coarse.
///
/// # Errors
/// [`ConvergenceError`] when the inputs are not finite or do not refine, two
/// successive values are equal, or no positive order fits.
pub fn grid_convergence(spacings: [f64; 3], values: [f64; 3]) -> Result<GridConvergence, ConvergenceError> {
    if !(spacings.iter().all(|h| h.is_finite() && *h > 0.0) && values.iter().all(|f| f.is_finite())) {
        return Err(ConvergenceError::NotFinite { spacings, values });
    }
    let [h1, h2, h3] = spacings;
    if !(h1 < h2 && h2 < h3) {
        return Err(ConvergenceError::NotRefined(spacings));
    }
    let [f1, f2, f3] = values;
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e21 == 0.0 || e32 == 0.0 {
        return Err(ConvergenceError::NoChange { values });
    }
    let (r21, r32) = (h2 / h1, h3 / h2);
    let s = (e32 / e21).signum();
    let no_order = ConvergenceError::NoOrder { values, r21, r32 };
    let log_ratio = (e32 / e21).abs().ln();
    // Celik et al. take |...| in the order; here a non-positive order, where
    // the finer pair differs more than the coarser, is refused as diverging.
    let mut p = log_ratio / r21.ln();
    if p <= 0.0 {
        return Err(no_order);
    }
    let mut converged = false;
    for _ in 0..200 {
        let (a, b) = (r21.powf(p) - s, r32.powf(p) - s);
        if !(a > 0.0 && b > 0.0) {
            return Err(no_order);
        }
        let next = (log_ratio + (a / b).ln()) / r21.ln();
        if !(next.is_finite() && next > 0.0) {
            return Err(no_order);
        }
        let done = (next - p).abs() <= 1e-12 * next.max(1.0);
        p = next;
        if done {
            converged = true;
            break;
        }
    }
    let growth = r21.powf(p) - 1.0;
    if !(converged && p > 0.0 && growth > 0.0) {
        return Err(no_order);
    }
    let extrapolated = (r21.powf(p) * f1 - f2) / growth;
    let relative_change = ((f1 - f2) / f1).abs();
    Ok(GridConvergence {
        ratios: (r21, r32),
        order: p,
        extrapolated,
        relative_change,
        extrapolated_error: ((extrapolated - f1) / extrapolated).abs(),
        gci_fine: SAFETY_FACTOR * relative_change / growth,
        oscillatory: s < 0.0,
        fine: f1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Celik et al. (2008), Table 1, the reattachment length phi = x/H on
    /// 18,000, 8,000 and 4,500 cells in two dimensions (so h = N^(-1/2)):
    /// r21 = 1.5, r32 = 1.333, p = 1.53, phi_ext = 6.1685, e_a = 1.5%,
    /// e_ext = 1.7%, GCI_fine = 2.2%.
    #[test]
    fn reproduces_the_worked_example_of_celik_et_al() {
        let h = |n: f64| n.powf(-0.5);
        let c = grid_convergence([h(18000.0), h(8000.0), h(4500.0)], [6.063, 5.972, 5.863]).unwrap();
        assert!((c.ratios.0 - 1.5).abs() < 1e-12 && (c.ratios.1 - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!((c.order * 100.0).round() / 100.0, 1.53);
        assert_eq!((c.extrapolated * 1e4).round() / 1e4, 6.1685);
        assert_eq!((c.relative_change * 1e3).round() / 10.0, 1.5);
        assert_eq!((c.extrapolated_error * 1e3).round() / 10.0, 1.7);
        assert_eq!((c.gci_fine * 1e3).round() / 10.0, 2.2);
        assert!(!c.oscillatory);
        assert!((c.standard_uncertainty() - c.gci_fine * 6.063 / 1.96).abs() < 1e-15);
    }

    /// A value converging exactly as f = f0 + C h^p gives back p and f0.
    #[test]
    fn an_exact_power_law_gives_its_order_and_limit() {
        for (p, ratios) in [
            (2.0f64, [1.0f64, 2.0, 4.0]),
            (0.58, [1.0, 2.0, 4.0]),
            (1.0, [1.0, 1.5, 2.7]),
        ] {
            let spacings = ratios.map(|r| 0.2e-3 * r);
            let values = spacings.map(|h| 24.0e-3 - 3.0 * h.powf(p));
            let c = grid_convergence(spacings, values).unwrap();
            assert!((c.order - p).abs() < 1e-9, "p {p}: {}", c.order);
            assert!(
                (c.extrapolated / 24.0e-3 - 1.0).abs() < 1e-9,
                "p {p}: {}",
                c.extrapolated
            );
        }
    }

    /// The flat 1 km/s shot of docs/sph.md at 0.2, 0.4 and 0.8 mm: 21.00,
    /// 18.44 and 14.62 mm give an order of 0.58 and a GCI of 31% at 0.2 mm.
    #[test]
    fn the_documented_flat_shot_has_a_gci_of_31_percent() {
        let c = grid_convergence([0.2e-3, 0.4e-3, 0.8e-3], [21.00e-3, 18.44e-3, 14.62e-3]).unwrap();
        assert_eq!((c.order * 100.0).round() / 100.0, 0.58);
        assert_eq!((c.gci_fine * 100.0).round(), 31.0);
    }

    #[test]
    fn inputs_that_give_no_index_are_clear_errors() {
        let h = [1.0, 2.0, 4.0];
        assert!(matches!(
            grid_convergence([2.0, 1.0, 4.0], [1.0, 2.0, 3.0]),
            Err(ConvergenceError::NotRefined(_))
        ));
        assert!(matches!(
            grid_convergence(h, [1.0, 1.0, 3.0]),
            Err(ConvergenceError::NoChange { .. })
        ));
        assert!(matches!(
            grid_convergence(h, [1.0, f64::NAN, 3.0]),
            Err(ConvergenceError::NotFinite { .. })
        ));
        assert!(matches!(
            grid_convergence([0.0, 2.0, 4.0], [1.0, 2.0, 3.0]),
            Err(ConvergenceError::NotFinite { .. })
        ));
        // Diverging: the coarse pair differs less than the fine one.
        let e = grid_convergence(h, [1.0, 2.0, 2.5]).unwrap_err();
        assert!(matches!(e, ConvergenceError::NoOrder { .. }), "{e:?}");
        // Oscillating differences still give an index, flagged.
        let c = grid_convergence(h, [10.0, 10.4, 9.6]).unwrap();
        assert!(c.oscillatory && c.gci_fine.is_finite() && c.gci_fine > 0.0);
    }
}
