//! The surface of a rigid projectile's nose in the (r, z) half plane, for the
//! SPH contact of a curved nose: the signed distance from any point to it, the
//! outward normal there, and whether a point lies inside the projectile.
//!
//! Any nose of the physics core is sampled from its parametric profile
//! ([`NoseCurve`]) into a polyline of [`SEGMENTS`] chords from the tip (0, 0)
//! to the shoulder (R, L), in heights h above the tip. A chord's sagitta is
//! below 1e-4 R for the hemisphere (R (pi/2)^2 / (8 * 256^2)), far below any
//! particle spacing the solver accepts (at most R/2), so the polyline stands in
//! for the curve. Above the shoulder the projectile is a cylinder of radius R.

use super::SphError;
use crate::nose::{Nose, NoseCurve};

/// Chords in the sampled profile.
pub const SEGMENTS: usize = 256;

/// The nearest point of the nose surface to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Signed distance (m): positive outside the projectile, negative inside.
    pub distance: f64,
    /// Outward unit normal (r, z) of the surface there (pointing into the target).
    pub normal: [f64; 2],
}

/// A nose surface of shank radius R (m).
#[derive(Debug, Clone, PartialEq)]
pub struct NoseSurface {
    /// (r, h) from the tip (0, 0) to the shoulder (R, L), h and r non-decreasing.
    points: Vec<[f64; 2]>,
    radius: f64,
    length: f64,
}

