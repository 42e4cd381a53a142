//! The configuration of a report on the user's own data (TOML, units in the
//! key names). Every key has a default, so a config is never required:
//!
//! ```toml
//! samples = 16384        # Monte Carlo samples per speed
//! seed = 20120322
//!
//! [[projectile]]         # one band plot per projectile (default: each
//! name = "flat 3.6 g"    # nose and diameter in the data, at its mean mass)
//! mass_g = 3.6
//! diameter_mm = 6.4
//! nose = "flat"
//! friction = 0.0
//! speeds_km_s = [0.5, 2.5]   # from, to (default: the data's speeds)
//! ```

use super::ReportError;
use crate::nose::Nose;
use crate::projectile::Projectile;
use crate::units::{split_column, Quantity};

/// One projectile the report draws bands for, over a speed range.
#[derive(Debug, Clone, PartialEq)]
pub struct BandProjectile {
    /// Its name in headings.
    pub name: String,
    /// The projectile.
    pub projectile: Projectile,
    /// From and to (m/s); None: the data's speed range.
    pub speeds: Option<(f64, f64)>,
}

/// What a report on the user's data draws, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportConfig {
    /// Monte Carlo samples per speed.
    pub samples: usize,
    /// Monte Carlo seed.
    pub seed: u64,
    /// The projectiles of the band plots; empty: each nose and diameter in
    /// the data, at its shots' mean mass.
    pub projectiles: Vec<BandProjectile>,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            samples: 16384,
            seed: 20120322,
            projectiles: Vec::new(),
        }
    }
}

impl ReportConfig {
    /// Parses a config; `file` names it in errors.
    ///
    /// # Errors
    /// [`ReportError::Config`] naming the file, the key and what was
    /// expected, with units.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, ReportError> {
        Self::parse(text, file).map_err(|message| ReportError::Config { message })
    }

    fn parse(text: &str, file: &str) -> Result<Self, String> {
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| format!("{file}: {e}"))?;
        let mut c = ReportConfig::default();
        for (key, value) in &doc {
            let at = |m: String| format!("{file}: key '{key}': {m}");
            match key.as_str() {
                "samples" => {
                    c.samples = value
                        .as_integer()
                        .filter(|n| *n >= 1)
                        .ok_or_else(|| at("expected a whole number of samples >= 1".into()))?
                        as usize
                }
                "seed" => {
                    c.seed = value
                        .as_integer()
                        .filter(|n| *n >= 0)
                        .ok_or_else(|| at("expected a whole number >= 0".into()))? as u64
                }
                "projectile" => {
                    let list = value
                        .as_array()
                        .ok_or_else(|| at("expected [[projectile]] tables".into()))?;
                    for (i, p) in list.iter().enumerate() {
                        let table = p
                            .as_table()
                            .ok_or_else(|| at("expected [[projectile]] tables".into()))?;
                        let origin = format!("{file}: [[projectile]] {}", i + 1);
                        c.projectiles.push(projectile(table, &origin)?);
                    }
                }
                _ => return Err(at("unknown key; expected samples, seed or [[projectile]]".into())),
            }
        }
        Ok(c)
    }

    /// Reads a config file.
    ///
    /// # Errors
    /// As [`ReportConfig::from_toml`], or the file cannot be read.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ReportError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::Config {
            message: format!("{file}: {e}"),
        })?;
        Self::from_toml(&text, &file)
    }
}

/// A positive number under `base_<unit>` of quantity `q`, in SI.
fn quantity(value: &toml::Value, key: &str, q: Quantity) -> Result<f64, String> {
    let (_, unit) = split_column(key);
    let unit = unit.filter(|u| u.quantity == q).ok_or_else(|| {
        format!(
            "expected a unit of {q} in the key name ({})",
            q.accepted_suffixes().join(", ")
        )
    })?;
    let x = number(value)?;
    if !(x.is_finite() && x > 0.0) {
        return Err(format!("expected a positive {q}, got {x} {}", unit.symbol));
    }
    Ok(unit.to_si(x))
}

fn number(value: &toml::Value) -> Result<f64, String> {
    value
        .as_float()
        .or_else(|| value.as_integer().map(|i| i as f64))
        .ok_or_else(|| "expected a number".to_string())
}

