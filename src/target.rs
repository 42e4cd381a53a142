//! The semi-infinite target: an elastic-perfectly-plastic solid (von Mises).
//!
//! Named presets are read from a CSV file whose column names carry their units
//! (`data/targets.csv` ships the paper's two aluminium targets, Shaw 2012 Table 1),
//! so a user adds a target in a file, not in code.

use std::path::Path;

use thiserror::Error;

use crate::error::{non_negative, positive, ParamError};
use crate::units::{split_column, Quantity};

/// Target material, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    name: String,
    density: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    yield_stress: f64,
}

impl Target {
    /// A target from its density rho_t (kg/m^3), Young's modulus E (Pa), Poisson's
    /// ratio nu and yield stress Y0 (Pa). Y0 = 0 is allowed: a target with no
    /// strength term.
    ///
    /// # Errors
    /// [`ParamError`] naming the field when a value is not finite, rho_t or E is
    /// not positive, Y0 is negative, or nu is outside (-1, 0.5).
    ///
    /// # Example
    /// ```
    /// let al = penfit::Target::new("aluminium-1", 2710.0, 68.9e9, 0.33, 0.4e9).unwrap();
    /// assert!((al.wave_speed() - 5042.2).abs() < 0.1);
    /// assert!(penfit::Target::new("bad", 2710.0, 68.9e9, 0.33, -1.0).is_err());
    /// ```
    pub fn new(
        name: impl Into<String>,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        yield_stress: f64,
    ) -> Result<Self, ParamError> {
        positive("target density rho_t (kg/m^3)", density)?;
        positive("Young's modulus E (Pa)", youngs_modulus)?;
        non_negative("yield stress Y0 (Pa)", yield_stress)?;
        if !(poisson_ratio.is_finite() && poisson_ratio > -1.0 && poisson_ratio < 0.5) {
            return Err(ParamError::new("Poisson's ratio nu", poisson_ratio, "in (-1, 0.5)"));
        }
        Ok(Target {
            name: name.into(),
            density,
            youngs_modulus,
            poisson_ratio,
            yield_stress,
        })
    }

    /// The preset's name (or the one given to `new`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Density rho_t (kg/m^3).
    pub fn density(&self) -> f64 {
        self.density
    }
    /// Young's modulus E (Pa).
    pub fn youngs_modulus(&self) -> f64 {
        self.youngs_modulus
    }
    /// Poisson's ratio nu.
    pub fn poisson_ratio(&self) -> f64 {
        self.poisson_ratio
    }
    /// Yield stress Y0 (Pa).
    pub fn yield_stress(&self) -> f64 {
        self.yield_stress
    }

    /// Elastic (bar) wave speed c = sqrt(E / rho_t) (m/s), the speed that scales
    /// the Masri-Durban law and the rigid-projectile limit v0/c < 0.4.
    pub fn wave_speed(&self) -> f64 {
        (self.youngs_modulus / self.density).sqrt()
    }

    /// A copy with other values, checked again.
    ///
    /// # Errors
    /// As [`Target::new`].
    pub fn with_values(&self, density: f64, e: f64, nu: f64, y0: f64) -> Result<Self, ParamError> {
        Target::new(self.name.clone(), density, e, nu, y0)
    }
}

