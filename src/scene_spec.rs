//! A scene as a user writes it: a TOML file and command-line flags, with units in
//! the key names (`mass_g`, `diameter_mm`, `velocities_km_s`) or after the values
//! (`--mass 3.6g`). Flags override the file. [`SceneSpec::build`] checks it all
//! and makes a [`Scene`].
//!
//! ```toml
//! [target]
//! preset = "aluminium-1"        # or density_kg_m3, youngs_modulus_gpa, poisson_ratio, yield_stress_gpa
//!
//! [projectile]
//! mass_g = 3.6
//! diameter_mm = 6.4
//! nose = "flat"                 # hemisphere, cone:18.352deg, ogive:3, ogive-radius:21.3mm, profile
//! profile = "nose.csv"          # with nose = "profile": columns x_mm, r_mm
//! interpolation = "linear"      # or "spline"
//! friction = 0.0
//!
//! [impact]
//! velocities_km_s = [0.5, 1.0, 1.5]   # or velocity_km_s = 1.0, or range_km_s = [0.5, 2.5, 0.25]
//!
//! [model]
//! b0 = "quartic"                # a law name, a number, or a form with the target's law
//! a0 = "bishop"                 # tate, or a number
//! solver = "auto"               # closed-form, quadrature, ode
//! rel_tol = 1e-10
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::b0::LawLibrary;
use crate::cavity::A0Law;
use crate::error::{ParseError, ParseKind};
use crate::nose::{Interpolation, Nose, Profile};
use crate::projectile::Projectile;
use crate::scene::Scene;
use crate::solver::SolverChoice;
use crate::target::{Target, TargetLibrary};
use crate::units::{parse_quantity, split_column, Quantity};

/// A scene could not be read or built.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{origin}: {message}")]
pub struct SceneError {
    /// The file (and section) or flag at fault.
    pub origin: String,
    /// What was wrong and what was expected.
    pub message: String,
    /// The part of the scene that no file or flag gave, if that is the fault.
    pub missing: Option<ScenePart>,
}

/// A part a scene needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ScenePart {
    /// The target: a preset or all of its properties.
    Target,
    /// The projectile's mass.
    Mass,
    /// The projectile's shank diameter.
    Diameter,
    /// The impact speed or speeds.
    Speed,
    /// The b0 law.
    B0,
}

fn err(origin: impl Into<String>, message: impl std::fmt::Display) -> SceneError {
    SceneError {
        origin: origin.into(),
        message: message.to_string(),
        missing: None,
    }
}

fn missing(origin: &str, part: ScenePart, message: &str) -> SceneError {
    SceneError {
        missing: Some(part),
        ..err(origin, message)
    }
}

/// The parts of a scene, each optional until built. SI values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneSpec {
    /// A preset name.
    pub target: Option<String>,
    /// rho_t (kg/m^3), overriding the preset's.
    pub density: Option<f64>,
    /// E (Pa).
    pub youngs_modulus: Option<f64>,
    /// nu.
    pub poisson_ratio: Option<f64>,
    /// Y0 (Pa).
    pub yield_stress: Option<f64>,
    /// m (kg).
    pub mass: Option<f64>,
    /// D0 (m).
    pub diameter: Option<f64>,
    /// Nose as text (`cone:18.352deg`).
    pub nose: Option<String>,
    /// A profile file for nose = "profile".
    pub profile: Option<PathBuf>,
    /// Interpolation of a profile.
    pub interpolation: Option<Interpolation>,
    /// mu.
    pub friction: Option<f64>,
    /// v0 values (m/s).
    pub speeds: Option<Vec<f64>>,
    /// b0 law.
    pub b0: Option<String>,
    /// A0 law.
    pub a0: Option<String>,
    /// Solver.
    pub solver: Option<String>,
    /// Tolerance.
    pub rel_tol: Option<f64>,
    /// Where each part came from, by field name (`"mass"`): a scene file's
    /// section and key, or whatever [`SceneSpec::mark_origins`] was given (a
    /// flag). An error about a part names it.
    pub origins: BTreeMap<&'static str, String>,
}

/// Every field of a scene spec but the origins, for the macros below.
macro_rules! with_fields {
    ($m:ident!($($args:tt)*)) => {
        $m!($($args)* target, density, youngs_modulus, poisson_ratio, yield_stress, mass, diameter, nose,
            profile, interpolation, friction, speeds, b0, a0, solver, rel_tol)
    };
}

