//! The crater of an SPH shot as a chart: the target's particles near the
//! nose, coloured by plastic strain, with the projectile's outline.

use crate::nose::Nose;
use crate::sph::nose_surface::NoseSurface;
use crate::sph::snapshot::FinalState;
use crate::sph::SphError;

use super::svg::{Chart, Series};

/// Bands of plastic strain, each drawn in its own colour.
const BANDS: [(f64, f64, &str, &str); 5] = [
    (0.0, 1e-6, "elastic", "#bbbbbb"),
    (1e-6, 0.1, "plastic strain < 0.1", "#1f77b4"),
    (0.1, 0.5, "0.1 - 0.5", "#2ca02c"),
    (0.5, 1.5, "0.5 - 1.5", "#ff7f0e"),
    (1.5, f64::INFINITY, ">= 1.5", "#d62728"),
];

/// The crater as a chart: the particles within three projectile diameters of
/// the axis and down to three diameters below the nose, banded by plastic
/// strain, and the projectile's outline (nose tip at `depth` m below the
/// surface, diameter `diameter` m, the nose's profile). Radius and depth in mm.
///
/// # Errors
/// As [`NoseSurface::new`], for a curved nose whose surface cannot be sampled.
pub fn crater_chart(
    state: &FinalState,
    depth: f64,
    diameter: f64,
    nose: &Nose,
    title: &str,
) -> Result<Chart, SphError> {
    let surface = match nose {
        Nose::Flat(_) => None,
        curved => Some(NoseSurface::new(curved, 0.5 * diameter)?),
    };
    let nose = surface.as_ref();
    let p = state;
    let r_max = 3.0 * diameter;
    let z_min = -(depth + 3.0 * diameter);
    let mut series = Vec::new();
    for (lo, hi, name, color) in BANDS {
        let points: Vec<(f64, f64)> = (0..p.r.len())
            .filter(|&i| p.r[i] <= r_max && p.z[i] >= z_min)
            .filter(|&i| p.plastic_strain[i] >= lo && p.plastic_strain[i] < hi)
            .map(|i| (p.r[i] * 1e3, p.z[i] * 1e3))
            .collect();
        if !points.is_empty() {
            series.push(Series::Points {
                name: name.to_string(),
                color,
                points,
                errors: None,
            });
        }
    }
    let (a, f) = (0.5 * diameter * 1e3, -depth * 1e3);
    let mut outline: Vec<(f64, f64)> = match nose {
        Some(n) => n.points().iter().map(|q| (q[0] * 1e3, f + q[1] * 1e3)).collect(),
        None => vec![(0.0, f), (a, f)],
    };
    let shoulder = outline.last().map_or(f, |q| q.1);
    outline.push((a, shoulder + 2.0 * diameter * 1e3));
    series.push(Series::Line {
        name: "projectile".to_string(),
        color: "#000000",
        points: outline,
        dashed: false,
    });
    Ok(Chart {
        title: title.to_string(),
        x_label: "radius r (mm)".to_string(),
        y_label: "axial position z (mm)".to_string(),
        log_x: false,
        log_y: false,
        equal_aspect: true,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::solid::Particles;

    #[test]
    fn the_crater_chart_bands_particles_by_plastic_strain() {
        let mut p = Particles::rings(4, 4, 1e-3, -3.5e-3, 2710.0);
        p.plastic_strain[0] = 2.0;
        p.plastic_strain[1] = 0.3;
        let chart = crater_chart(&FinalState::of(&p), 1e-3, 2e-3, &Nose::Flat(crate::nose::Flat), "t").unwrap();
        let count = |want: &str| {
            chart.series.iter().find_map(|s| match s {
                Series::Points { name, points, .. } if name == want => Some(points.len()),
                _ => None,
            })
        };
        assert_eq!(count(">= 1.5"), Some(1));
        assert_eq!(count("0.1 - 0.5"), Some(1));
        assert_eq!(count("elastic"), Some(14));
        assert_eq!(count("0.5 - 1.5"), None);
        assert!(chart.render().contains("projectile"));
    }
}
