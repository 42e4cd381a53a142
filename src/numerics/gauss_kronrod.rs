//! Adaptive Gauss-Kronrod (7-point Gauss, 15-point Kronrod) quadrature.
//!
//! Globally adaptive: the interval with the largest error estimate is bisected until
//! the summed estimate meets `max(abs_tol, rel_tol * |I|)`. The error estimate of an
//! interval is |K15 - G7|, the error of the embedded Gauss rule, so it is
//! conservative for the Kronrod value that is returned.
//!
//! ## Reference
//! Piessens, de Doncker-Kapenga, Ueberhuber & Kahaner, QUADPACK (1983), rule QK15.

use thiserror::Error;

/// Nodes of the 15-point Kronrod rule on [-1, 1] (non-negative half).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights matching `XGK`.
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights for the nodes XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// Failure of the adaptive quadrature.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum QuadratureError {
    /// The integrand returned NaN or an infinity.
    #[error("the integrand is not finite at x = {x}")]
    NonFinite {
        /// The abscissa where it is not finite.
        x: f64,
    },
    /// The tolerance was not met within the interval budget.
    #[error("quadrature did not reach the tolerance {tolerance:e} in {intervals} intervals (estimate {estimate:e})")]
    NotConverged {
        /// The relative tolerance asked for.
        tolerance: f64,
        /// The interval budget.
        intervals: usize,
        /// The last estimate of the integral.
        estimate: f64,
    },
}

/// Value of an integral with its error estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integral {
    /// The integral's value.
    pub value: f64,
    /// Absolute error estimate.
    pub error: f64,
    /// Integrand evaluations used.
    pub evaluations: usize,
}

#[derive(Clone, Copy)]
struct Piece {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

fn rule<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> Result<Piece, QuadratureError> {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let fc = f(centre);
    if !fc.is_finite() {
        return Err(QuadratureError::NonFinite { x: centre });
    }
    let mut kronrod = WGK[7] * fc;
    let mut gauss = WG[3] * fc;
    for j in 0..7 {
        let dx = half * XGK[j];
        let (x1, x2) = (centre - dx, centre + dx);
        let (f1, f2) = (f(x1), f(x2));
        if !f1.is_finite() {
            return Err(QuadratureError::NonFinite { x: x1 });
        }
        if !f2.is_finite() {
            return Err(QuadratureError::NonFinite { x: x2 });
        }
        kronrod += WGK[j] * (f1 + f2);
        if j % 2 == 1 {
            gauss += WG[j / 2] * (f1 + f2);
        }
    }
    Ok(Piece {
        a,
        b,
        value: kronrod * half,
        error: ((kronrod - gauss) * half).abs(),
    })
}

/// Integrates `f` over [a, b] to `max(abs_tol, rel_tol * |I|)`.
///
/// At most `max_intervals` intervals are used (each costs 15 evaluations).
///
/// # Errors
/// [`QuadratureError::NonFinite`] if `f` is NaN or infinite at a node;
/// [`QuadratureError::NotConverged`] if the budget runs out.
///
/// # Example
/// ```
/// let i = penfit::numerics::integrate(|x: f64| x.sin(), 0.0, std::f64::consts::PI, 0.0, 1e-12, 100).unwrap();
/// assert!((i.value - 2.0).abs() < 1e-12);
/// ```
pub fn integrate<F: Fn(f64) -> f64>(
    f: F,
    a: f64,
    b: f64,
    abs_tol: f64,
    rel_tol: f64,
    max_intervals: usize,
) -> Result<Integral, QuadratureError> {
    if a == b {
        return Ok(Integral {
            value: 0.0,
            error: 0.0,
            evaluations: 0,
        });
    }
    let mut pieces = vec![rule(&f, a, b)?];
    let mut evaluations = 15;
    loop {
        let value: f64 = pieces.iter().map(|p| p.value).sum();
        let error: f64 = pieces.iter().map(|p| p.error).sum();
        let tolerance = abs_tol.max(rel_tol * value.abs());
        // A round-off floor: nothing better than a few ulps of the sum of |pieces|.
        let floor = 50.0 * f64::EPSILON * pieces.iter().map(|p| p.value.abs()).sum::<f64>();
        if error <= tolerance || error <= floor {
            return Ok(Integral {
                value,
                error: error.max(floor),
                evaluations,
            });
        }
        if pieces.len() >= max_intervals {
            return Err(QuadratureError::NotConverged {
                tolerance,
                intervals: pieces.len(),
                estimate: error,
            });
        }
        let worst = pieces
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.error.total_cmp(&y.1.error))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let p = pieces.swap_remove(worst);
        let mid = 0.5 * (p.a + p.b);
        pieces.push(rule(&f, p.a, mid)?);
        pieces.push(rule(&f, mid, p.b)?);
        evaluations += 30;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_rule_is_exact_for_degree_22() {
        let p = rule(&|x: f64| x.powi(22), 0.0, 1.0).unwrap();
        assert!((p.value - 1.0 / 23.0).abs() < 1e-15);
    }

    #[test]
    fn peaked_integrand_converges() {
        // Integral of 1/(1+x^2) over [0, 1000] = atan(1000)
        let i = integrate(|x: f64| 1.0 / (1.0 + x * x), 0.0, 1000.0, 0.0, 1e-12, 500).unwrap();
        assert!((i.value - 1000f64.atan()).abs() < 1e-11);
    }

    #[test]
    fn nan_integrand_is_an_error() {
        let e = integrate(|x: f64| (x - 0.5).ln(), 0.0, 1.0, 0.0, 1e-10, 10).unwrap_err();
        assert!(matches!(e, QuadratureError::NonFinite { .. }));
    }

    #[test]
    fn budget_exhaustion_is_an_error() {
        let e = integrate(|x: f64| (50.0 * x).sin(), 0.0, 10.0, 0.0, 1e-14, 2).unwrap_err();
        assert!(matches!(e, QuadratureError::NotConverged { .. }));
    }
}
