//! The configuration of a report on the user's own data (TOML, units in the
//! key names). Every key has a default, so a config is never required:
//!
//! ```toml
//! samples = 16384        # Monte Carlo samples per speed
//! seed = 20120322
//! compare = ["forrestal1988", "masri-durban"]   # published b0 laws (default: none)
//!
//! [scatter]              # drawn in the prediction band, as `penfit mc` takes
//! v0_scatter = "normal(0m/s, 10m/s)"    # them (default: none); also density,
//! yield_stress = "normal(276MPa, 10MPa)" # youngs_modulus, poisson_ratio
//!
//! [[projectile]]         # one band plot per projectile (default: each
//! name = "flat 3.6 g"    # nose and diameter in the data, at its mean mass)
//! mass_g = 3.6           # or mass = "normal(3.6g, 0.02g)"
//! diameter_mm = 6.4      # or diameter = "..."
//! nose = "flat"
//! friction = 0.0         # or friction = "uniform(0, 0.1)"
//! speeds_km_s = [0.5, 2.5]   # from, to (default: the data's speeds)
//! ```
//!
//! The prediction band's model error is calibrated on the user's shots, so it
//! already holds their scatter; `[scatter]` and a projectile's distributions
//! are for inputs that vary more than they did in those shots.

use super::ReportError;
use crate::mc::{Dist, McInputs};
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
    /// How many speeds of that range the bands are computed at (21 unless
    /// `speed_points` says otherwise).
    pub points: usize,
    /// Its mass (kg), diameter (m) and friction as the prediction band
    /// draws them; fixed at the projectile's unless a distribution is given.
    pub mass: Dist,
    /// Its diameter (m), drawn.
    pub diameter: Dist,
    /// Its friction, drawn.
    pub friction: Dist,
    /// The distributions given, as written (`mass = normal(3.6g, 0.02g)`).
    pub given: Vec<String>,
}

/// The speeds of a band plot unless the config says otherwise.
const DEFAULT_POINTS: usize = 21;

impl BandProjectile {
    /// A projectile with no scatter of its own.
    pub fn fixed(name: String, projectile: Projectile, speeds: Option<(f64, f64)>) -> Self {
        BandProjectile {
            name,
            mass: Dist::Fixed(projectile.mass()),
            diameter: Dist::Fixed(projectile.diameter()),
            friction: Dist::Fixed(projectile.friction()),
            projectile,
            speeds,
            points: DEFAULT_POINTS,
            given: Vec::new(),
        }
    }
}

/// The scatter of one of the target's properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PropertyScatter {
    /// The property's own distribution, in SI (`yield_stress = "normal(276MPa, 10MPa)"`).
    Value(Dist),
    /// A multiplier of the target's value (`yield_stress_factor =
    /// "lognormal(1, 0.03)"`), for a report over several targets.
    Factor(Dist),
}

impl PropertyScatter {
    /// The distribution about a target whose value is `nominal`.
    pub fn about(&self, nominal: f64) -> Dist {
        match *self {
            PropertyScatter::Value(d) => d,
            PropertyScatter::Factor(f) => f.scaled(nominal),
        }
    }
}

/// The scatter of the impact speed and the target's properties that the
/// bands draw (`mc` syntax); None keeps a property at the target's value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InputScatter {
    /// Added to each grid speed (m/s); None for none.
    pub v0: Option<Dist>,
    /// rho_t (kg/m^3).
    pub density: Option<PropertyScatter>,
    /// E (Pa).
    pub youngs_modulus: Option<PropertyScatter>,
    /// nu.
    pub poisson_ratio: Option<PropertyScatter>,
    /// Y0 (Pa).
    pub yield_stress: Option<PropertyScatter>,
    /// The distributions given, as written (`v0_scatter = normal(0m/s, 10m/s)`).
    pub given: Vec<String>,
}

