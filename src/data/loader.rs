//! The loader: reads shots and history tables, checks everything, groups by shot.

use std::collections::HashMap;
use std::path::Path;

use sha2::{Digest, Sha256};

use super::columns::TableKind;
use super::problem::{Collector, Problem, Severity};
use super::shot::{Dataset, FileInfo, Shot, ShotHistory};
use super::shots_table::read_shots;
use super::table::{read_table, RawTable};
use crate::target::TargetLibrary;

/// What the loader needs besides the files.
#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// Target presets that a shots table may name.
    pub targets: TargetLibrary,
    /// Relative difference between v0 and the history's initial slope above
    /// which a warning is given.
    pub slope_warning: f64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            targets: TargetLibrary::shipped(),
            slope_warning: 0.1,
        }
    }
}

/// Everything a check found, and the data if there were no errors.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The shots (None if any error was found).
    pub dataset: Option<Dataset>,
    /// Errors and warnings, in file order.
    pub problems: Vec<Problem>,
}

impl CheckReport {
    /// Number of errors.
    pub fn errors(&self) -> usize {
        self.problems.iter().filter(|p| p.severity == Severity::Error).count()
    }
    /// Number of warnings.
    pub fn warnings(&self) -> usize {
        self.problems.iter().filter(|p| p.severity == Severity::Warning).count()
    }
}

/// Loads and checks files, returning the shots or every error found.
///
/// # Errors
/// All problems (errors and warnings) when any error is found.
pub fn load<P: AsRef<Path>>(paths: &[P], options: &LoadOptions) -> Result<(Dataset, Vec<Problem>), Vec<Problem>> {
    let report = check(paths, options);
    match report.dataset {
        Some(d) => Ok((d, report.problems)),
        None => Err(report.problems),
    }
}

