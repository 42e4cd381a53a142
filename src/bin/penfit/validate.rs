//! `penfit validate`: leave-one-group-out validation of the calibrated law.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::data::Source;
use penfit::fit::validate::{validate_held, validate_in_folds, GroupBy, Validation, LEVELS};

use crate::fit::{depth_observations, depth_options, parse_forms, read_files, DepthArgs};

#[derive(clap::Args)]
pub struct Args {
    /// Shots and history tables (CSV or Parquet).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Hold out one group at a time: shot, nose, source or target.
    #[arg(long, default_value = "shot")]
    by: String,
    /// Hold out K folds of shots in turn instead (the shots in order of
    /// speed, every K-th in the same fold): K refits of the chain, where
    /// --by shot makes one per shot.
    #[arg(long, conflicts_with_all = ["by", "held_source"])]
    folds: Option<usize>,
    /// Hold out only groups of this source (sph or experiment); the other
    /// sources' shots always stay in the training data.
    #[arg(long)]
    held_source: Option<String>,
    /// Only the shots on this target (default: every shot).
    #[arg(long)]
    target: Option<String>,
    /// Forms to compare in each fold, e.g. constant,linear,bounded (default: all).
    #[arg(long, value_delimiter = ',')]
    forms: Option<Vec<String>>,
    /// A0 law: bishop, tate or a number.
    #[arg(long, default_value = "bishop")]
    a0: String,
    /// Extra target presets (CSV).
    #[arg(long)]
    targets: Option<PathBuf>,
    #[command(flatten)]
    depth: DepthArgs,
    /// JSON output.
    #[arg(long)]
    json: bool,
}

fn table(v: &Validation) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "leave-one-{}-out validation, {} held-out shots, law chosen by {} in each fold",
        v.by, v.n, v.rule
    );
    let _ = writeln!(
        out,
        "{:<26} {:>9} {:>9} {:>9} {:>21} {:>6}  form",
        "shot", "v0 (m/s)", "Lf (mm)", "pred (mm)", "95% prediction (mm)", "PIT"
    );
    for s in &v.shots {
        let top = s.bands_mm[LEVELS.len() - 1];
        let _ = writeln!(
            out,
            "{:<26} {:>9.0} {:>9.1} {:>9.1} {:>21} {:>6.3}  {}",
            s.shot_id,
            s.v0_m_s,
            s.observed_mm,
            s.predicted_mm,
            format!("[{:.1}, {:.1}]", top[0], top[1]),
            s.pit,
            s.form
        );
    }
    let _ = writeln!(out);
    for (level, c) in &v.coverage {
        let p: f64 = level.parse().unwrap_or(0.0);
        let _ = writeln!(
            out,
            "coverage of the {:.0}% prediction band: {:.1}% ({} of {})",
            p * 100.0,
            c * 100.0,
            (c * v.n as f64).round(),
            v.n
        );
    }
    let _ = writeln!(
        out,
        "median relative half-width (95%): {:.1}%\ninterval score (95%): {:.2} mm\nbias: {:+.2} mm\nRMSE: {:.2} mm",
        v.median_relative_half_width * 100.0,
        v.interval_score,
        v.bias_mm,
        v.rmse_mm
    );
    let _ = writeln!(out, "PIT histogram (10 bins): {:?}", v.pit_histogram);
    out
}

pub fn run(args: Args) -> Result<()> {
    let by =
        GroupBy::parse(&args.by).ok_or_else(|| anyhow!("--by '{}' is not shot, nose, source or target", args.by))?;
    let held = match &args.held_source {
        None => None,
        Some(s) => {
            Some(Source::parse(s).ok_or_else(|| anyhow!("--held-source '{s}' is not sph, experiment or synthetic"))?)
        }
    };
    let (options, rule) = depth_options(&args.depth, 0.95, by.matching_rule())?;
    let forms = parse_forms(args.forms.as_deref())?;
    let data = read_files(&args.files, args.targets.as_deref())?;
    let a0 = penfit::A0Law::parse(&args.a0).map_err(|e| anyhow!("--a0: {e}"))?;
    let (obs, skipped) = depth_observations(&data, args.target.as_deref(), a0)?;
    crate::fit::require_observations(&obs, &skipped)?;
    for (id, why) in &skipped {
        eprintln!("not used: {id}: {why}");
    }
    let v = match args.folds {
        Some(k) if k < 2 || k > obs.len() => bail!(
            "--folds {k}: expected from 2 to the number of shots with final depths ({})",
            obs.len()
        ),
        Some(k) => validate_in_folds(&obs, k, &forms, &options, rule)?,
        None => validate_held(&obs, by, &forms, &options, rule, held)?,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", table(&v));
    }
    Ok(())
}