macro_rules! merge_fields {
    ($self:ident, $other:ident, $($f:ident),*) => {
        $( if $other.$f.is_some() {
            $self.$f = $other.$f;
            match $other.origins.remove(stringify!($f)) {
                Some(o) => { $self.origins.insert(stringify!($f), o); }
                None => { $self.origins.remove(stringify!($f)); }
            }
        } )*
    };
}

macro_rules! set_fields {
    ($self:ident, $out:ident, $($f:ident),*) => { $( if $self.$f.is_some() { $out.push(stringify!($f)); } )* };
}

impl SceneSpec {
    /// Fills this spec's fields with `other`'s where `other` has them, with
    /// their origins.
    pub fn override_with(&mut self, mut other: SceneSpec) {
        with_fields!(merge_fields!(self, other,));
    }

    /// The names of the fields that are set.
    pub fn set_fields(&self) -> Vec<&'static str> {
        let mut out = Vec::new();
        with_fields!(set_fields!(self, out,));
        out
    }

    /// Records `origin(field)` as the origin of every field that is set (for
    /// example the flag that gave it).
    pub fn mark_origins(&mut self, origin: impl Fn(&'static str) -> String) {
        for f in self.set_fields() {
            self.origins.insert(f, origin(f));
        }
    }

    /// The origin of `field` for an error: where it was given, else `part`.
    fn origin(&self, field: &str, part: &str) -> String {
        self.origins.get(field).cloned().unwrap_or_else(|| part.to_string())
    }

    /// Reads a scene file.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, section and key.
    pub fn from_file(path: &Path) -> Result<SceneSpec, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| err(&file, e.to_string()))?;
        let mut spec = SceneSpec::from_toml(&text, &file)?;
        if let Some(p) = &spec.profile {
            if p.is_relative() {
                spec.profile = Some(path.parent().unwrap_or(Path::new(".")).join(p));
            }
        }
        Ok(spec)
    }

    /// Parses scene TOML; `file` names it in errors.
    ///
    /// # Errors
    /// [`SceneError`] naming the section and key, with the expected unit.
    pub fn from_toml(text: &str, file: &str) -> Result<SceneSpec, SceneError> {
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| err(file, e.to_string()))?;
        let mut spec = SceneSpec::default();
        for (section, value) in &doc {
            let origin = format!("{file} [{section}]");
            let table = value.as_table().ok_or_else(|| err(&origin, "expected a table"))?;
            // Two keys for one quantity (mass_g and mass_kg) would leave one of
            // them silently unused.
            let mut bases: Vec<(&str, &str)> = Vec::new();
            for key in table.keys() {
                let base = split_column(key).0;
                if let Some((_, first)) = bases.iter().find(|(b, _)| *b == base) {
                    return Err(err(
                        format!("{origin} key '{key}'"),
                        format!("sets the same quantity as key '{first}'; give each quantity once"),
                    ));
                }
                bases.push((base, key));
            }
            for (key, value) in table {
                let before = spec.clone();
                spec.read_key(section, key, value)
                    .map_err(|m| err(format!("{origin} key '{key}'"), m))?;
                for f in spec.changed_from(&before) {
                    spec.origins.insert(f, format!("{origin} key '{key}'"));
                }
            }
        }
        Ok(spec)
    }

    /// The fields whose values differ from `before`'s.
    fn changed_from(&self, before: &SceneSpec) -> Vec<&'static str> {
        macro_rules! changed {
            ($out:ident, $($f:ident),*) => { $( if self.$f != before.$f { $out.push(stringify!($f)); } )* };
        }
        let mut out = Vec::new();
        with_fields!(changed!(out,));
        out
    }

    fn read_key(&mut self, section: &str, key: &str, value: &toml::Value) -> Result<(), String> {
        let number = |v: &toml::Value| {
            v.as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or("expected a number")
        };
        let text = |v: &toml::Value| v.as_str().map(str::to_string).ok_or("expected a string");
        let (base, unit) = split_column(key);
        let si = |q: Quantity| -> Result<f64, String> {
            match unit {
                Some(u) if u.quantity == q => {
                    let x = number(value)?;
                    // Checked here, in the file's own unit: "got -3.6 g", not
                    // the SI value of a later constructor.
                    let zero_ok = matches!(base, "yield_stress" | "velocity");
                    let si = u.to_si(x);
                    if !si.is_finite() {
                        return Err(format!(
                            "{} {} is not a finite value in SI units",
                            crate::units::compact(x),
                            u.symbol
                        ));
                    }
                    if x < 0.0 || (x == 0.0 && !zero_ok) {
                        let want = if zero_ok { "zero or positive" } else { "positive" };
                        return Err(format!(
                            "expected a {want} {base}, got {} {}",
                            crate::units::compact(x),
                            u.symbol
                        ));
                    }
                    Ok(si)
                }
                _ => Err(format!(
                    "expected '{base}_<unit>' with a unit of {q} ({})",
                    q.accepted_suffixes().join(", ")
                )),
            }
        };
        match (section, base) {
            ("target", "preset" | "name") => self.target = Some(text(value)?),
            ("target", "density") => self.density = Some(si(Quantity::Density)?),
            ("target", "youngs_modulus") => self.youngs_modulus = Some(si(Quantity::Pressure)?),
            ("target", "poisson_ratio") => self.poisson_ratio = Some(number(value)?),
            ("target", "yield_stress") => self.yield_stress = Some(si(Quantity::Pressure)?),
            ("projectile", "mass") => self.mass = Some(si(Quantity::Mass)?),
            ("projectile", "diameter") => self.diameter = Some(si(Quantity::Length)?),
            ("projectile", "nose") => self.nose = Some(text(value)?),
            ("projectile", "profile") => self.profile = Some(PathBuf::from(text(value)?)),
            ("projectile", "interpolation") => {
                self.interpolation = Some(match text(value)?.as_str() {
                    "linear" => Interpolation::Linear,
                    "spline" => Interpolation::Spline,
                    other => return Err(format!("'{other}' is not 'linear' or 'spline'")),
                })
            }
            ("projectile", "friction") => self.friction = Some(number(value)?),
            ("impact", "velocity") => self.speeds = Some(vec![si(Quantity::Velocity)?]),
            ("impact", "velocities") => {
                let u = unit
                    .filter(|u| u.quantity == Quantity::Velocity)
                    .ok_or("expected 'velocities_<unit>' (m_s or km_s)")?;
                let list = value.as_array().ok_or("expected a list of numbers")?;
                self.speeds = Some(
                    list.iter()
                        .map(|v| number(v).map(|x| u.to_si(x)))
                        .collect::<Result<_, _>>()?,
                );
            }
            ("impact", "range") => {
                let u = unit
                    .filter(|u| u.quantity == Quantity::Velocity)
                    .ok_or("expected 'range_<unit>' (m_s or km_s)")?;
                let list = value.as_array().ok_or("expected [from, to, step]")?;
                let v: Vec<f64> = list.iter().map(number).collect::<Result<_, _>>()?;
                if v.len() != 3 {
                    return Err("expected [from, to, step]".into());
                }
                self.speeds = Some(speed_range(u.to_si(v[0]), u.to_si(v[1]), u.to_si(v[2])).map_err(|e| e.message)?);
            }
            ("model", "b0") => {
                self.b0 = Some(
                    value
                        .as_str()
                        .map(str::to_string)
                        .or_else(|| number(value).ok().map(|x| x.to_string()))
                        .ok_or("expected a law name or a number")?,
                )
            }
            ("model", "a0") => {
                self.a0 = Some(
                    value
                        .as_str()
                        .map(str::to_string)
                        .or_else(|| number(value).ok().map(|x| x.to_string()))
                        .ok_or("expected 'bishop', 'tate' or a number")?,
                )
            }
            ("model", "solver") => self.solver = Some(text(value)?),
            ("model", "rel_tol") => self.rel_tol = Some(number(value)?),
            _ => {
                return Err(format!(
                    "unknown key in [{section}]; see `penfit predict --help` for the scene file's keys"
                ))
            }
        }
        Ok(())
    }

    /// Checks the spec and builds the scene, resolving the target preset and the
    /// b0 law in the libraries given.
    ///
    /// # Errors
    /// [`SceneError`] naming the missing or bad part.
    pub fn build(&self, targets: &TargetLibrary, laws: &LawLibrary) -> Result<Scene, SceneError> {
        let target = match &self.target {
            Some(name) => {
                let t = targets
                    .get(name)
                    .map_err(|e| err(self.origin("target", "target"), e.to_string()))?;
                t.with_values(
                    self.density.unwrap_or(t.density()),
                    self.youngs_modulus.unwrap_or(t.youngs_modulus()),
                    self.poisson_ratio.unwrap_or(t.poisson_ratio()),
                    self.yield_stress.unwrap_or(t.yield_stress()),
                )
                .map_err(|e| err(self.target_origin(), e.to_string()))?
            }
            None => match (self.density, self.youngs_modulus, self.poisson_ratio, self.yield_stress) {
                (Some(d), Some(e), Some(nu), Some(y)) => {
                    Target::new("custom", d, e, nu, y).map_err(|e| err(self.target_origin(), e.to_string()))?
                }
                _ => {
                    return Err(missing(
                        "target",
                        ScenePart::Target,
                        "missing: give a preset ([target] preset = \"aluminium-1\") or all of density, Young's modulus, Poisson's ratio and yield stress",
                    ))
                }
            },
        };
        let mass = self.mass.ok_or_else(|| {
            missing(
                "projectile",
                ScenePart::Mass,
                "missing the mass ([projectile] mass_g = 3.6)",
            )
        })?;
        let diameter = self.diameter.ok_or_else(|| {
            missing(
                "projectile",
                ScenePart::Diameter,
                "missing the shank diameter ([projectile] diameter_mm = 6.4)",
            )
        })?;
        let nose_text = self.nose.clone().unwrap_or_else(|| "flat".into());
        let nose = if nose_text.trim().eq_ignore_ascii_case("profile") || nose_text.starts_with("profile:") {
            let path = match nose_text.split_once(':') {
                Some((_, p)) => PathBuf::from(p),
                None => self.profile.clone().ok_or_else(|| {
                    err(
                        "projectile",
                        "nose 'profile' needs a profile file (profile = \"nose.csv\")",
                    )
                })?,
            };
            Nose::Profile(
                Profile::from_csv(&path, self.interpolation.unwrap_or_default())
                    .map_err(|e| err(self.origin("profile", "nose profile"), e))?,
            )
        } else {
            Nose::parse(&nose_text, diameter).map_err(|e| err(self.origin("nose", "nose"), e))?
        };
        let projectile = Projectile::new(mass, diameter, nose, self.friction.unwrap_or(0.0))
            .map_err(|e| err(self.projectile_origin(), e.to_string()))?;
        let speeds = self.speeds.clone().ok_or_else(|| {
            missing(
                "impact",
                ScenePart::Speed,
                "missing the impact speed ([impact] velocity_km_s = 1, or range_km_s = [0.5, 2.5, 0.25])",
            )
        })?;
        if speeds.is_empty() {
            return Err(err("impact", "no impact speeds given"));
        }
        let law_name = self.b0.clone().ok_or_else(|| {
            missing(
                "model",
                ScenePart::B0,
                "missing the b0 law ([model] b0 = \"quartic\", 1.041 or \"masri-durban\")",
            )
        })?;
        // `fit:NAME` or a path ending in .toml is a saved fit (fits/NAME.toml).
        // A saved fit brings the A0 law it was fitted with, unless one is given.
        let (b0, fit_a0) = match crate::fit::artifact::artifact_path(&law_name, Path::new("fits")) {
            Some(path) => {
                let a = crate::fit::artifact::Artifact::load(&path).map_err(|e| err("b0 fit artifact", e))?;
                let law = a
                    .named_law()
                    .map_err(|e| err(format!("b0 fit artifact {}", path.display()), e))?;
                let a0 = a
                    .a0()
                    .map_err(|e| err(format!("b0 fit artifact {}", path.display()), e))?;
                (law, Some(a0))
            }
            None => (
                laws.resolve(&law_name, Some(target.name()))
                    .map_err(|e| err(self.origin("b0", "b0"), e.to_string()))?,
                None,
            ),
        };
        let a0 = match (&self.a0, fit_a0) {
            (Some(text), _) => A0Law::parse(text).map_err(|e| err(self.origin("a0", "a0"), e))?,
            (None, Some(a0)) => a0,
            (None, None) => A0Law::Bishop,
        };
        let solver: SolverChoice = self
            .solver
            .as_deref()
            .unwrap_or("auto")
            .parse()
            .map_err(|e: ParseError| err(self.origin("solver", "solver"), e))?;
        let mut scene = Scene::new(target, projectile, speeds, b0, a0);
        scene.solver = solver;
        if let Some(t) = self.rel_tol {
            if !(t > 0.0 && t < 1.0) {
                return Err(err(
                    self.origin("rel_tol", "rel_tol"),
                    format!("the solver's relative tolerance must be in (0, 1), got {t}"),
                ));
            }
            scene.rel_tol = t;
        }
        Ok(scene)
    }

    /// The origins of the target's parts given, joined: an error in the
    /// target built from them names each.
    fn target_origin(&self) -> String {
        self.joined_origin(
            &["target", "density", "youngs_modulus", "poisson_ratio", "yield_stress"],
            "target",
        )
    }

    fn projectile_origin(&self) -> String {
        self.joined_origin(&["mass", "diameter", "nose", "friction"], "projectile")
    }

    fn joined_origin(&self, fields: &[&str], part: &str) -> String {
        let given: Vec<&str> = fields
            .iter()
            .filter_map(|f| self.origins.get(f))
            .map(String::as_str)
            .collect();
        if given.is_empty() {
            part.to_string()
        } else {
            format!("{part} ({})", given.join(", "))
        }
    }
}

