//! Nose factors by adaptive quadrature along a parametric profile.
//!
//! A profile is a curve s -> (x(s), r(s)) from the tip (r = 0) to the shoulder
//! (r = a), x along the axis towards the shank. With tan(theta) = x'/r' the
//! integrals of `super` become, for any parametrisation,
//! ```text
//! kA = (2/a^2) Integral r (r' + mu x') ds
//! kB = (2/a^2) Integral r r'^2 (r' + mu x') / (r'^2 + x'^2) ds
//! ```
//! which stay smooth where the surface turns parallel to the axis (r' = 0), unlike
//! the integrals over r.

use super::{NoseFactors, NoseMethod};
use crate::error::PhysicsError;
use crate::numerics::integrate;
use crate::tolerance::{NOSE_QUADRATURE_REL, QUADRATURE_MAX_INTERVALS};

/// A nose profile as a parametric curve.
pub trait NoseCurve {
    /// The parameter's range, tip first.
    fn span(&self) -> (f64, f64);
    /// [x, r, dx/ds, dr/ds] at s.
    fn point(&self, s: f64) -> [f64; 4];
}

/// kA and kB of `curve` by adaptive Gauss-Kronrod quadrature, to `rel_tol`
/// (default [`NOSE_QUADRATURE_REL`] when `None`). The base radius a is r at the
/// end of the span.
///
/// # Errors
/// [`PhysicsError::Quadrature`] if the integrand is not finite or the
/// tolerance cannot be met.
pub fn integrate_curve<C: NoseCurve + ?Sized>(
    curve: &C,
    mu: f64,
    rel_tol: Option<f64>,
) -> Result<NoseFactors, PhysicsError> {
    let tol = rel_tol.unwrap_or(NOSE_QUADRATURE_REL);
    let (s0, s1) = curve.span();
    let a = curve.point(s1)[1];
    let scale = 2.0 / (a * a);
    let ka = integrate(
        |s| {
            let [_, r, dx, dr] = curve.point(s);
            r * (dr + mu * dx)
        },
        s0,
        s1,
        0.0,
        tol,
        QUADRATURE_MAX_INTERVALS,
    )?;
    let kb = integrate(
        |s| {
            let [_, r, dx, dr] = curve.point(s);
            let norm = dr * dr + dx * dx;
            if norm == 0.0 {
                0.0
            } else {
                r * dr * dr * (dr + mu * dx) / norm
            }
        },
        s0,
        s1,
        0.0,
        tol,
        QUADRATURE_MAX_INTERVALS,
    )?;
    Ok(NoseFactors {
        ka: scale * ka.value,
        kb: scale * kb.value,
        method: NoseMethod::Quadrature,
        error: scale * ka.error.max(kb.error),
    })
}
