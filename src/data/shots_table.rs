//! Reading a shots table: one [`Shot`] per row, with every bad cell reported
//! by file, row and column, and a row kept only when all its cells are good.

use std::collections::HashMap;

use super::loader::LoadOptions;
use super::problem::{Collector, Problem};
use super::shot::{Observation, Shot, Source, Uncertainty};
use super::table::RawTable;
use crate::nose::Nose;
use crate::projectile::Projectile;
use crate::target::Target;

/// Reads the shots of `t` into `shots`. `seen` holds every shot id read so
/// far (from any file), with where it was first seen.
pub(super) fn read_shots(
    t: &RawTable,
    options: &LoadOptions,
    seen: &mut HashMap<String, (String, usize)>,
    shots: &mut Vec<Shot>,
    out: &mut Collector,
) {
    for i in 0..t.rows {
        let mut row = ShotRow { t, i, errs: Vec::new() };
        let shot = row.read(options, seen);
        let clean = row.errs.is_empty() && !t.bad.iter().any(|&(k, _)| k == i);
        for (kind, column, message) in row.errs {
            out.push(kind, Problem::error(&t.file, Some(t.row(i)), Some(&column), message));
        }
        if let (true, Some(shot)) = (clean, shot) {
            match shot {
                Ok(shot) => shots.push(shot),
                Err(e) => out.push("projectile", Problem::error(&t.file, Some(t.row(i)), None, e)),
            }
        }
    }
}

/// One row of a shots table while it is read, and the problems found in it
/// so far: (kind, column as written in the file, message).
struct ShotRow<'a> {
    t: &'a RawTable,
    i: usize,
    errs: Vec<(&'static str, String, String)>,
}

/// The target's own columns of a row (SI), each None where absent or bad.
struct TargetCells {
    density: Option<f64>,
    modulus: Option<f64>,
    poisson_ratio: Option<f64>,
    yield_stress: Option<f64>,
}

