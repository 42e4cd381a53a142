//! Named b0 laws, read from TOML (`data/b0_laws.toml` ships the paper's laws).
//!
//! A law is written with its units stated:
//! ```toml
//! [[law]]
//! name = "quartic-0.4gpa"
//! form = "polynomial"            # constant | polynomial | linear | bounded | masri-durban
//! velocity_unit = "km/s"         # the unit of v in the coefficients
//! coefficients = [1.8603, -1.0059, 0.2860, -0.0373, 0.0019]   # ascending powers
//! valid_range = [0.5, 2.5]       # in velocity_unit
//! target = "aluminium-1"         # the target it was fitted for (optional)
//! source = "Shaw (2012) eq. 19"
//! ```

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{B0Law, Bounded, Constant, MasriDurban, Polynomial};
use crate::units::{lookup, Quantity};

/// The shipped laws, embedded so the binary works from any directory.
pub const SHIPPED_LAWS_TOML: &str = include_str!("../../data/b0_laws.toml");

/// One law as written in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawSpec {
    /// Unique name.
    pub name: String,
    /// constant, polynomial, linear, bounded or masri-durban.
    pub form: String,
    /// Unit of velocity in the coefficients and range ("m/s" or "km/s").
    #[serde(default = "default_velocity_unit")]
    pub velocity_unit: String,
    /// constant: the value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// polynomial or linear: ascending coefficients.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<Vec<f64>>,
    /// bounded: the high-speed limit (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    /// bounded: excess at v0 = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// bounded: decay speed, in velocity_unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_scale: Option<f64>,
    /// The range of impact speeds the law was fitted on, in velocity_unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_range: Option<[f64; 2]>,
    /// The target the law belongs to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    /// Where it comes from.
    #[serde(default)]
    pub source: String,
}

fn default_velocity_unit() -> String {
    "m/s".into()
}

/// A law with its name and provenance.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedLaw {
    /// Name, as given or derived ("constant 1.041").
    pub name: String,
    /// Provenance.
    pub source: String,
    /// The target it was fitted for, if any.
    pub target: Option<String>,
    /// The law.
    pub law: B0Law,
}

/// A law file could not be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LawError {
    /// Not valid TOML or not the expected keys.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A law's values are wrong.
    #[error("{file}: law '{name}': {message}")]
    Law {
        /// The file.
        file: String,
        /// The law's name.
        name: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A law's values are wrong (the law read without its file).
    #[error("law '{name}': {message}")]
    Spec {
        /// The law's name.
        name: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// No law of that name.
    #[error("no b0 law named '{name}'{hint}; known laws: {known}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The target asked for (" for target 'aluminium-1'"), or empty.
        hint: String,
        /// The known names, comma-separated.
        known: String,
    },
}

impl LawSpec {
    /// The law this spec describes.
    ///
    /// # Errors
    /// [`LawError::Spec`] saying which key is missing or wrong, with its unit.
    pub fn to_law(&self) -> Result<NamedLaw, LawError> {
        self.build().map_err(|message| LawError::Spec {
            name: self.name.clone(),
            message,
        })
    }

