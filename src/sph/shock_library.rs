//! Mie-Gruneisen constants by target name (data/sph_eos.csv): the bulk sound
//! speed c0, the Us-up slope s and Gruneisen's Gamma0 that an SPH target needs
//! beyond the rigid model's density, elastic constants and yield stress. Kept
//! apart from data/targets.csv, which holds only what the rigid model uses.

use super::SphError;

/// The shipped constants, embedded so the binary works from any directory.
pub const SHIPPED_SHOCK_CSV: &str = include_str!("../../data/sph_eos.csv");

/// Mie-Gruneisen constants of one material (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shock {
    /// Bulk sound speed c0 (m/s).
    pub c0: f64,
    /// Slope s of Us = c0 + s up.
    pub s: f64,
    /// Gruneisen's Gamma0.
    pub gamma0: f64,
}

/// Constants by target name (case-insensitive).
#[derive(Debug, Clone, Default)]
pub struct ShockLibrary {
    entries: Vec<(String, Shock)>,
}

impl ShockLibrary {
    /// The shipped table.
    pub fn shipped() -> Self {
        // The shipped file is checked by the tests, so this cannot fail.
        ShockLibrary::parse(SHIPPED_SHOCK_CSV, "data/sph_eos.csv").unwrap_or_default()
    }

    /// Reads a table with columns `name`, `c0_m_s`, `s`, `gamma0` (and any
    /// others, such as `source`, which are ignored).
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the file, row and column of the first bad
    /// cell and what was expected.
    pub fn parse(text: &str, file: &str) -> Result<Self, SphError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| SphError::Parameter(format!("{file}: {e}")))?
            .clone();
        let col = |name: &str| {
            headers
                .iter()
                .position(|h| h.eq_ignore_ascii_case(name))
                .ok_or_else(|| SphError::Parameter(format!("{file}: row 1: expected a column '{name}'")))
        };
        let (name, c0, s, gamma0) = (col("name")?, col("c0_m_s")?, col("s")?, col("gamma0")?);
        let mut entries = Vec::new();
        for (k, record) in reader.records().enumerate() {
            let row = k + 2;
            let record = record.map_err(|e| SphError::Parameter(format!("{file}: row {row}: {e}")))?;
            let cell = |i: usize, column: &str, what: &str, ok: fn(f64) -> bool| {
                let text = record.get(i).unwrap_or("");
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() && ok(v) => Ok(v),
                    _ => Err(SphError::Parameter(format!(
                        "{file}: row {row}, column '{column}': '{text}': expected {what}"
                    ))),
                }
            };
            let shock = Shock {
                c0: cell(c0, "c0_m_s", "a positive sound speed in m/s", |v| v > 0.0)?,
                s: cell(s, "s", "a Us-up slope >= 0", |v| v >= 0.0)?,
                gamma0: cell(gamma0, "gamma0", "a Gruneisen parameter >= 0", |v| v >= 0.0)?,
            };
            let key = record.get(name).unwrap_or("").to_string();
            if key.is_empty() {
                return Err(SphError::Parameter(format!(
                    "{file}: row {row}, column 'name': expected a target name"
                )));
            }
            entries.push((key, shock));
        }
        Ok(ShockLibrary { entries })
    }

    /// The constants for a target name, if the table has them.
    pub fn get(&self, name: &str) -> Option<Shock> {
        self.entries
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|&(_, s)| s)
    }

    /// The names the table holds, comma-separated.
    pub fn names(&self) -> String {
        self.entries
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_table_covers_the_shipped_targets() {
        let lib = ShockLibrary::parse(SHIPPED_SHOCK_CSV, "data/sph_eos.csv").unwrap();
        // Meyers (1994), Table 5.2: 6061 aluminium c0 5350 m/s, s 1.34, Gamma0 2.0.
        let al = lib.get("aluminium-1").unwrap();
        assert_eq!((al.c0, al.s, al.gamma0), (5350.0, 1.34, 2.0));
        assert_eq!(lib.get("Aluminium-2"), Some(al));
        // Copper: c0 3940 m/s, s 1.489, Gamma0 1.99 (same table).
        let cu = lib.get("copper-ofhc").unwrap();
        assert_eq!((cu.c0, cu.s, cu.gamma0), (3940.0, 1.489, 1.99));
        for t in crate::TargetLibrary::shipped().iter() {
            assert!(
                lib.get(t.name()).is_some(),
                "no Mie-Gruneisen constants for shipped target {}",
                t.name()
            );
        }
        assert!(lib.get("steel").is_none());
    }

    #[test]
    fn a_bad_cell_is_named_by_file_row_and_column() {
        let err = ShockLibrary::parse("name,c0_m_s,s,gamma0\nx,5000,1.3,2\ny,-1,1.3,2\n", "eos.csv")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("eos.csv: row 3, column 'c0_m_s'") && err.contains("m/s"),
            "{err}"
        );
        let err = ShockLibrary::parse("name,c0_m_s,s\n", "eos.csv")
            .unwrap_err()
            .to_string();
        assert!(err.contains("'gamma0'"), "{err}");
    }
}