/// from, from + step, ... up to `to` (inclusive, allowing for rounding).
///
/// # Errors
/// [`ParseError`] if the step is not positive or the range is empty or huge.
pub fn speed_range(from: f64, to: f64, step: f64) -> Result<Vec<f64>, ParseError> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Err(ParseError::new(
            ParseKind::Speeds,
            format!("speed range {from}:{to}:{step} m/s needs from <= to and a step > 0"),
        ));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize;
    if n > 1_000_000 {
        return Err(ParseError::new(
            ParseKind::Speeds,
            format!("speed range {from}:{to}:{step} m/s has more than a million speeds"),
        ));
    }
    Ok((0..=n).map(|i| from + step * i as f64).collect())
}

/// Parses `1km/s`, `0.5,1,1.5km/s` or `0.5:2.5:0.25km/s` (the unit at the end
/// applies to every number).
///
/// # Errors
/// [`ParseError`] naming the expected form and units.
pub fn parse_speeds(text: &str) -> Result<Vec<f64>, ParseError> {
    let t = text.trim();
    let unit_at = t.rfind(|c: char| c.is_ascii_digit() || c == '.').map_or(0, |i| i + 1);
    let (numbers, unit) = t.split_at(unit_at);
    let one = |n: &str| parse_quantity(&format!("{n}{unit}"), Quantity::Velocity);
    if numbers.contains(':') {
        let parts: Vec<&str> = numbers.split(':').collect();
        if parts.len() != 3 {
            return Err(ParseError::new(
                ParseKind::Speeds,
                format!("speed range '{text}' must be from:to:step with a unit, e.g. 0.5:2.5:0.25km/s"),
            ));
        }
        speed_range(one(parts[0])?, one(parts[1])?, one(parts[2])?)
    } else {
        numbers.split(',').map(one).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_parse() {
        assert_eq!(parse_speeds("1km/s").unwrap(), vec![1000.0]);
        assert_eq!(parse_speeds("0.5,1km/s").unwrap(), vec![500.0, 1000.0]);
        assert_eq!(parse_speeds("0.5:2.5:0.25km/s").unwrap().len(), 9);
        assert!(parse_speeds("0.5:2.5km/s").is_err());
        assert!(parse_speeds("1").unwrap_err().message.contains("m/s"));
    }

    #[test]
    fn scene_toml_reads_units_from_keys() {
        let text = r#"
            [target]
            preset = "aluminium-1"
            [projectile]
            mass_g = 3.6
            diameter_mm = 6.4
            nose = "flat"
            [impact]
            range_km_s = [0.5, 2.5, 0.25]
            [model]
            b0 = "quartic"
        "#;
        let spec = SceneSpec::from_toml(text, "s.toml").unwrap();
        assert_eq!(spec.mass, Some(3.6e-3));
        let scene = spec.build(&TargetLibrary::shipped(), &LawLibrary::shipped()).unwrap();
        assert_eq!(scene.speeds.len(), 9);
        assert_eq!(scene.b0.name, "quartic-0.4gpa");
    }

    #[test]
    fn scene_toml_errors_name_the_key() {
        let e = SceneSpec::from_toml("[projectile]\nmass = 3.6\n", "s.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml [projectile] key 'mass'") && e.contains("mass_<unit>") && e.contains("g"),
            "{e}"
        );
        let e = SceneSpec::from_toml("[projectile]\ncolour = 1\n", "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown key"), "{e}");
    }
}