impl ShotRow<'_> {
    /// The column of `base` as the file writes it (with its unit).
    fn name(&self, base: &str) -> String {
        self.t.columns.get(base).map_or(base.to_string(), |c| c.0.clone())
    }

    fn has(&self, base: &str) -> bool {
        self.t.columns.contains_key(base)
    }

    fn text(&self, base: &str) -> Option<String> {
        self.t
            .text(base)
            .and_then(|(_, v)| v[self.i].as_deref().map(str::to_string))
    }

    fn value(&self, base: &str) -> Option<f64> {
        self.t.number(base).and_then(|(_, v)| v[self.i])
    }

    fn error(&mut self, kind: &'static str, base: &str, message: impl Into<String>) {
        let column = self.name(base);
        self.errs.push((kind, column, message.into()));
    }

    /// The value of `base` (SI) if present and in range (> 0 where
    /// `positive`, else >= 0). A value out of range is reported in the
    /// file's unit; a missing `required` value is reported unless its cell
    /// was already reported as unreadable.
    fn number(&mut self, base: &'static str, what: &str, required: bool, positive: bool) -> Option<f64> {
        match self.value(base) {
            Some(v) if (positive && v > 0.0) || (!positive && v >= 0.0) => Some(v),
            Some(v) => {
                let shown = v / self.t.factors.get(base).copied().unwrap_or(1.0);
                let shown = format!("{shown:.10e}").parse::<f64>().unwrap_or(shown);
                let sign = if positive { "> 0" } else { ">= 0" };
                self.error("range", base, format!("{what} must be {sign}, got {shown}"));
                None
            }
            None => {
                if required && self.has(base) && !self.t.bad.contains(&(self.i, base)) {
                    self.error("missing", base, format!("missing {what}"));
                }
                None
            }
        }
    }

    /// An observation `base` (>= 0) with its standard deviation
    /// (`base_sd`) or resolution (`base_resolution`), each > 0.
    fn observation(
        &mut self,
        [base, sd, resolution]: [&'static str; 3],
        what: &str,
    ) -> (Option<f64>, Option<f64>, Option<f64>) {
        (
            self.number(base, what, false, false),
            self.number(sd, &format!("{what}'s standard deviation"), false, true),
            self.number(resolution, &format!("{what}'s resolution"), false, true),
        )
    }

    /// The whole row: the shot, or the projectile's error; None where a cell
    /// the shot needs is missing or bad (each such cell is in `errs`).
    fn read(
        &mut self,
        options: &LoadOptions,
        seen: &mut HashMap<String, (String, usize)>,
    ) -> Option<Result<Shot, String>> {
        let id = self.id(seen);
        let source = self.source();
        let mass = self.number("mass", "the mass", true, true);
        let diameter = self.number("diameter", "the diameter", true, true);
        let v0 = self.number("impact_velocity", "the impact velocity", true, false);
        let density = self.number("density", "the density", false, true);
        let modulus = self.number("youngs_modulus", "Young's modulus", false, true);
        let yield_stress = self.number("yield_stress", "the yield stress", false, false);
        let friction = self
            .number("friction", "the friction coefficient", false, false)
            .unwrap_or(0.0);
        let (final_depth, final_sd, final_res) = self.observation(
            ["final_depth", "final_depth_sd", "final_depth_resolution"],
            "the final depth",
        );
        let (stop_time, stop_sd, stop_res) =
            self.observation(["stop_time", "stop_time_sd", "stop_time_resolution"], "the stop time");
        let depth_noise = self.number("depth_noise", "the depth noise", false, true);
        let cells = TargetCells {
            density,
            modulus,
            poisson_ratio: self.value("poisson_ratio"),
            yield_stress,
        };
        let target = self.target(options, id.as_deref(), &cells);
        let nose = self.nose(diameter);
        let (id, source, target, mass, diameter, nose, v0) = (id?, source?, target?, mass?, diameter?, nose?, v0?);
        let file = self.t.file.clone();
        Some(
            Projectile::new(mass, diameter, nose, friction)
                .map(|projectile| Shot {
                    id,
                    source,
                    target,
                    projectile,
                    impact_velocity: v0,
                    history: None,
                    final_depth: observation(final_depth, final_sd, final_res),
                    stop_time: observation(stop_time, stop_sd, stop_res),
                    depth_noise,
                    file,
                })
                .map_err(|e| e.to_string()),
        )
    }

    /// The shot id, checked to be present and not seen before.
    fn id(&mut self, seen: &mut HashMap<String, (String, usize)>) -> Option<String> {
        let id = self.text("shot_id");
        if id.is_none() && self.has("shot_id") {
            self.error("missing", "shot_id", "missing: every shot needs an id");
        }
        if let Some(id) = &id {
            if let Some((f, r)) = seen.get(id) {
                let message = format!("duplicate shot id '{id}' (first at {f} row {r})");
                self.error("duplicate id", "shot_id", message);
            } else {
                seen.insert(id.clone(), (self.t.file.clone(), self.t.row(self.i)));
            }
        }
        id
    }

    fn source(&mut self) -> Option<Source> {
        match self.text("source") {
            Some(s) => Source::parse(&s).or_else(|| {
                self.error("source", "source", format!("'{s}' is not sph, experiment or synthetic"));
                None
            }),
            None => {
                if self.has("source") {
                    self.error("missing", "source", "missing: expected sph, experiment or synthetic");
                }
                None
            }
        }
    }

    /// A named preset (with any of the row's own values in its place), or a
    /// target from the row's four material columns.
    fn target(&mut self, options: &LoadOptions, id: Option<&str>, cells: &TargetCells) -> Option<Target> {
        match self.text("target") {
            Some(preset_name) => match options.targets.get(&preset_name) {
                Ok(preset) => preset
                    .with_values(
                        cells.density.unwrap_or(preset.density()),
                        cells.modulus.unwrap_or(preset.youngs_modulus()),
                        cells.poisson_ratio.unwrap_or(preset.poisson_ratio()),
                        cells.yield_stress.unwrap_or(preset.yield_stress()),
                    )
                    .map_err(|e| self.error("target", "target", e.to_string()))
                    .ok(),
                Err(e) => {
                    self.error("target", "target", e.to_string());
                    None
                }
            },
            // A material cell is present but bad: that error says enough.
            None if ["density", "youngs_modulus", "yield_stress"]
                .iter()
                .any(|b| self.value(b).is_some())
                && !self.errs.is_empty() =>
            {
                None
            }
            None => match (cells.density, cells.modulus, cells.poisson_ratio, cells.yield_stress) {
                (Some(d), Some(e), Some(n), Some(y)) => {
                    Target::new(format!("{}-target", id.unwrap_or_default()), d, e, n, y)
                        .map_err(|e| self.error("target", "poisson_ratio", e.to_string()))
                        .ok()
                }
                _ => {
                    self.errs.push((
                        "target",
                        "target".into(),
                        "missing: name a target preset, or give density_<unit>, youngs_modulus_<unit>, poisson_ratio and yield_stress_<unit>".into(),
                    ));
                    None
                }
            },
        }
    }

    fn nose(&mut self, diameter: Option<f64>) -> Option<Nose> {
        match (self.text("nose"), diameter) {
            (Some(n), Some(d)) => Nose::parse(&n, d)
                .map_err(|e| self.error("nose", "nose", e.message))
                .ok(),
            (None, _) if self.has("nose") => {
                self.error(
                    "missing",
                    "nose",
                    "missing: expected flat, hemisphere, cone:<angle>deg, ogive:<CRH> or ogive-radius:<s>mm",
                );
                None
            }
            _ => None,
        }
    }
}

/// An observation with the uncertainty its row states: a standard
/// deviation if given, else a resolution.
fn observation(value: Option<f64>, sd: Option<f64>, res: Option<f64>) -> Option<Observation> {
    value.map(|v| Observation {
        value: v,
        uncertainty: match (sd, res) {
            (Some(s), _) => Uncertainty::StandardDeviation(s),
            (None, Some(r)) => Uncertainty::Resolution(r),
            _ => Uncertainty::Unknown,
        },
    })
}