fn projectile(t: &toml::Table, origin: &str) -> Result<BandProjectile, String> {
    let (mut mass, mut diameter, mut speeds) = (None, None, None);
    let (mut name, mut nose, mut friction) = (None, "flat".to_string(), 0.0);
    for (key, value) in t {
        let at = |m: String| format!("{origin} key '{key}': {m}");
        match split_column(key).0 {
            "name" => {
                name = Some(
                    value
                        .as_str()
                        .ok_or_else(|| at("expected a string".into()))?
                        .to_string(),
                )
            }
            "nose" => {
                nose = value
                    .as_str()
                    .ok_or_else(|| at("expected a string".into()))?
                    .to_string()
            }
            "friction" => {
                friction = number(value).map_err(at)?;
            }
            "mass" => mass = Some(quantity(value, key, Quantity::Mass).map_err(at)?),
            "diameter" => diameter = Some(quantity(value, key, Quantity::Length).map_err(at)?),
            "speeds" => {
                let list = value.as_array().ok_or_else(|| at("expected [from, to]".into()))?;
                let v: Vec<f64> = list
                    .iter()
                    .map(|x| quantity(x, key, Quantity::Velocity))
                    .collect::<Result<_, _>>()
                    .map_err(at)?;
                match v[..] {
                    [from, to] if to > from => speeds = Some((from, to)),
                    _ => return Err(at("expected [from, to] with from < to".into())),
                }
            }
            _ => {
                return Err(at(
                    "unknown key; expected name, mass_<unit>, diameter_<unit>, nose, friction or speeds_<unit>".into(),
                ))
            }
        }
    }
    let mass = mass.ok_or_else(|| format!("{origin}: missing mass_<unit> (mass_g = 3.6)"))?;
    let diameter = diameter.ok_or_else(|| format!("{origin}: missing diameter_<unit> (diameter_mm = 6.4)"))?;
    let nose = Nose::parse(&nose, diameter).map_err(|e| format!("{origin} key 'nose': {e}"))?;
    let projectile = Projectile::new(mass, diameter, nose, friction).map_err(|e| format!("{origin}: {e}"))?;
    let name = name.unwrap_or_else(|| {
        format!(
            "{} {:.1} g, {:.1} mm",
            projectile.nose().describe(),
            mass * 1e3,
            diameter * 1e3
        )
    });
    Ok(BandProjectile {
        name,
        projectile,
        speeds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_reads_in_the_users_units_and_defaults_the_rest() {
        let c = ReportConfig::from_toml(
            "seed = 7\n[[projectile]]\nmass_gr = 55\ndiameter_in = 0.224\nnose = \"ogive:3\"\nspeeds_ft_s = [2000, 3300]\n",
            "r.toml",
        )
        .unwrap();
        assert_eq!((c.seed, c.samples), (7, 16384));
        let p = &c.projectiles[0];
        assert!((p.projectile.mass() - 55.0 * 0.453_592_37 / 7000.0).abs() < 1e-15);
        assert!((p.projectile.diameter() - 0.224 * 0.0254).abs() < 1e-15);
        let (lo, hi) = p.speeds.unwrap();
        assert!((lo - 609.6).abs() < 1e-9 && (hi - 1005.84).abs() < 1e-9);
        assert_eq!(ReportConfig::from_toml("", "r.toml").unwrap(), ReportConfig::default());
    }

    #[test]
    fn a_bad_config_names_the_file_the_key_and_the_unit() {
        for (text, want) in [
            ("sample = 3", "r.toml: key 'sample': unknown key"),
            (
                "samples = 0",
                "r.toml: key 'samples': expected a whole number of samples >= 1",
            ),
            (
                "[[projectile]]\nmass = 3.6\ndiameter_mm = 6.4",
                "[[projectile]] 1 key 'mass': expected a unit of mass",
            ),
            (
                "[[projectile]]\nmass_g = -3.6\ndiameter_mm = 6.4",
                "expected a positive mass, got -3.6 g",
            ),
            (
                "[[projectile]]\nmass_g = 3.6",
                "[[projectile]] 1: missing diameter_<unit>",
            ),
            (
                "[[projectile]]\nmass_g = 3.6\ndiameter_mm = 6.4\nspeeds_km_s = [2, 1]",
                "key 'speeds_km_s': expected [from, to] with from < to",
            ),
            (
                "[[projectile]]\nmass_g = 3.6\ndiameter_mm = 6.4\nnose = \"cone:95deg\"",
                "key 'nose': cone half-angle",
            ),
        ] {
            let e = ReportConfig::from_toml(text, "r.toml").unwrap_err();
            assert!(matches!(e, ReportError::Config { .. }), "{text}: {e:?}");
            assert!(e.to_string().contains(want), "{text}: {e}");
        }
    }
}
