//! The target's final state, for a report to draw the crater: one CSV row per
//! particle (position, velocity, density, pressure, stress, plastic strain,
//! internal energy), written and read back.
//!
//! Units are those of the column names (mm, m/s, kg/m^3, GPa, J/kg); inside,
//! everything is SI. In axisymmetry x is the radius r and y the axial z (up, the
//! original surface at z = 0); the deviator's out-of-plane part is the hoop
//! component s_tt = -(s_rr + s_zz).

use std::fmt::Write as _;
use std::path::Path;

use super::solid::{Material, Particles};
use super::strength::von_mises;
use crate::data::Problem;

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

/// What the crater chart draws of a final state: each particle's radius and
/// axial position (m) and its plastic strain, from a run's particles or read
/// back from a snapshot CSV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FinalState {
    /// Radius r of each particle (m).
    pub r: Vec<f64>,
    /// Axial position z (m), the original surface at 0, negative into the target.
    pub z: Vec<f64>,
    /// Equivalent plastic strain (dimensionless).
    pub plastic_strain: Vec<f64>,
}

impl FinalState {
    /// The particles' positions and plastic strains.
    pub fn of(particles: &Particles) -> Self {
        FinalState {
            r: particles.x.clone(),
            z: particles.y.clone(),
            plastic_strain: particles.plastic_strain.clone(),
        }
    }

    /// Reads a snapshot CSV written by [`csv()`] (`sph run`'s `_snapshot.csv`):
    /// its `r_mm`, `z_mm` and `plastic_strain` columns, the others ignored.
    ///
    /// # Errors
    /// A [`Problem`] naming the file, and the row and column where there is
    /// one, with what was expected (units included): a missing column, a
    /// value that is not a number, a radius below 0, a plastic strain below 0,
    /// or a file with no particles.
    pub fn read_csv(path: &Path) -> Result<Self, Problem> {
        let file = path.display().to_string();
        let mut reader = csv::Reader::from_path(path)
            .map_err(|e| Problem::error(&file, None, None, format!("cannot read the snapshot: {e}")))?;
        let headers = reader
            .headers()
            .map_err(|e| Problem::error(&file, Some(1), None, format!("cannot read the header: {e}")))?
            .clone();
        let column = |name: &str, what: &str| {
            headers.iter().position(|h| h.trim() == name).ok_or_else(|| {
                Problem::error(
                    &file,
                    Some(1),
                    Some(name),
                    format!("missing column '{name}' ({what}); a snapshot's header is {HEADER}"),
                )
            })
        };
        // (index, name, what is expected, whether it must be >= 0)
        let columns = [
            (column("r_mm", "radius, mm")?, "r_mm", "a radius >= 0 in mm", true),
            (
                column("z_mm", "axial position, mm")?,
                "z_mm",
                "an axial position in mm",
                false,
            ),
            (
                column("plastic_strain", "equivalent plastic strain, dimensionless")?,
                "plastic_strain",
                "a plastic strain >= 0 (dimensionless)",
                true,
            ),
        ];
        let mut state = FinalState::default();
        for (k, record) in reader.records().enumerate() {
            // The header is row 1.
            let row = k + 2;
            let record =
                record.map_err(|e| Problem::error(&file, Some(row), None, format!("cannot read the row: {e}")))?;
            let mut values = [0.0; 3];
            for (value, &(index, name, expected, non_negative)) in values.iter_mut().zip(&columns) {
                let text = record.get(index).unwrap_or("").trim();
                let v: f64 = text.parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| {
                    Problem::error(
                        &file,
                        Some(row),
                        Some(name),
                        format!("expected {expected}, got '{text}'"),
                    )
                })?;
                if non_negative && v < 0.0 {
                    return Err(Problem::error(
                        &file,
                        Some(row),
                        Some(name),
                        format!("expected {expected}, got {v}"),
                    ));
                }
                *value = v;
            }
            state.r.push(values[0] * 1e-3);
            state.z.push(values[1] * 1e-3);
            state.plastic_strain.push(values[2]);
        }
        if state.r.is_empty() {
            return Err(Problem::error(
                &file,
                None,
                None,
                "no particles: expected one row per particle after the header",
            ));
        }
        Ok(state)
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
    fn a_snapshot_reads_back_as_the_state_it_was_written_from() {
        let mut p = Particles::rings(3, 2, 1e-3, -1.5e-3, 2710.0);
        p.plastic_strain[2] = 0.75;
        p.y[4] = -12.25e-3;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s_snapshot.csv");
        std::fs::write(&path, csv(&p, &aluminium(0.4e9))).unwrap();
        let back = FinalState::read_csv(&path).unwrap();
        let want = FinalState::of(&p);
        assert_eq!(back.r.len(), 6);
        for i in 0..6 {
            // Six decimals of a mm in the file.
            assert!(
                (back.r[i] - want.r[i]).abs() < 1e-9 && (back.z[i] - want.z[i]).abs() < 1e-9,
                "{i}"
            );
            assert!((back.plastic_strain[i] - want.plastic_strain[i]).abs() < 1e-6, "{i}");
        }
    }

    #[test]
    fn a_bad_snapshot_is_refused_naming_the_file_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let refuse = |name: &str, text: &str| {
            let path = dir.path().join(name);
            std::fs::write(&path, text).unwrap();
            FinalState::read_csv(&path).unwrap_err()
        };
        let e = refuse("a.csv", "r_mm,plastic_strain\n1,0\n");
        assert_eq!((e.row, e.column.as_deref()), (Some(1), Some("z_mm")), "{e}");
        assert!(
            e.to_string().contains("a.csv") && e.message.contains("axial position, mm"),
            "{e}"
        );
        let e = refuse("b.csv", "r_mm,z_mm,plastic_strain\n1,-2,0\n1.5,-2,x\n");
        assert_eq!((e.row, e.column.as_deref()), (Some(3), Some("plastic_strain")), "{e}");
        assert!(
            e.message.contains("got 'x'") && e.message.contains("dimensionless"),
            "{e}"
        );
        let e = refuse("c.csv", "r_mm,z_mm,plastic_strain\n-1,-2,0\n");
        assert_eq!((e.row, e.column.as_deref()), (Some(2), Some("r_mm")), "{e}");
        assert!(e.message.contains(">= 0 in mm"), "{e}");
        let e = refuse("d.csv", "r_mm,z_mm,plastic_strain\n1,NaN,0\n");
        assert_eq!((e.row, e.column.as_deref()), (Some(2), Some("z_mm")), "{e}");
        let e = refuse("e.csv", "r_mm,z_mm,plastic_strain\n");
        assert!(e.message.contains("no particles"), "{e}");
        let e = FinalState::read_csv(&dir.path().join("missing.csv")).unwrap_err();
        assert!(e.to_string().contains("missing.csv"), "{e}");
    }
}