impl NoseSurface {
    /// The surface of `nose` on a shank of radius R (m).
    ///
    /// # Errors
    /// [`SphError::Parameter`] if R is not positive and finite, or the profile
    /// gives a point that is not finite.
    pub fn new(nose: &Nose, radius: f64) -> Result<Self, SphError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SphError::Parameter(format!(
                "projectile radius {radius} m: expected a positive, finite length"
            )));
        }
        let unit: Vec<[f64; 2]> = match nose {
            Nose::Flat(_) => vec![[0.0, 0.0], [1.0, 0.0]],
            Nose::Hemisphere(c) => sample(c),
            Nose::Cone(c) => sample(c),
            Nose::Ogive(c) => sample(c),
            Nose::Profile(c) => sample(c),
        };
        // The curves' base radius is r at the end of the span (1 for the
        // shapes, any unit for a profile): scale it to R.
        let base = unit[unit.len() - 1][0];
        let mut points: Vec<[f64; 2]> = unit
            .iter()
            .map(|p| [p[0] / base * radius, p[1] / base * radius])
            .collect();
        if points.iter().flatten().any(|v| !v.is_finite()) || base.is_nan() || base <= 0.0 {
            return Err(SphError::Parameter(format!(
                "nose {}: its profile has a point that is not finite",
                nose.describe()
            )));
        }
        // The ends exactly: the tip on the axis at h = 0, the shoulder at R; and
        // rounding kept from making r or h decrease.
        points[0] = [0.0, 0.0];
        let last = points.len() - 1;
        points[last][0] = radius;
        for k in 1..points.len() {
            points[k][0] = points[k][0].max(points[k - 1][0]);
            points[k][1] = points[k][1].max(points[k - 1][1]);
        }
        let length = points[last][1];
        Ok(NoseSurface { points, radius, length })
    }

    /// Shank radius R (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Nose length L (m): the shoulder's height above the tip (0 for a flat face).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The profile's points (r, h) (m), tip first.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The radius of the projectile at height h above the tip (m): the nose's
    /// for 0 <= h < L, R above; 0 below the tip.
    pub fn radius_at(&self, h: f64) -> f64 {
        if h < 0.0 {
            return 0.0;
        }
        if h >= self.length {
            return self.radius;
        }
        // The first point above h; the chord into it crosses h (h rises along it).
        let k = self.points.partition_point(|p| p[1] <= h);
        let (a, b) = (self.points[k - 1], self.points[k]);
        a[0] + (h - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
    }

    /// Whether (r, h) (r >= 0, h above the tip) lies inside the projectile.
    pub fn inside(&self, r: f64, h: f64) -> bool {
        h > 0.0 && r < self.radius_at(h)
    }

    /// The nearest point of the nose surface (not the shank) to (r, h): its
    /// signed distance and outward normal.
    pub fn contact(&self, r: f64, h: f64) -> Contact {
        let mut best = (f64::INFINITY, [0.0, 0.0], 0usize);
        for (k, w) in self.points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (er, eh) = (b[0] - a[0], b[1] - a[1]);
            let len2 = er * er + eh * eh;
            let t = if len2 > 0.0 {
                (((r - a[0]) * er + (h - a[1]) * eh) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let foot = [a[0] + t * er, a[1] + t * eh];
            let d2 = (r - foot[0]).powi(2) + (h - foot[1]).powi(2);
            if d2 < best.0 {
                best = (d2, foot, k);
            }
        }
        let (d2, foot, k) = best;
        let sign = if self.inside(r, h) { -1.0 } else { 1.0 };
        let d = d2.sqrt();
        let normal = if d > 1e-9 * self.radius {
            // Along the line from the foot: continuous across the chords' joints.
            [sign * (r - foot[0]) / d, sign * (h - foot[1]) / d]
        } else {
            // On the surface: the chord's own outward normal (dh, -dr)/|.|.
            let (a, b) = (self.points[k], self.points[k + 1]);
            let (er, eh) = (b[0] - a[0], b[1] - a[1]);
            let len = (er * er + eh * eh).sqrt();
            [eh / len, -er / len]
        };
        Contact {
            distance: sign * d,
            normal,
        }
    }
}

/// [`SEGMENTS`] + 1 points (r, x) of a curve, uniform in its parameter.
fn sample<C: NoseCurve + ?Sized>(curve: &C) -> Vec<[f64; 2]> {
    let (s0, s1) = curve.span();
    (0..=SEGMENTS)
        .map(|k| {
            let s = s0 + (s1 - s0) * k as f64 / SEGMENTS as f64;
            let [x, r, _, _] = curve.point(s);
            [r, x]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nose::{Cone, Flat, Hemisphere, Ogive};

    const R: f64 = 3.2e-3;

    #[test]
    fn the_hemisphere_is_a_sphere_to_the_sampling_error() {
        // Centre on the axis at h = R: distance |p - c| - R, normal radial.
        let s = NoseSurface::new(&Nose::Hemisphere(Hemisphere), R).unwrap();
        assert!((s.length() - R).abs() < 1e-15);
        for (r, h) in [
            (0.0, -1e-3),
            (1e-3, -0.5e-3),
            (2.5e-3, 1e-3),
            (3e-3, 2.9e-3),
            (1e-3, 1e-3),
        ] {
            let (dr, dh) = (r, h - R);
            let rho = (dr * dr + dh * dh).sqrt();
            let want = rho - R;
            let c = s.contact(r, h);
            assert!(
                (c.distance - want).abs() < 2e-4 * R,
                "({r}, {h}): {} vs {want}",
                c.distance
            );
            let n = [dr / rho, dh / rho];
            assert!(
                (c.normal[0] - n[0]).abs() < 1e-2 && (c.normal[1] - n[1]).abs() < 1e-2,
                "{:?} vs {n:?}",
                c.normal
            );
            assert_eq!(s.inside(r, h), want < 0.0);
        }
        assert!((s.radius_at(0.5 * R) - (R * R - (0.5 * R) * (0.5 * R)).sqrt()).abs() < 1e-4 * R);
        assert_eq!(s.radius_at(2.0 * R), R);
        assert_eq!(s.radius_at(-1e-6), 0.0);
    }

    #[test]
    fn the_cone_and_the_flat_face_are_exact() {
        // A 30 degree half-angle cone: L = R cot 30; a point beside it is at
        // (r cos phi - h sin phi) from the generator, normal (cos phi, -sin phi).
        let phi = 30f64.to_radians();
        let s = NoseSurface::new(&Nose::Cone(Cone::new(phi).unwrap()), R).unwrap();
        assert!((s.length() - R / phi.tan()).abs() < 1e-15);
        let (r, h) = (2e-3, 2e-3);
        let c = s.contact(r, h);
        let want = r * phi.cos() - h * phi.sin();
        assert!((c.distance - want).abs() < 1e-15, "{} vs {want}", c.distance);
        assert!((c.normal[0] - phi.cos()).abs() < 1e-12 && (c.normal[1] + phi.sin()).abs() < 1e-12);
        // Below the sharp tip the nearest point is the tip itself.
        let c = s.contact(0.0, -1e-3);
        assert!((c.distance - 1e-3).abs() < 1e-15 && c.normal == [0.0, -1.0]);
        // The flat face: distance -h below it, normal straight down.
        let f = NoseSurface::new(&Nose::Flat(Flat), R).unwrap();
        assert_eq!(f.length(), 0.0);
        let c = f.contact(1e-3, -0.4e-3);
        assert!((c.distance - 0.4e-3).abs() < 1e-18 && c.normal == [0.0, -1.0]);
        assert!(f.inside(1e-3, 1e-4) && !f.inside(1e-3, -1e-4) && !f.inside(3.3e-3, 1e-4));
    }

    #[test]
    fn extreme_ogives_and_bad_radii() {
        // CRH 0.5 is the hemisphere; CRH 50 is long and slender (L = R sqrt(199)).
        let blunt = NoseSurface::new(&Nose::Ogive(Ogive::new(0.5).unwrap()), R).unwrap();
        assert!((blunt.length() - R).abs() < 1e-6 * R);
        let sharp = NoseSurface::new(&Nose::Ogive(Ogive::new(50.0).unwrap()), R).unwrap();
        assert!((sharp.length() - R * 199f64.sqrt()).abs() < 1e-9 * R);
        assert!(sharp
            .points()
            .windows(2)
            .all(|w| w[1][0] >= w[0][0] && w[1][1] >= w[0][1]));
        let c = sharp.contact(0.5 * R, 0.0);
        assert!(c.distance > 0.0 && c.normal.iter().all(|v| v.is_finite()));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(NoseSurface::new(&Nose::Flat(Flat), bad).is_err());
        }
    }
}
