//! Writing a dataset back out as a shots table and a history table, in CSV or
//! Parquet, in the units the paper uses (g, mm, km/s, GPa, us).

use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::shot::{Dataset, Shot, Uncertainty};
use super::table::Format;
use crate::io::{atomic_write, WriteError};
use crate::nose::Nose;

/// An SI value in a display unit, to 12 significant digits: drops the binary
/// noise of the conversion (1e-7 s * 1e6 = 0.09999999999999999 us) and nothing else.
fn tidy(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

fn nose_text(nose: &Nose) -> String {
    match nose {
        Nose::Flat(_) => "flat".into(),
        Nose::Hemisphere(_) => "hemisphere".into(),
        Nose::Cone(c) => format!("cone:{}deg", c.half_angle().to_degrees()),
        Nose::Ogive(o) => format!("ogive:{}", o.crh()),
        Nose::Profile(_) => "profile".into(),
    }
}

/// Writes `<stem>_shots.<ext>` and, if any shot has a history,
/// `<stem>_histories.<ext>` into `dir`. Both files are written atomically and
/// existing files are replaced only with `overwrite`.
///
/// # Errors
/// [`WriteError`]: a file that exists (without `overwrite`) or cannot be
/// written, checked for both files before either is written; a shot with a
/// profile nose (profiles live in their own files); or a `stem` that cannot
/// name a file inside `dir` ([`crate::io::check_file_stem`]).
pub fn write_dataset(
    data: &Dataset,
    dir: &Path,
    stem: &str,
    format: Format,
    overwrite: bool,
) -> Result<Vec<PathBuf>, WriteError> {
    crate::io::check_file_stem("the data set's name", stem)?;
    let ext = match format {
        Format::Csv => "csv",
        Format::Parquet => "parquet",
    };
    let shots_path = dir.join(format!("{stem}_shots.{ext}"));
    let hist_path = dir.join(format!("{stem}_histories.{ext}"));
    let has_history = data.shots.iter().any(|s| s.history.is_some());
    for p in [Some(&shots_path), has_history.then_some(&hist_path)]
        .into_iter()
        .flatten()
    {
        match std::fs::metadata(p) {
            Ok(m) if !m.is_file() => return Err(WriteError::NotRegular { path: p.clone() }),
            Ok(_) if !overwrite => return Err(WriteError::Exists { path: p.clone() }),
            _ => {}
        }
    }
    if let Some(s) = data
        .shots
        .iter()
        .find(|s| matches!(s.projectile.nose(), Nose::Profile(_)))
    {
        return Err(WriteError::Content(format!(
            "shot '{}' has a profile nose, which a shots table cannot hold",
            s.id
        )));
    }
    let mut shots = shots_frame(&data.shots)?;
    let bytes = encode(&mut shots, format)?;
    let history_bytes = match histories_frame(&data.shots)? {
        Some(mut df) => Some(encode(&mut df, format)?),
        None => None,
    };
    let mut written = Vec::new();
    atomic_write(&shots_path, &bytes, overwrite)?;
    written.push(shots_path);
    if let Some(b) = history_bytes {
        atomic_write(&hist_path, &b, overwrite)?;
        written.push(hist_path);
    }
    Ok(written)
}

/// The shots table, one row per shot, in the paper's units.
fn shots_frame(s: &[Shot]) -> Result<DataFrame, WriteError> {
    let n = s.len();
    let opt = |f: &dyn Fn(usize) -> Option<f64>| -> Vec<Option<f64>> { (0..n).map(f).collect() };
    let sd = |u: Uncertainty| {
        if let Uncertainty::StandardDeviation(s) = u {
            Some(s)
        } else {
            None
        }
    };
    let res = |u: Uncertainty| {
        if let Uncertainty::Resolution(r) = u {
            Some(r)
        } else {
            None
        }
    };
    DataFrame::new(
        n,
        vec![
            Column::new("shot_id".into(), s.iter().map(|x| x.id.clone()).collect::<Vec<_>>()),
            Column::new(
                "source".into(),
                s.iter().map(|x| x.source.label().to_string()).collect::<Vec<_>>(),
            ),
            Column::new(
                "target".into(),
                s.iter().map(|x| x.target.name().to_string()).collect::<Vec<_>>(),
            ),
            Column::new(
                "density_kg_m3".into(),
                s.iter().map(|x| x.target.density()).collect::<Vec<_>>(),
            ),
            Column::new(
                "youngs_modulus_gpa".into(),
                s.iter()
                    .map(|x| tidy(x.target.youngs_modulus() / 1e9))
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "poisson_ratio".into(),
                s.iter().map(|x| x.target.poisson_ratio()).collect::<Vec<_>>(),
            ),
            Column::new(
                "yield_stress_gpa".into(),
                s.iter()
                    .map(|x| tidy(x.target.yield_stress() / 1e9))
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "mass_g".into(),
                s.iter().map(|x| tidy(x.projectile.mass() * 1e3)).collect::<Vec<_>>(),
            ),
            Column::new(
                "diameter_mm".into(),
                s.iter()
                    .map(|x| tidy(x.projectile.diameter() * 1e3))
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "nose".into(),
                s.iter().map(|x| nose_text(x.projectile.nose())).collect::<Vec<_>>(),
            ),
            Column::new(
                "friction".into(),
                s.iter().map(|x| x.projectile.friction()).collect::<Vec<_>>(),
            ),
            Column::new(
                "impact_velocity_m_s".into(),
                s.iter().map(|x| x.impact_velocity).collect::<Vec<_>>(),
            ),
            Column::new(
                "final_depth_mm".into(),
                opt(&|i| s[i].final_depth.map(|o| tidy(o.value * 1e3))),
            ),
            Column::new(
                "final_depth_sd_mm".into(),
                opt(&|i| s[i].final_depth.and_then(|o| sd(o.uncertainty)).map(|v| tidy(v * 1e3))),
            ),
            Column::new(
                "final_depth_resolution_mm".into(),
                opt(&|i| s[i].final_depth.and_then(|o| res(o.uncertainty)).map(|v| tidy(v * 1e3))),
            ),
            Column::new(
                "stop_time_us".into(),
                opt(&|i| s[i].stop_time.map(|o| tidy(o.value * 1e6))),
            ),
            Column::new(
                "stop_time_sd_us".into(),
                opt(&|i| s[i].stop_time.and_then(|o| sd(o.uncertainty)).map(|v| tidy(v * 1e6))),
            ),
            Column::new(
                "stop_time_resolution_us".into(),
                opt(&|i| s[i].stop_time.and_then(|o| res(o.uncertainty)).map(|v| tidy(v * 1e6))),
            ),
            Column::new(
                "depth_noise_mm".into(),
                opt(&|i| s[i].depth_noise.map(|v| tidy(v * 1e3))),
            ),
        ],
    )
    .map_err(|e| WriteError::Content(e.to_string()))
}

/// The history table, one row per sample of every shot that has a history;
/// None when no shot has one.
fn histories_frame(s: &[Shot]) -> Result<Option<DataFrame>, WriteError> {
    if !s.iter().any(|x| x.history.is_some()) {
        return Ok(None);
    }
    let (mut ids, mut t, mut d) = (Vec::new(), Vec::new(), Vec::new());
    let with_v = s
        .iter()
        .filter_map(|x| x.history.as_ref())
        .all(|h| h.velocity.is_some());
    // A deceleration column only when every history has one (an SPH run's
    // does), as for the velocity: a table column cannot be half empty.
    let with_a = s
        .iter()
        .filter_map(|x| x.history.as_ref())
        .all(|h| h.deceleration.is_some());
    let (mut v, mut a) = (Vec::new(), Vec::new());
    for shot in s {
        if let Some(h) = &shot.history {
            for i in 0..h.len() {
                ids.push(shot.id.clone());
                t.push(tidy(h.time[i] * 1e6));
                d.push(tidy(h.depth[i] * 1e3));
                if with_v {
                    v.push(h.velocity.as_ref().map_or(f64::NAN, |vs| vs[i]));
                }
                if with_a {
                    a.push(h.deceleration.as_ref().map_or(f64::NAN, |xs| xs[i]));
                }
            }
        }
    }
    let mut cols = vec![
        Column::new("shot_id".into(), ids),
        Column::new("t_us".into(), t),
        Column::new("depth_mm".into(), d),
    ];
    if with_v {
        cols.push(Column::new("velocity_m_s".into(), v));
    }
    if with_a {
        cols.push(Column::new("deceleration_m_s2".into(), a));
    }
    let height = cols[0].len();
    DataFrame::new(height, cols)
        .map(Some)
        .map_err(|e| WriteError::Content(e.to_string()))
}

fn encode(df: &mut DataFrame, format: Format) -> Result<Vec<u8>, WriteError> {
    let mut buf = Vec::new();
    match format {
        Format::Csv => CsvWriter::new(&mut buf)
            .include_header(true)
            .with_float_scientific(None)
            .finish(df),
        Format::Parquet => ParquetWriter::new(&mut buf).finish(df).map(|_| ()),
    }
    .map_err(|e| WriteError::Content(e.to_string()))?;
    Ok(buf)
}
