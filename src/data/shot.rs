//! The data model: a shot and its observations, in SI units.

use crate::projectile::Projectile;
use crate::target::Target;

/// Where a shot's data come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// A hydrocode (SPH, Autodyn, LS-DYNA) run.
    Sph,
    /// A range experiment.
    Experiment,
    /// penfit's synthetic generator.
    Synthetic,
}

impl Source {
    /// Lower-case name as written in files.
    pub fn label(self) -> &'static str {
        match self {
            Source::Sph => "sph",
            Source::Experiment => "experiment",
            Source::Synthetic => "synthetic",
        }
    }

    /// Parses `sph`, `experiment` or `synthetic` (also `hydrocode`, `exp`).
    pub fn parse(text: &str) -> Option<Source> {
        match text.trim().to_ascii_lowercase().as_str() {
            "sph" | "hydrocode" | "simulation" => Some(Source::Sph),
            "experiment" | "exp" | "range" => Some(Source::Experiment),
            "synthetic" | "synth" => Some(Source::Synthetic),
            _ => None,
        }
    }
}

/// How well an observation is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Uncertainty {
    /// A standard deviation (in the value's SI unit).
    StandardDeviation(f64),
    /// The value was rounded to this step (the paper's whole mm and us): the
    /// true value lies within +- step/2, a standard deviation of step/sqrt(12).
    Resolution(f64),
    /// Not stated.
    Unknown,
}

impl Uncertainty {
    /// The standard deviation this implies, if any.
    pub fn standard_deviation(&self) -> Option<f64> {
        match *self {
            Uncertainty::StandardDeviation(s) => Some(s),
            Uncertainty::Resolution(r) => Some(r / 12f64.sqrt()),
            Uncertainty::Unknown => None,
        }
    }
}

/// A measured value with its uncertainty (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The value.
    pub value: f64,
    /// How well it is known.
    pub uncertainty: Uncertainty,
}

/// A depth-time history (SI): time (s), depth (m), and optionally velocity (m/s)
/// and deceleration (m/s^2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ShotHistory {
    /// Time (s).
    pub time: Vec<f64>,
    /// Depth (m).
    pub depth: Vec<f64>,
    /// Velocity (m/s), if recorded.
    pub velocity: Option<Vec<f64>>,
    /// Deceleration (m/s^2), if recorded.
    pub deceleration: Option<Vec<f64>>,
}

impl ShotHistory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// One shot: a projectile fired into a target at one impact speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Shot {
    /// Unique id.
    pub id: String,
    /// Where the data come from.
    pub source: Source,
    /// The target (a preset, possibly with overridden properties).
    pub target: Target,
    /// The projectile.
    pub projectile: Projectile,
    /// Impact speed v0 (m/s).
    pub impact_velocity: f64,
    /// The depth-time history, if any.
    pub history: Option<ShotHistory>,
    /// The final depth Lf (m), if observed.
    pub final_depth: Option<Observation>,
    /// The stop time tf (s), if observed.
    pub stop_time: Option<Observation>,
    /// Standard deviation of the history's depths (m), if stated.
    pub depth_noise: Option<f64>,
    /// The file the shot came from.
    pub file: String,
}

impl Shot {
    /// The final depth seen: the observed Lf, else the history's last depth.
    pub fn final_depth_seen(&self) -> Option<f64> {
        self.final_depth
            .map(|o| o.value)
            .or_else(|| self.history.as_ref().and_then(|h| h.depth.last().copied()))
    }
}

/// A file that was read, with its content hash for provenance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileInfo {
    /// The path as given.
    pub path: String,
    /// SHA-256 of the file's bytes, hex.
    pub sha256: String,
    /// Shots or history table.
    pub kind: super::TableKind,
    /// Data rows.
    pub rows: usize,
    /// The columns read, as the file names them (units included), sorted.
    pub columns: Vec<String>,
}

impl FileInfo {
    /// The unit a column of this file gave `base` in (`impact_velocity` ->
    /// ft/s for `impact_velocity_ft_s`), if the file has it.
    pub fn unit_of(&self, base: &str) -> Option<crate::units::Unit> {
        self.columns.iter().find_map(|c| match crate::units::split_column(c) {
            (b, Some(u)) if b == base => Some(u),
            _ => None,
        })
    }
}

/// Shots grouped from one or more files.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dataset {
    /// The shots, in file order.
    pub shots: Vec<Shot>,
    /// The files they came from.
    pub files: Vec<FileInfo>,
}

impl Dataset {
    /// The shot with this id.
    pub fn get(&self, id: &str) -> Option<&Shot> {
        self.shots.iter().find(|s| s.id == id)
    }
}