impl InputScatter {
    /// Sets the drawn inputs of `inputs`: this scatter and `projectile`'s.
    pub fn apply(&self, projectile: &BandProjectile, inputs: &mut McInputs) {
        inputs.mass = projectile.mass;
        inputs.diameter = projectile.diameter;
        inputs.friction = projectile.friction;
        if let Some(v0) = self.v0 {
            inputs.v0_scatter = v0;
        }
        for (slot, d) in [
            (&mut inputs.density, self.density),
            (&mut inputs.youngs_modulus, self.youngs_modulus),
            (&mut inputs.poisson_ratio, self.poisson_ratio),
            (&mut inputs.yield_stress, self.yield_stress),
        ] {
            if let Some(d) = d {
                *slot = d.about(slot.mean());
            }
        }
    }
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
    /// The scatter of v0 and the target's properties in the prediction bands.
    pub scatter: InputScatter,
    /// Published b0 laws to compare with the calibrated law (names in the
    /// law library, e.g. "forrestal1988").
    pub compare: Vec<String>,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            samples: 16384,
            seed: 20120322,
            projectiles: Vec::new(),
            scatter: InputScatter::default(),
            compare: Vec::new(),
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
                "compare" => {
                    let list = value
                        .as_array()
                        .ok_or_else(|| at("expected a list of law names".into()))?;
                    for name in list {
                        let name = name
                            .as_str()
                            .ok_or_else(|| at("expected a list of law names (strings)".into()))?;
                        crate::b0::LawLibrary::shipped()
                            .resolve(name, None)
                            .map_err(|e| at(e.to_string()))?;
                        c.compare.push(name.to_string());
                    }
                }
                "scatter" => {
                    let table = value
                        .as_table()
                        .ok_or_else(|| at("expected a [scatter] table".into()))?;
                    c.scatter = scatter(table, &format!("{file}: [scatter]"))?;
                }
                _ => {
                    return Err(at(
                        "unknown key; expected samples, seed, compare, [scatter] or [[projectile]]".into(),
                    ))
                }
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

/// A distribution written as text under a bare key (`mass = "normal(3.6g,
/// 0.02g)"`), recorded as written in `given`.
fn distribution(value: &toml::Value, key: &str, q: Quantity, given: &mut Vec<String>) -> Option<Result<Dist, String>> {
    let text = value.as_str()?;
    given.push(format!("{key} = {text}"));
    Some(Dist::parse(text, q).map_err(|e| e.to_string()))
}

fn scatter(t: &toml::Table, origin: &str) -> Result<InputScatter, String> {
    let mut s = InputScatter::default();
    for (key, value) in t {
        let at = |m: String| format!("{origin} key '{key}': {m}");
        let (base, factor) = match key.strip_suffix("_factor") {
            Some(base) => (base, true),
            None => (key.as_str(), false),
        };
        let (slot, q) = match base {
            "v0_scatter" if !factor => {
                let d = distribution(value, key, Quantity::Velocity, &mut s.given)
                    .ok_or_else(|| at("expected a distribution as text, e.g. v0_scatter = \"normal(0m/s, 10m/s)\"".into()))?
                    .map_err(at)?;
                s.v0 = Some(d);
                continue;
            }
            "density" => (&mut s.density, Quantity::Density),
            "youngs_modulus" => (&mut s.youngs_modulus, Quantity::Pressure),
            "poisson_ratio" => (&mut s.poisson_ratio, Quantity::Dimensionless),
            "yield_stress" => (&mut s.yield_stress, Quantity::Pressure),
            _ => {
                return Err(at(
                    "unknown key; expected v0_scatter, or density, youngs_modulus, poisson_ratio or yield_stress (each also as <name>_factor, a multiplier of the target's value)".into(),
                ))
            }
        };
        let q = if factor { Quantity::Dimensionless } else { q };
        let d = distribution(value, key, q, &mut s.given)
            .ok_or_else(|| at(format!("expected a distribution as text, e.g. {key} = \"normal(...)\"")))?
            .map_err(at)?;
        *slot = Some(if factor {
            if d.mean() <= 0.0 {
                return Err(at(format!(
                    "a factor multiplies the target's value: expected a mean > 0, got {}",
                    d.mean()
                )));
            }
            PropertyScatter::Factor(d)
        } else {
            PropertyScatter::Value(d)
        });
    }
    Ok(s)
}

fn projectile(t: &toml::Table, origin: &str) -> Result<BandProjectile, String> {
    let (mut mass, mut diameter, mut speeds, mut points) = (None, None, None, DEFAULT_POINTS);
    let (mut name, mut nose, mut friction) = (None, "flat".to_string(), Dist::Fixed(0.0));
    let mut given = Vec::new();
    for (key, value) in t {
        let at = |m: String| format!("{origin} key '{key}': {m}");
        let as_dist = |q: Quantity, given: &mut Vec<String>| distribution(value, key, q, given).map(|d| d.map_err(at));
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
                friction = match as_dist(Quantity::Dimensionless, &mut given) {
                    Some(d) => d?,
                    None => Dist::Fixed(number(value).map_err(at)?),
                };
            }
            "mass" => {
                mass = Some(match (key.as_str(), as_dist(Quantity::Mass, &mut given)) {
                    ("mass", Some(d)) => d?,
                    _ => Dist::Fixed(quantity(value, key, Quantity::Mass).map_err(at)?),
                })
            }
            "diameter" => {
                diameter = Some(match (key.as_str(), as_dist(Quantity::Length, &mut given)) {
                    ("diameter", Some(d)) => d?,
                    _ => Dist::Fixed(quantity(value, key, Quantity::Length).map_err(at)?),
                })
            }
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
            "speed_points" => {
                points = value
                    .as_integer()
                    .filter(|n| (2..=1000).contains(n))
                    .ok_or_else(|| at("expected a whole number of speeds from 2 to 1000".into()))?
                    as usize
            }
            _ => {
                return Err(at(
                    "unknown key; expected name, mass_<unit>, diameter_<unit>, nose, friction, speeds_<unit> or speed_points".into(),
                ))
            }
        }
    }
    let mass_dist = mass.ok_or_else(|| format!("{origin}: missing mass_<unit> (mass_g = 3.6)"))?;
    let diameter_dist = diameter.ok_or_else(|| format!("{origin}: missing diameter_<unit> (diameter_mm = 6.4)"))?;
    let (mass, diameter) = (mass_dist.mean(), diameter_dist.mean());
    let nose = Nose::parse(&nose, diameter).map_err(|e| format!("{origin} key 'nose': {e}"))?;
    let projectile = Projectile::new(mass, diameter, nose, friction.mean()).map_err(|e| format!("{origin}: {e}"))?;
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
        points,
        mass: mass_dist,
        diameter: diameter_dist,
        friction,
        given,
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
    fn a_config_reads_distributions_in_mc_syntax_and_laws_to_compare() {
        let c = ReportConfig::from_toml(
            "compare = [\"forrestal1988\"]\n[scatter]\nv0_scatter = \"normal(0ft/s, 30ft/s)\"\nyield_stress = \"uniform(55ksi, 60ksi)\"\n[[projectile]]\nmass = \"normal(55gr, 0.5gr)\"\ndiameter_mm = 5.7\nfriction = \"uniform(0, 0.1)\"\n",
            "r.toml",
        )
        .unwrap();
        assert_eq!(c.compare, ["forrestal1988"]);
        let gr = 0.453_592_37 / 7000.0;
        assert_eq!(
            c.scatter.v0,
            Some(Dist::Normal {
                mean: 0.0,
                sd: 30.0 * 0.3048
            })
        );
        let ksi = 0.453_592_37 * 9.806_65 * 1e3 / (0.0254 * 0.0254);
        let Some(PropertyScatter::Value(Dist::Uniform { low, high })) = c.scatter.yield_stress else {
            panic!("{:?}", c.scatter.yield_stress)
        };
        assert!((low / (55.0 * ksi) - 1.0).abs() < 1e-15 && (high / (60.0 * ksi) - 1.0).abs() < 1e-15);
        assert_eq!(
            (c.scatter.density, c.scatter.youngs_modulus, c.scatter.poisson_ratio),
            (None, None, None)
        );
        let p = &c.projectiles[0];
        let Dist::Normal { mean, sd } = p.mass else {
            panic!("{:?}", p.mass)
        };
        assert!((mean / (55.0 * gr) - 1.0).abs() < 1e-15 && (sd / (0.5 * gr) - 1.0).abs() < 1e-15);
        assert!(
            (p.projectile.mass() / (55.0 * gr) - 1.0).abs() < 1e-15,
            "the nominal mass is the mean"
        );
        assert_eq!(p.diameter, Dist::Fixed(5.7e-3));
        assert_eq!(p.friction, Dist::Uniform { low: 0.0, high: 0.1 });
        assert!((p.projectile.friction() - 0.05).abs() < 1e-15);
        // In the order of the keys (a TOML table is read sorted).
        assert_eq!(p.given, ["friction = uniform(0, 0.1)", "mass = normal(55gr, 0.5gr)"]);
        // The drawn inputs: the projectile's and the scatter's; the rest fixed.
        let target = crate::TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
        let law = crate::b0::LawLibrary::shipped().resolve("forrestal1988", None).unwrap();
        let mut inputs = McInputs::nominal(
            &target,
            &p.projectile,
            vec![1000.0],
            crate::A0Law::Bishop,
            crate::mc::LawDraw::Fixed(law),
        );
        c.scatter.apply(p, &mut inputs);
        assert_eq!(
            (inputs.mass, inputs.friction, inputs.v0_scatter),
            (p.mass, p.friction, c.scatter.v0.unwrap())
        );
        assert_eq!(inputs.yield_stress, Dist::Uniform { low, high });
        assert_eq!(inputs.density, Dist::Fixed(target.density()));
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
            (
                "[scatter]\nv0 = \"normal(0m/s, 1m/s)\"",
                "r.toml: [scatter] key 'v0': unknown key",
            ),
            (
                "[scatter]\nyield_stress = 3",
                "[scatter] key 'yield_stress': expected a distribution as text",
            ),
            (
                "[scatter]\nyield_stress = \"normal(0.3GPa, 0.01g)\"",
                "[scatter] key 'yield_stress': 'g' in '0.01g' is not a unit of pressure",
            ),
            ("compare = [\"nope\"]", "r.toml: key 'compare': no b0 law named 'nope'"),
            (
                "[[projectile]]\nmass = \"normal(3.6g, -1g)\"\ndiameter_mm = 6.4",
                "[[projectile]] 1 key 'mass': 'normal(3.6g, -1g)'",
            ),
        ] {
            let e = ReportConfig::from_toml(text, "r.toml").unwrap_err();
            assert!(matches!(e, ReportError::Config { .. }), "{text}: {e:?}");
            assert!(e.to_string().contains(want), "{text}: {e}");
        }
    }
}