    fn build(&self) -> Result<NamedLaw, String> {
        let unit = lookup(&self.velocity_unit)
            .filter(|u| u.quantity == Quantity::Velocity)
            .ok_or_else(|| {
                format!(
                    "velocity_unit '{}' is not a velocity unit (use m/s or km/s)",
                    self.velocity_unit
                )
            })?;
        let range = self.valid_range.map(|[a, b]| (unit.to_si(a), unit.to_si(b)));
        let need = |what: &str| format!("form '{}' needs the key '{what}'", self.form);
        let law = match self.form.as_str() {
            "constant" => {
                B0Law::Constant(Constant::new(self.value.ok_or_else(|| need("value"))?).map_err(|e| e.to_string())?)
            }
            "polynomial" | "linear" => {
                let c = self.coefficients.clone().ok_or_else(|| need("coefficients"))?;
                if self.form == "linear" && c.len() != 2 {
                    return Err(format!("form 'linear' needs 2 coefficients, got {}", c.len()));
                }
                B0Law::Polynomial(Polynomial::new(c, unit.factor(), range).map_err(|e| e.to_string())?)
            }
            "bounded" => B0Law::Bounded(
                Bounded::new(
                    self.limit.unwrap_or(0.5),
                    self.amplitude.ok_or_else(|| need("amplitude"))?,
                    unit.to_si(self.speed_scale.ok_or_else(|| need("speed_scale"))?),
                )
                .map_err(|e| e.to_string())?,
            ),
            "masri-durban" => B0Law::MasriDurban(MasriDurban),
            other => {
                return Err(format!(
                    "form '{other}' is not one of constant, polynomial, linear, bounded, masri-durban"
                ))
            }
        };
        Ok(NamedLaw {
            name: self.name.clone(),
            source: self.source.clone(),
            target: self.target.clone(),
            law,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LawFile {
    law: Vec<LawSpec>,
}

/// A set of named laws.
#[derive(Debug, Clone, Default)]
pub struct LawLibrary {
    laws: Vec<NamedLaw>,
}

impl LawLibrary {
    /// The laws shipped with penfit: Shaw's (2012) quartic and linear laws for both
    /// targets, Forrestal's constant 1.041, and Masri-Durban.
    pub fn shipped() -> Self {
        // The shipped file is checked by the test suite, so this cannot fail.
        LawLibrary::parse(SHIPPED_LAWS_TOML, "data/b0_laws.toml").unwrap_or_default()
    }

    /// Parses a law file; `file` names it in errors.
    ///
    /// # Errors
    /// [`LawError`] naming the file and the law.
    pub fn parse(text: &str, file: &str) -> Result<Self, LawError> {
        let parsed: LawFile = toml::from_str(text).map_err(|e| LawError::Parse {
            file: file.into(),
            message: e.to_string(),
        })?;
        let mut laws = Vec::new();
        for spec in parsed.law {
            let law = spec.build().map_err(|message| LawError::Law {
                file: file.into(),
                name: spec.name.clone(),
                message,
            })?;
            laws.push(law);
        }
        Ok(LawLibrary { laws })
    }

    /// Adds laws; a later name shadows an earlier one.
    pub fn push(&mut self, law: NamedLaw) {
        self.laws.retain(|l| l.name != law.name);
        self.laws.push(law);
    }

    /// Resolves a law by name for a target: an exact name, a number (a constant
    /// b0), or a form ("quartic", "linear") that belongs to the target.
    ///
    /// # Errors
    /// [`LawError::Unknown`] listing the known names.
    pub fn resolve(&self, name: &str, target: Option<&str>) -> Result<NamedLaw, LawError> {
        if let Ok(v) = name.trim().parse::<f64>() {
            let c = Constant::new(v).map_err(|e| LawError::Spec {
                name: name.into(),
                message: e.to_string(),
            })?;
            return Ok(NamedLaw {
                name: format!("constant {v}"),
                source: "given".into(),
                target: None,
                law: B0Law::Constant(c),
            });
        }
        if let Some(l) = self.laws.iter().find(|l| l.name.eq_ignore_ascii_case(name)) {
            return Ok(l.clone());
        }
        if let Some(t) = target {
            let prefix = format!("{}-", name.to_ascii_lowercase());
            if let Some(l) = self.laws.iter().find(|l| {
                l.target.as_deref().is_some_and(|lt| lt.eq_ignore_ascii_case(t))
                    && l.name.to_ascii_lowercase().starts_with(&prefix)
            }) {
                return Ok(l.clone());
            }
        }
        Err(LawError::Unknown {
            name: name.into(),
            hint: target.map(|t| format!(" for target '{t}'")).unwrap_or_default(),
            known: self.laws.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// All laws.
    pub fn iter(&self) -> impl Iterator<Item = &NamedLaw> {
        self.laws.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_laws_parse_and_resolve() {
        let lib = LawLibrary::shipped();
        assert!(lib.iter().count() >= 6);
        let q = lib.resolve("quartic", Some("aluminium-2")).unwrap();
        assert_eq!(q.name, "quartic-0.8gpa");
        let c = lib.resolve("1.041", None).unwrap();
        assert_eq!(c.law, B0Law::Constant(Constant::new(1.041).unwrap()));
        let e = lib.resolve("cubic", Some("aluminium-1")).unwrap_err().to_string();
        assert!(e.contains("quartic-0.4gpa"), "{e}");
    }

    #[test]
    fn bad_law_names_the_key() {
        let text = "[[law]]\nname = \"x\"\nform = \"bounded\"\namplitude = 1.0\n";
        let e = LawLibrary::parse(text, "l.toml").unwrap_err().to_string();
        assert!(e.contains("l.toml: law 'x'") && e.contains("speed_scale"), "{e}");
    }
}
