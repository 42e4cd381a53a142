//! The target's final state, for a report to draw the crater: one CSV row per
//! particle (position, velocity, density, pressure, stress, plastic strain,
//! internal energy) and an SVG chart of the particles near the nose, coloured by
//! plastic strain, with the projectile's outline.
//!
//! Units are those of the column names (mm, m/s, kg/m^3, GPa, J/kg); inside,
//! everything is SI. In axisymmetry x is the radius r and y the axial z (up, the
//! original surface at z = 0); the deviator's out-of-plane part is the hoop
//! component s_tt = -(s_rr + s_zz).

use std::fmt::Write as _;

use super::nose_surface::NoseSurface;
use super::solid::{Material, Particles};
use super::strength::von_mises;
use crate::report::svg::{Chart, Series};

/// The snapshot's CSV header.
pub const HEADER: &str = "r_mm,z_mm,v_r_m_s,v_z_m_s,density_kg_m3,pressure_gpa,s_rr_gpa,s_zz_gpa,s_rz_gpa,s_tt_gpa,von_mises_gpa,plastic_strain,internal_energy_j_kg";

/// The particles as CSV text (header, then one row per particle).
pub fn csv(particles: &Particles, material: &Material) -> String {
    let p = particles;
    let mut out = String::with_capacity(160 * (p.len() + 1));
    out.push_str(HEADER);
    out.push('\n');
    for i in 0..p.len() {
        let s = p.s[i];
        let pressure = material.pressure(p.rho[i], p.e[i]);
        let _ = writeln!(
            out,
            "{:.6},{:.6},{:.4},{:.4},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4}",
            p.x[i] * 1e3,
            p.y[i] * 1e3,
            p.vx[i],
            p.vy[i],
            p.rho[i],
            pressure * 1e-9,
            s[0] * 1e-9,
            s[1] * 1e-9,
            s[2] * 1e-9,
            -(s[0] + s[1]) * 1e-9,
            von_mises(&s) * 1e-9,
            p.plastic_strain[i],
            p.e[i],
        );
    }
    out
}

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
/// surface, diameter `diameter` m; the nose's profile if given, else a flat
/// face). Radius and depth in mm.
pub fn crater_chart(
    particles: &Particles,
    depth: f64,
    diameter: f64,
    nose: Option<&NoseSurface>,
    title: &str,
) -> Chart {
    let p = particles;
    let r_max = 3.0 * diameter;
    let z_min = -(depth + 3.0 * diameter);
    let mut series = Vec::new();
    for (lo, hi, name, color) in BANDS {
        let points: Vec<(f64, f64)> = (0..p.len())
            .filter(|&i| p.x[i] <= r_max && p.y[i] >= z_min)
            .filter(|&i| p.plastic_strain[i] >= lo && p.plastic_strain[i] < hi)
            .map(|i| (p.x[i] * 1e3, p.y[i] * 1e3))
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
    Chart {
        title: title.to_string(),
        x_label: "radius r (mm)".to_string(),
        y_label: "axial position z (mm)".to_string(),
        log_x: false,
        log_y: false,
        series,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::penetration::aluminium;

    #[test]
    fn rows_carry_si_state_in_the_header_units() {
        let mut p = Particles::rings(2, 1, 1e-3, -0.5e-3, 2710.0);
        p.s[1] = [1e8, -3e8, 2e8];
        p.plastic_strain[1] = 0.25;
        p.rho[1] = 2800.0;
        let m = aluminium(0.4e9);
        let text = csv(&p, &m);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], HEADER);
        let row: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(row.len(), HEADER.split(',').count());
        assert!((row[0] - 1.5).abs() < 1e-9, "r = 1.5 mm, got {}", row[0]);
        assert!((row[1] + 0.5).abs() < 1e-9);
        assert!((row[5] - m.eos.pressure(2800.0, 0.0) * 1e-9).abs() < 1e-6);
        assert!((row[6] - 0.1).abs() < 1e-9 && (row[7] + 0.3).abs() < 1e-9 && (row[8] - 0.2).abs() < 1e-9);
        // The hoop component closes the trace.
        assert!((row[9] - 0.2).abs() < 1e-9);
        assert!((row[10] - von_mises(&p.s[1]) * 1e-9).abs() < 1e-6);
        assert_eq!(row[11], 0.25);
    }

    #[test]
    fn the_crater_chart_bands_particles_by_plastic_strain() {
        let mut p = Particles::rings(4, 4, 1e-3, -3.5e-3, 2710.0);
        p.plastic_strain[0] = 2.0;
        p.plastic_strain[1] = 0.3;
        let chart = crater_chart(&p, 1e-3, 2e-3, None, "t");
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