/// Reads and checks files; reports every problem at once.
pub fn check<P: AsRef<Path>>(paths: &[P], options: &LoadOptions) -> CheckReport {
    let mut out = Collector::default();
    let mut tables = Vec::new();
    let mut files = Vec::new();
    for p in paths {
        if let Some((table, bytes)) = read_table(p.as_ref(), &mut out) {
            files.push(FileInfo {
                path: table.file.clone(),
                sha256: hex(&Sha256::digest(&bytes)),
                kind: table.kind,
                rows: table.rows,
                columns: {
                    let mut c: Vec<String> = table.columns.values().map(|(name, _)| name.clone()).collect();
                    c.sort();
                    c
                },
            });
            tables.push(table);
        }
    }
    let mut shots: Vec<Shot> = Vec::new();
    let mut seen: HashMap<String, (String, usize)> = HashMap::new();
    for t in tables.iter().filter(|t| t.kind == TableKind::Shots) {
        read_shots(t, options, &mut seen, &mut shots, &mut out);
    }
    let have_shots_table = tables.iter().any(|t| t.kind == TableKind::Shots);
    if !have_shots_table && tables.iter().any(|t| t.kind == TableKind::History) {
        let file = tables
            .iter()
            .find(|t| t.kind == TableKind::History)
            .map_or(String::new(), |t| t.file.clone());
        out.push(
            "no shots",
            Problem::error(
                &file,
                None,
                None,
                "a history table needs a shots table (v0, projectile, target) beside it",
            ),
        );
    }
    for t in tables.iter().filter(|t| t.kind == TableKind::History) {
        read_histories(t, &mut shots, have_shots_table, &mut out);
    }
    for shot in &shots {
        check_speed(shot, &mut out);
        check_history(shot, options, &mut out);
    }
    let problems = out.finish();
    let ok = !problems.iter().any(|p| p.severity == Severity::Error);
    CheckReport {
        dataset: ok.then_some(Dataset { shots, files }),
        problems,
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn read_histories(t: &RawTable, shots: &mut [Shot], have_shots_table: bool, out: &mut Collector) {
    let file = t.file.as_str();
    let (Some((id_col, ids)), Some((t_col, time)), Some((d_col, depth))) =
        (t.text("shot_id"), t.number("t"), t.number("depth"))
    else {
        return; // missing columns were reported from the header
    };
    let velocity = t.number("velocity");
    let decel = t.number("deceleration");
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (k, s) in shots.iter().enumerate() {
        index.insert(s.id.as_str(), k);
    }
    let mut unknown: HashMap<String, usize> = HashMap::new();
    // Per shot (by index): its history and the file row of each sample.
    let mut grouped: Vec<Option<(ShotHistory, Vec<usize>)>> = vec![None; shots.len()];
    // A shot's samples are usually consecutive: the last id found is tried first.
    let mut last: Option<(&str, usize)> = None;
    for i in 0..t.rows {
        let row = t.row(i);
        let Some(id) = ids[i].as_deref() else {
            out.push(
                "missing",
                Problem::error(file, Some(row), Some(id_col), "missing shot id"),
            );
            continue;
        };
        let k = match last {
            Some((previous, k)) if previous == id => k,
            _ => {
                let Some(&k) = index.get(id) else {
                    unknown.entry(id.to_string()).or_insert(row);
                    continue;
                };
                last = Some((id, k));
                k
            }
        };
        let (Some(ti), Some(di)) = (time[i], depth[i]) else {
            if time[i].is_none() && !t.bad.contains(&(i, "t")) {
                out.push("missing", Problem::error(file, Some(row), Some(t_col), "missing time"));
            }
            if depth[i].is_none() && !t.bad.contains(&(i, "depth")) {
                out.push("missing", Problem::error(file, Some(row), Some(d_col), "missing depth"));
            }
            continue;
        };
        let (h, rows) = grouped[k].get_or_insert_with(|| {
            (
                ShotHistory {
                    velocity: velocity.map(|_| Vec::new()),
                    deceleration: decel.map(|_| Vec::new()),
                    ..Default::default()
                },
                Vec::new(),
            )
        });
        if let (Some(&prev), Some(&prev_row)) = (h.time.last(), rows.last()) {
            if ti <= prev {
                out.push(
                    "time order",
                    Problem::error(
                        file,
                        Some(row),
                        Some(t_col),
                        format!("time does not increase within shot '{id}' (previous sample at row {prev_row})"),
                    ),
                );
            }
        }
        rows.push(row);
        h.time.push(ti);
        h.depth.push(di);
        if let (Some(vs), Some((_, v))) = (h.velocity.as_mut(), velocity) {
            vs.push(v[i].unwrap_or(f64::NAN));
        }
        if let (Some(ds), Some((_, d))) = (h.deceleration.as_mut(), decel) {
            ds.push(d[i].unwrap_or(f64::NAN));
        }
    }
    if have_shots_table {
        let mut unknown: Vec<_> = unknown.into_iter().collect();
        unknown.sort_by_key(|(_, r)| *r);
        for (id, row) in unknown {
            out.push(
                "unknown shot",
                Problem::error(
                    file,
                    Some(row),
                    Some(id_col),
                    format!("history of shot '{id}', which is not in the shots table"),
                ),
            );
        }
    }
    let mut grouped: Vec<_> = grouped
        .into_iter()
        .enumerate()
        .filter_map(|(k, g)| g.map(|g| (k, g)))
        .collect();
    grouped.sort_by_key(|(_, (_, rows))| rows.first().copied());
    for (k, (h, rows)) in grouped {
        check_depths(&shots[k], &h, &rows, file, d_col, out);
        check_clock(&shots[k], &h, &rows, file, t_col, out);
        if let Some((v_col, _)) = velocity {
            check_velocity_sign(&shots[k], &h, &rows, file, v_col, out);
        }
        for (name, series) in [("velocity", &h.velocity), ("deceleration", &h.deceleration)] {
            if series.as_ref().is_some_and(|v| v.iter().any(|x| x.is_nan())) {
                out.push(
                    "missing",
                    Problem::error(
                        file,
                        None,
                        Some(name),
                        format!("shot '{}' has samples without a {name}", shots[k].id),
                    ),
                );
            }
        }
        if shots[k].history.is_some() {
            out.push(
                "duplicate history",
                Problem::error(
                    file,
                    None,
                    Some(id_col),
                    format!("shot '{}' has a history in two files", shots[k].id),
                ),
            );
        }
        shots[k].history = Some(h);
    }
}

/// Depth must not fall by more than the stated noise can explain.
///
/// With N samples of Gaussian noise sigma, the spread between the highest and the
/// lowest noise value is about 2 sqrt(2 ln N) sigma, so a fall below the running
/// maximum larger than (2 sqrt(2 ln N) + 2) sigma is not noise (8.5 sigma for 200
/// samples, 12.5 sigma for a million). With no noise stated, only round-off
/// (1e-9 of the largest depth) is allowed.
fn check_depths(shot: &Shot, h: &ShotHistory, rows: &[usize], file: &str, column: &str, out: &mut Collector) {
    let max_depth = h.depth.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let n = h.len().max(2) as f64;
    let allowed = shot
        .depth_noise
        .map_or(1e-9 * max_depth, |s| (2.0 * (2.0 * n.ln()).sqrt() + 2.0) * s);
    let mut peak = (f64::NEG_INFINITY, 0usize);
    for (i, &d) in h.depth.iter().enumerate() {
        if d < peak.0 - allowed {
            let why = match shot.depth_noise {
                Some(s) => format!(
                    "the stated noise ({:.4} mm) explains ({:.4} mm)",
                    s * 1e3,
                    allowed * 1e3
                ),
                None => "round-off allows; state depth_noise_<unit> in the shots table if the depths are noisy".into(),
            };
            out.push(
                "depth decreases",
                Problem::error(
                    file,
                    Some(rows[i]),
                    Some(column),
                    format!(
                        "depth of shot '{}' falls to {:.4} mm from {:.4} mm (row {}), more than {why}",
                        shot.id,
                        d * 1e3,
                        peak.0 * 1e3,
                        rows[peak.1]
                    ),
                ),
            );
            return;
        }
        if d > peak.0 {
            peak = (d, i);
        }
    }
}

/// A history should start at the impact: the fits take t = 0 as the moment
/// the nose meets the target. Extrapolated back along the initial slope,
/// the depth reaches zero at `t0 - d0 / slope`; a warning when that is off
/// zero by more than 2% of the history's duration (a clock started before
/// or after the impact, or a depth measured from another datum).
fn check_clock(shot: &Shot, h: &ShotHistory, rows: &[usize], file: &str, column: &str, out: &mut Collector) {
    let (Some(&t0), Some(&t1), Some(&d0)) = (h.time.first(), h.time.last(), h.depth.first()) else {
        return;
    };
    let span = t1 - t0;
    let Some((slope, _)) = initial_slope(h, shot.depth_noise) else {
        return;
    };
    if !(span > 0.0 && slope > 0.0) {
        return;
    }
    let t_contact = t0 - d0 / slope;
    if t_contact.abs() > 0.02 * (t1 - t_contact.min(t0)) {
        out.push(
            "clock offset",
            Problem::warning(
                file,
                rows.first().copied(),
                Some(column),
                format!(
                    "shot '{}': the history's depth extrapolates to zero at t = {:.3} us, not at t = 0; the fits take t = 0 as the impact, so shift the clock (or the depth datum) to start there",
                    shot.id,
                    t_contact * 1e6
                ),
            ),
        );
    }
}

/// Velocities are positive into the target. A history whose velocities are
/// mostly negative while its depth grows has the sign convention reversed.
fn check_velocity_sign(shot: &Shot, h: &ShotHistory, rows: &[usize], file: &str, column: &str, out: &mut Collector) {
    let Some(v) = &h.velocity else { return };
    let negative = v.iter().filter(|x| **x < 0.0).count();
    let grows = h.depth.last().zip(h.depth.first()).is_some_and(|(b, a)| b > a);
    if grows && 2 * negative > v.len() {
        let first = v.iter().position(|x| *x < 0.0).unwrap_or(0);
        out.push(
            "velocity sign",
            Problem::warning(
                file,
                rows.get(first).copied(),
                Some(column),
                format!(
                    "shot '{}': {negative} of {} velocities are negative while the depth grows; penfit expects the velocity positive into the target (m/s), the slope of the depth",
                    shot.id,
                    v.len()
                ),
            ),
        );
    }
}

/// An impact speed above the target's elastic wave speed is outside the
/// rigid-projectile model, and far above it is most often a column in m/s
/// under a `_km_s` header.
fn check_speed(shot: &Shot, out: &mut Collector) {
    let c = shot.target.wave_speed();
    let v0 = shot.impact_velocity;
    if v0 > c {
        out.push(
            "above wave speed",
            Problem::warning(
                &shot.file,
                None,
                Some("impact_velocity"),
                format!(
                    "shot '{}': impact velocity {:.3} km/s is {:.1} times the target's elastic wave speed {:.3} km/s, far outside the rigid-projectile model; is the column's unit right (m/s values under a _km_s header)?",
                    shot.id,
                    v0 / 1e3,
                    v0 / c,
                    c / 1e3
                ),
            ),
        );
    }
}

/// The initial slope of a history should match v0 (a warning otherwise).
fn check_history(shot: &Shot, options: &LoadOptions, out: &mut Collector) {
    let Some(h) = &shot.history else { return };
    let file = &shot.file;
    if let Some((slope, se)) = initial_slope(h, shot.depth_noise) {
        let v0 = shot.impact_velocity;
        if v0 > 0.0 && (slope - v0).abs() > options.slope_warning * v0 + 3.0 * se {
            out.push(
                "initial slope",
                Problem::warning(
                    file,
                    None,
                    Some("impact_velocity"),
                    format!(
                        "shot '{}': impact velocity {:.1} m/s disagrees with the history's initial slope {:.1} +- {:.1} m/s ({:+.0}%)",
                        shot.id,
                        v0,
                        slope,
                        se,
                        100.0 * (slope - v0) / v0
                    ),
                ),
            );
        }
    }
}

/// Slope at the first sample, and its standard error, from a quadratic fitted to
/// the first 10% of the samples (at least 6): d = c0 + c1 t' + c2 t'^2, t' = t - t0,
/// by QR. The noise is the stated sigma, else the fit's residual.
fn initial_slope(h: &ShotHistory, noise: Option<f64>) -> Option<(f64, f64)> {
    let n = (h.len() / 10).max(6).min(h.len());
    if n < 2 {
        return None;
    }
    let t0 = h.time[0];
    let span = h.time[n - 1] - t0;
    if span.is_nan() || span <= 0.0 {
        return None;
    }
    if n < 4 {
        let slope = (h.depth[n - 1] - h.depth[0]) / span;
        return slope.is_finite().then_some((slope, 0.0));
    }
    // Scaled time u = t'/span in [0, 1] keeps the design matrix well conditioned.
    let x = nalgebra::DMatrix::from_fn(n, 3, |i, j| ((h.time[i] - t0) / span).powi(j as i32));
    let y = nalgebra::DVector::from_iterator(n, h.depth[..n].iter().copied());
    // Least squares through the thin QR: c = R^-1 Q^T y.
    let qr = x.clone().qr();
    let r = qr.r();
    let r_inv = r.try_inverse()?;
    let c = &r_inv * (qr.q().transpose() * &y);
    let residual = (&x * &c - &y).norm_squared() / (n - 3) as f64;
    let sigma2 = noise.map_or(residual, |s| s * s);
    let cov = &r_inv * r_inv.transpose() * sigma2;
    let slope = c[1] / span;
    let se = cov[(1, 1)].max(0.0).sqrt() / span;
    (slope.is_finite() && se.is_finite()).then_some((slope, se))
}