/// A target preset file could not be read.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TargetFileError {
    /// The file could not be opened or parsed as CSV.
    #[error("{file}: {message}")]
    Read {
        /// The file.
        file: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A cell was wrong.
    #[error("{file}: row {row}, column '{column}': {message}")]
    Cell {
        /// The file.
        file: String,
        /// The row (1 is the header).
        row: usize,
        /// The column.
        column: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// No preset has this name.
    #[error("no target named '{name}'; known targets: {known}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
}

/// A set of named targets.
#[derive(Debug, Clone, Default)]
pub struct TargetLibrary {
    targets: Vec<Target>,
}

/// The shipped presets (data/targets.csv), embedded so the binary works from any directory.
pub const SHIPPED_TARGETS_CSV: &str = include_str!("../data/targets.csv");

impl TargetLibrary {
    /// The presets shipped with penfit (Shaw 2012, Table 1).
    pub fn shipped() -> Self {
        // The shipped file is checked by the test suite, so this cannot fail.
        TargetLibrary::parse(SHIPPED_TARGETS_CSV, "data/targets.csv").unwrap_or_default()
    }

    /// Reads presets from a CSV file: a `name` column, then density, Young's
    /// modulus, Poisson's ratio and yield stress with their units in the column
    /// names (`density_kg_m3`, `youngs_modulus_gpa`, `poisson_ratio`,
    /// `yield_stress_gpa`; any known unit of each quantity works).
    ///
    /// # Errors
    /// [`TargetFileError`] naming the file, row and column.
    pub fn from_file(path: &Path) -> Result<Self, TargetFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| TargetFileError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        TargetLibrary::parse(&text, &file)
    }

    /// Parses presets from CSV text; `file` names it in errors.
    ///
    /// # Errors
    /// As [`TargetLibrary::from_file`].
    pub fn parse(text: &str, file: &str) -> Result<Self, TargetFileError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| TargetFileError::Read {
                file: file.into(),
                message: e.to_string(),
            })?
            .clone();
        let find = |base: &str, quantity: Option<Quantity>| -> Result<(usize, f64), TargetFileError> {
            for (i, h) in headers.iter().enumerate() {
                let (b, unit) = split_column(h);
                match (quantity, unit) {
                    (Some(q), Some(u)) if b.eq_ignore_ascii_case(base) && u.quantity == q => {
                        return Ok((i, u.factor()))
                    }
                    (None, None) if b.eq_ignore_ascii_case(base) => return Ok((i, 1.0)),
                    _ => {}
                }
            }
            let expected = match quantity {
                Some(q) => format!(
                    "a column '{base}_<unit>' with a unit of {q} ({})",
                    q.accepted_suffixes().join(", ")
                ),
                None => format!("a column '{base}'"),
            };
            Err(TargetFileError::Cell {
                file: file.into(),
                row: 1,
                column: base.into(),
                message: format!("missing: expected {expected}"),
            })
        };
        let name_col = headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case("name") || h.eq_ignore_ascii_case("target"))
            .ok_or_else(|| TargetFileError::Cell {
                file: file.into(),
                row: 1,
                column: "name".into(),
                message: "missing: expected a column 'name' (or 'target')".into(),
            })?;
        let cols = [
            find("density", Some(Quantity::Density))?,
            find("youngs_modulus", Some(Quantity::Pressure))?,
            find("poisson_ratio", None)?,
            find("yield_stress", Some(Quantity::Pressure))?,
        ];
        let mut targets = Vec::new();
        for (i, record) in reader.records().enumerate() {
            let row = i + 2; // 1-based, the header is row 1
            let record = record.map_err(|e| TargetFileError::Read {
                file: file.into(),
                message: format!("row {row}: {e}"),
            })?;
            let mut values = [0.0; 4];
            for (k, &(col, factor)) in cols.iter().enumerate() {
                let cell = record.get(col).unwrap_or("");
                values[k] = cell.parse::<f64>().map_err(|_| TargetFileError::Cell {
                    file: file.into(),
                    row,
                    column: headers[col].to_string(),
                    message: format!("'{cell}' is not a number"),
                })? * factor;
            }
            let name = record.get(name_col).unwrap_or("").to_string();
            let target =
                Target::new(name, values[0], values[1], values[2], values[3]).map_err(|e| TargetFileError::Cell {
                    file: file.into(),
                    row,
                    column: headers[cols[param_index(e.name)].0].to_string(),
                    message: e.to_string(),
                })?;
            targets.push(target);
        }
        Ok(TargetLibrary { targets })
    }

    /// Adds the presets of another library; later names shadow earlier ones.
    pub fn extend(&mut self, other: TargetLibrary) {
        for t in other.targets {
            self.targets.retain(|x| x.name != t.name);
            self.targets.push(t);
        }
    }

    /// The preset with this name (case-insensitive).
    ///
    /// # Errors
    /// [`TargetFileError::Unknown`] listing the known names.
    pub fn get(&self, name: &str) -> Result<&Target, TargetFileError> {
        self.targets
            .iter()
            .find(|t| t.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| TargetFileError::Unknown {
                name: name.into(),
                known: self
                    .targets
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// All presets.
    pub fn iter(&self) -> impl Iterator<Item = &Target> {
        self.targets.iter()
    }
}

fn param_index(name: &str) -> usize {
    if name.contains("density") {
        0
    } else if name.contains("Young") {
        1
    } else if name.contains("Poisson") {
        2
    } else {
        3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_presets_are_the_papers_table_1() {
        let lib = TargetLibrary::shipped();
        let al1 = lib.get("aluminium-1").unwrap();
        assert_eq!(al1.density(), 2710.0);
        assert!((al1.youngs_modulus() - 68.9e9).abs() < 1.0);
        assert_eq!(al1.poisson_ratio(), 0.33);
        assert!((lib.get("Aluminium-2").unwrap().yield_stress() - 0.8e9).abs() < 1e-3);
        assert!(lib.get("steel").unwrap_err().to_string().contains("aluminium-1"));
    }

    #[test]
    fn bad_preset_rows_name_row_and_column() {
        let text = "name,density_kg_m3,youngs_modulus_gpa,poisson_ratio,yield_stress_gpa\nx,2710,68.9,0.33,-0.4\n";
        let e = TargetLibrary::parse(text, "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv: row 2, column 'yield_stress_gpa'"), "{e}");
        let text = "name,density_kg_m3,youngs_modulus,poisson_ratio,yield_stress_gpa\n";
        let e = TargetLibrary::parse(text, "t.csv").unwrap_err().to_string();
        assert!(e.contains("youngs_modulus_<unit>") && e.contains("gpa"), "{e}");
    }

    #[test]
    fn constructor_rejects_nan_and_bad_poisson() {
        assert!(Target::new("x", f64::NAN, 1e9, 0.3, 1e6).is_err());
        assert!(Target::new("x", 1.0, 1e9, 0.5, 1e6).is_err());
        assert!(Target::new("x", 1.0, 1e9, 0.3, 0.0).is_ok());
    }
}
