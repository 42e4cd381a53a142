//! An arbitrary axisymmetric nose given as points (x, r) from the tip.
//!
//! Two readings of the points:
//! - `Linear`: straight facets between the points (truncated cones, flat tips).
//!   Each facet's integrals are exact, so no quadrature is needed.
//! - `Spline`: a smooth curve through the points: shape-preserving (Fritsch-Carlson)
//!   cubic Hermite interpolation of x and r against chord length, so both stay
//!   monotone like the data; integrated by adaptive quadrature. It converges to a
//!   smooth shape as O(h^3) or better in the point spacing.
//!
//! The points run from the tip (r = 0) to the shoulder (r = a, the shank radius);
//! x and r may not decrease. Points past the shoulder (a cylinder, r constant)
//! add friction on the shank to kA, as the physics says they would.

use std::path::Path;

use super::{integrate_curve, NoseCurve, NoseFactors, NoseMethod};
use crate::error::{ParamError, PhysicsError};

/// A nose profile file that cannot be read, or does not hold a profile.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {}{message}", file.display(), place(*row, column.as_deref()))]
pub struct ProfileError {
    /// The file.
    pub file: std::path::PathBuf,
    /// The row (1 is the header), when the problem is in one.
    pub row: Option<usize>,
    /// The column, when the problem is in one.
    pub column: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

fn place(row: Option<usize>, column: Option<&str>) -> String {
    match (row, column) {
        (Some(r), Some(c)) => format!("row {r}, column '{c}': "),
        (Some(r), None) => format!("row {r}: "),
        (None, Some(c)) => format!("column '{c}': "),
        (None, None) => String::new(),
    }
}

/// How the points are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight facets.
    #[default]
    Linear,
    /// Shape-preserving cubic through the points.
    Spline,
}

impl Interpolation {
    /// Name as printed.
    pub fn label(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Spline => "spline",
        }
    }
}

/// A nose profile given as points.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    points: Vec<[f64; 2]>,
    interpolation: Interpolation,
    /// chord-length parameter at each point, and the Hermite slopes dx/ds, dr/ds
    chord: Vec<f64>,
    slopes: Vec<[f64; 2]>,
}

impl Profile {
    /// A profile through `points` = [(x, r)] (any one length unit; only the shape
    /// matters), tip first.
    ///
    /// # Errors
    /// [`ParamError`] if there are fewer than two points, a value is not finite,
    /// the first r is not 0, x or r decreases, two consecutive points coincide, or
    /// the last r is 0.
    pub fn new(points: Vec<[f64; 2]>, interpolation: Interpolation) -> Result<Self, ParamError> {
        if points.len() < 2 {
            return Err(ParamError::new(
                "number of nose profile points",
                points.len() as f64,
                "at least 2",
            ));
        }
        for p in &points {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(ParamError::new(
                    "nose profile coordinate",
                    if p[0].is_finite() { p[1] } else { p[0] },
                    "finite",
                ));
            }
        }
        if points[0][1] != 0.0 {
            return Err(ParamError::new(
                "radius r of the first profile point (the tip)",
                points[0][1],
                "0 (the tip lies on the axis)",
            ));
        }
        for w in points.windows(2) {
            if w[1][0] < w[0][0] {
                return Err(ParamError::new(
                    "profile x (axial position)",
                    w[1][0],
                    "non-decreasing from tip to shoulder",
                ));
            }
            if w[1][1] < w[0][1] {
                return Err(ParamError::new(
                    "profile radius r",
                    w[1][1],
                    "non-decreasing from tip to shoulder",
                ));
            }
            if w[1] == w[0] {
                return Err(ParamError::new(
                    "profile point spacing",
                    0.0,
                    "> 0 (two consecutive points coincide)",
                ));
            }
        }
        let last = points[points.len() - 1][1];
        if last <= 0.0 {
            return Err(ParamError::new(
                "radius of the last profile point (the shoulder)",
                last,
                "> 0",
            ));
        }
        let mut chord = vec![0.0];
        for w in points.windows(2) {
            let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            chord.push(chord[chord.len() - 1] + d);
        }
        let slopes = (0..2)
            .map(|k| pchip_slopes(&chord, &points.iter().map(|p| p[k]).collect::<Vec<_>>()))
            .collect::<Vec<_>>();
        let slopes = (0..points.len()).map(|i| [slopes[0][i], slopes[1][i]]).collect();
        Ok(Profile {
            points,
            interpolation,
            chord,
            slopes,
        })
    }

    /// Reads a profile from a CSV file with columns `x_<unit>` and `r_<unit>`
    /// (for example `x_mm,r_mm`).
    ///
    /// # Errors
    /// [`ProfileError`] naming the file, row and column.
    pub fn from_csv(path: &Path, interpolation: Interpolation) -> Result<Self, ProfileError> {
        let refuse = |row: Option<usize>, column: Option<&str>, message: String| ProfileError {
            file: path.to_path_buf(),
            row,
            column: column.map(str::to_string),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| refuse(None, None, e.to_string()))?;
        let headers = reader.headers().map_err(|e| refuse(None, None, e.to_string()))?.clone();
        let column = |base: &str| -> Result<(usize, f64), ProfileError> {
            headers
                .iter()
                .enumerate()
                .find_map(|(i, h)| match crate::units::split_column(h) {
                    (b, Some(u)) if b == base && u.quantity == crate::units::Quantity::Length => Some((i, u.factor())),
                    _ => None,
                })
                .ok_or_else(|| {
                    refuse(
                        Some(1),
                        Some(&format!("{base}_<unit>")),
                        format!("missing; expected a length such as '{base}_mm'"),
                    )
                })
        };
        let (cx, fx) = column("x")?;
        let (cr, fr) = column("r")?;
        let mut points = Vec::new();
        for (i, rec) in reader.records().enumerate() {
            let row = i + 2;
            let rec = rec.map_err(|e| refuse(Some(row), None, e.to_string()))?;
            let get = |c: usize, f: f64| -> Result<f64, ProfileError> {
                let cell = rec.get(c).unwrap_or("");
                cell.parse::<f64>().map(|v| v * f).map_err(|_| {
                    refuse(
                        Some(row),
                        Some(&headers[c]),
                        format!("'{cell}' is not a number (expected a length)"),
                    )
                })
            };
            points.push([get(cx, fx)?, get(cr, fr)?]);
        }
        Profile::new(points, interpolation).map_err(|e| refuse(None, None, e.to_string()))
    }

    /// The points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// How the points are joined.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// kA and kB for friction mu.
    ///
    /// # Errors
    /// [`PhysicsError::Quadrature`] if the spline quadrature fails.
    pub fn factors(&self, mu: f64) -> Result<NoseFactors, PhysicsError> {
        match self.interpolation {
            Interpolation::Linear => Ok(self.facet_factors(mu)),
            Interpolation::Spline => integrate_curve(self, mu, None),
        }
    }

    fn facet_factors(&self, mu: f64) -> NoseFactors {
        let a = self.points[self.points.len() - 1][1];
        let (mut ka, mut kb) = (0.0, 0.0);
        for w in self.points.windows(2) {
            let (dx, dr) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            let mean_r = 0.5 * (w[0][1] + w[1][1]);
            ka += mean_r * (dr + mu * dx);
            kb += mean_r * dr * dr * (dr + mu * dx) / (dr * dr + dx * dx);
        }
        let scale = 2.0 / (a * a);
        NoseFactors {
            ka: scale * ka,
            kb: scale * kb,
            method: NoseMethod::ExactSegments,
            error: 4.0 * f64::EPSILON * self.points.len() as f64 * scale * ka,
        }
    }
}

impl NoseCurve for Profile {
    fn span(&self) -> (f64, f64) {
        (0.0, self.chord[self.chord.len() - 1])
    }
    fn point(&self, s: f64) -> [f64; 4] {
        let n = self.chord.len();
        let i = self.chord.partition_point(|&c| c <= s).clamp(1, n - 1) - 1;
        let h = self.chord[i + 1] - self.chord[i];
        let t = ((s - self.chord[i]) / h).clamp(0.0, 1.0);
        let (p0, p1, m0, m1) = (self.points[i], self.points[i + 1], self.slopes[i], self.slopes[i + 1]);
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        );
        let (d00, d10, d01, d11) = (
            6.0 * t2 - 6.0 * t,
            3.0 * t2 - 4.0 * t + 1.0,
            -6.0 * t2 + 6.0 * t,
            3.0 * t2 - 2.0 * t,
        );
        let v = |k: usize| h00 * p0[k] + h10 * h * m0[k] + h01 * p1[k] + h11 * h * m1[k];
        let d = |k: usize| (d00 * p0[k] + d01 * p1[k]) / h + d10 * m0[k] + d11 * m1[k];
        [v(0), v(1), d(0), d(1)]
    }
}

/// Fritsch-Carlson monotone slopes dy/ds at each knot (as in PCHIP).
fn pchip_slopes(s: &[f64], y: &[f64]) -> Vec<f64> {
    let n = s.len();
    let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    if n == 2 {
        return vec![delta[0], delta[0]];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        if delta[k - 1] * delta[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if m * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && m.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            m
        }
    };
    d[0] = end(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_and_cone_facets_are_exact() {
        let flat = Profile::new(vec![[0.0, 0.0], [0.0, 3.2]], Interpolation::Linear).unwrap();
        let f = flat.factors(0.3).unwrap();
        assert!((f.ka - 1.0).abs() < 1e-15 && (f.kb - 1.0).abs() < 1e-15, "{f:?}");
        let phi = 18.352f64.to_radians();
        let cone = Profile::new(vec![[0.0, 0.0], [1.0 / phi.tan(), 1.0]], Interpolation::Linear).unwrap();
        let exact = super::super::Cone::new(phi).unwrap().factors(0.1);
        let f = cone.factors(0.1).unwrap();
        assert!((f.ka / exact.ka - 1.0).abs() < 1e-14 && (f.kb / exact.kb - 1.0).abs() < 1e-14);
    }

    #[test]
    fn bad_profiles_are_refused() {
        assert!(Profile::new(vec![[0.0, 0.0]], Interpolation::Linear).is_err());
        assert!(Profile::new(vec![[0.0, 0.1], [1.0, 1.0]], Interpolation::Linear).is_err());
        assert!(Profile::new(vec![[0.0, 0.0], [1.0, 1.0], [0.5, 1.2]], Interpolation::Linear).is_err());
        assert!(Profile::new(vec![[0.0, 0.0], [1.0, f64::NAN]], Interpolation::Linear).is_err());
        assert!(Profile::new(vec![[0.0, 0.0], [1.0, 0.0]], Interpolation::Linear).is_err());
    }
}
