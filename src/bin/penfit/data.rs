//! `penfit data check | summary | synth | import`.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::b0::LawLibrary;
use penfit::data::synth::{generate, SynthSpec};
use penfit::data::{check, read_two_column, write_dataset, Dataset, Format, LoadOptions, Severity, TwoColumnOptions};
use penfit::nose::Nose;
use penfit::scene_spec::parse_speeds;
use penfit::units::{lookup, parse_quantity, Quantity};
use penfit::{Projectile, TargetLibrary};

#[derive(clap::Subcommand)]
pub enum Command {
    /// Check data files and report every problem (file, row, column); exits 1 on any error.
    Check(CheckArgs),
    /// One line per shot: source, target, v0, samples, final depth.
    Summary(CheckArgs),
    /// Generate synthetic depth-time histories from a known b0 law, with truth.toml.
    Synth(SynthArgs),
    /// Convert a two-column hydrocode export (time, depth) into penfit's tables.
    Import(ImportArgs),
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Shots and history tables (CSV or Parquet).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Extra target presets (CSV).
    #[arg(long)]
    targets: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct SynthArgs {
    /// Output folder.
    #[arg(long, default_value = "data/synthetic")]
    out: PathBuf,
    /// Seed of the noise.
    #[arg(long, default_value_t = 20120322)]
    seed: u64,
    /// Depth noise standard deviation, e.g. 0.05mm.
    #[arg(long, default_value = "0.05mm")]
    noise: String,
    /// Impact speeds.
    #[arg(long, default_value = "0.5:2.5:0.25km/s")]
    speeds: String,
    /// Targets, each with its truth law as TARGET=LAW (default: the paper's quartics).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "aluminium-1=quartic-0.4gpa,aluminium-2=quartic-0.8gpa"
    )]
    truth: Vec<String>,
    /// Samples per history.
    #[arg(long, default_value_t = 200)]
    samples: usize,
    /// csv or parquet.
    #[arg(long, default_value = "csv")]
    format: String,
    /// Replace existing files.
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
pub struct ImportArgs {
    /// The two-column export.
    file: PathBuf,
    /// Unit of the time column, e.g. us, ms, s.
    #[arg(long)]
    t_unit: String,
    /// Unit of the depth column, e.g. mm, m.
    #[arg(long)]
    depth_unit: String,
    /// Shot id.
    #[arg(long)]
    shot_id: String,
    /// sph, experiment or synthetic.
    #[arg(long, default_value = "sph")]
    source: String,
    /// Target preset.
    #[arg(long)]
    target: String,
    /// Projectile mass, e.g. 3.6g.
    #[arg(long)]
    mass: String,
    /// Shank diameter, e.g. 6.4mm.
    #[arg(long)]
    diameter: String,
    /// Nose (as for predict).
    #[arg(long, default_value = "flat")]
    nose: String,
    /// Friction.
    #[arg(long, default_value_t = 0.0)]
    friction: f64,
    /// Impact speed, e.g. 1km/s.
    #[arg(long)]
    speed: String,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// csv or parquet.
    #[arg(long, default_value = "csv")]
    format: String,
    /// Replace existing files.
    #[arg(long)]
    force: bool,
}

fn options(targets: &Option<PathBuf>) -> Result<LoadOptions> {
    let mut o = LoadOptions::default();
    if let Some(p) = targets {
        o.targets.extend(TargetLibrary::from_file(p)?);
    }
    Ok(o)
}

fn format(text: &str) -> Result<Format> {
    match text {
        "csv" => Ok(Format::Csv),
        "parquet" => Ok(Format::Parquet),
        other => bail!("--format '{other}' is not csv or parquet"),
    }
}

/// Runs a data command; returns the exit code (1 when a check finds errors).
pub fn run(command: Command) -> Result<u8> {
    match command {
        Command::Check(a) => {
            let report = check(&a.files, &options(&a.targets)?);
            for p in &report.problems {
                println!("{p}");
            }
            let shots = report.dataset.as_ref().map_or(0, |d| d.shots.len());
            println!(
                "{} error(s), {} warning(s); {} shot(s) read from {} file(s)",
                report.errors(),
                report.warnings(),
                shots,
                a.files.len()
            );
            Ok(if report.errors() > 0 { 1 } else { 0 })
        }
        Command::Summary(a) => {
            let report = check(&a.files, &options(&a.targets)?);
            for p in report.problems.iter().filter(|p| p.severity == Severity::Error) {
                eprintln!("{p}");
            }
            let Some(d) = report.dataset else { return Ok(1) };
            summary(&d);
            Ok(0)
        }
        Command::Synth(a) => {
            let noise = parse_quantity(&a.noise, Quantity::Length).map_err(|e| anyhow!("--noise: {e}"))?;
            let speeds = parse_speeds(&a.speeds).map_err(|e| anyhow!("--speeds: {e}"))?;
            let targets = TargetLibrary::shipped();
            let laws = LawLibrary::shipped();
            let mut pairs = Vec::new();
            for t in &a.truth {
                let (target, law) = t
                    .split_once('=')
                    .ok_or_else(|| anyhow!("--truth '{t}' must be TARGET=LAW"))?;
                let law = laws.resolve(law, Some(target)).map_err(|e| anyhow!("--truth: {e}"))?;
                pairs.push((targets.get(target)?.clone(), law));
            }
            let projectile = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(penfit::nose::Flat), 0.0)?;
            let spec = SynthSpec {
                targets: pairs,
                projectile,
                speeds,
                depth_noise: noise,
                time_resolution: 0.1e-6,
                samples: a.samples,
                seed: a.seed,
            };
            let (data, truth) = generate(&spec)?;
            std::fs::create_dir_all(&a.out)?;
            let truth_path = a.out.join("truth.toml");
            if truth_path.exists() && !a.force {
                bail!("{} exists; pass --force to replace it", truth_path.display());
            }
            let written =
                write_dataset(&data, &a.out, "synthetic", format(&a.format)?, a.force).map_err(crate::write_error)?;
            let mut text = format!(
                "# Truth of the synthetic data set beside this file, written by `penfit data synth`.\n# Regenerate: penfit data synth --out {} --seed {} --noise {} --speeds {} --samples {} --force\n",
                a.out.display(),
                a.seed,
                a.noise,
                a.speeds,
                a.samples
            );
            text.push_str(&toml::to_string(&truth)?);
            penfit::io::atomic_write(&truth_path, text.as_bytes(), a.force).map_err(crate::write_error)?;
            for p in written.iter().chain([&truth_path]) {
                println!("wrote {}", p.display());
            }
            Ok(0)
        }
        Command::Import(a) => {
            let unit = |text: &str, q: Quantity, flag: &str| {
                lookup(text).filter(|u| u.quantity == q).ok_or_else(|| {
                    anyhow!(
                        "--{flag} '{text}' is not a unit of {q} ({})",
                        q.accepted_suffixes().join(", ")
                    )
                })
            };
            let opts = TwoColumnOptions {
                time_unit: unit(&a.t_unit, Quantity::Time, "t-unit")?,
                depth_unit: unit(&a.depth_unit, Quantity::Length, "depth-unit")?,
            };
            let history = match read_two_column(&a.file, &opts) {
                Ok(h) => h,
                Err(problems) => {
                    for p in &problems {
                        println!("{p}");
                    }
                    println!("{} error(s); nothing written", problems.len());
                    return Ok(1);
                }
            };
            let target = TargetLibrary::shipped().get(&a.target)?.clone();
            let diameter = parse_quantity(&a.diameter, Quantity::Length).map_err(|e| anyhow!("--diameter: {e}"))?;
            let mass = parse_quantity(&a.mass, Quantity::Mass).map_err(|e| anyhow!("--mass: {e}"))?;
            let nose = Nose::parse(&a.nose, diameter).map_err(|e| anyhow!("--nose: {e}"))?;
            let v0 = parse_quantity(&a.speed, Quantity::Velocity).map_err(|e| anyhow!("--speed: {e}"))?;
            let source = penfit::data::Source::parse(&a.source)
                .ok_or_else(|| anyhow!("--source '{}' is not sph, experiment or synthetic", a.source))?;
            penfit::io::check_file_stem("--shot-id", &a.shot_id).map_err(crate::write_error)?;
            let shot = penfit::data::Shot {
                id: a.shot_id.clone(),
                source,
                target,
                projectile: Projectile::new(mass, diameter, nose, a.friction)?,
                impact_velocity: v0,
                history: Some(history),
                final_depth: None,
                stop_time: None,
                depth_noise: None,
                file: a.file.display().to_string(),
            };
            std::fs::create_dir_all(&a.out)?;
            let data = Dataset {
                shots: vec![shot],
                files: vec![],
            };
            for p in
                write_dataset(&data, &a.out, &a.shot_id, format(&a.format)?, a.force).map_err(crate::write_error)?
            {
                println!("wrote {}", p.display());
            }
            Ok(0)
        }
    }
}

fn summary(d: &Dataset) {
    println!(
        "{:<24} {:<10} {:<14} {:>10} {:>8} {:>14}",
        "shot", "source", "target", "v0 (km/s)", "samples", "final depth (mm)"
    );
    for s in &d.shots {
        println!(
            "{:<24} {:<10} {:<14} {:>10.4} {:>8} {:>14}",
            s.id,
            s.source.label(),
            s.target.name(),
            s.impact_velocity / 1e3,
            s.history.as_ref().map_or(0, |h| h.len()),
            s.final_depth_seen().map_or("-".into(), |v| format!("{:.2}", v * 1e3))
        );
    }
    println!("{} shot(s) from {} file(s)", d.shots.len(), d.files.len());
}
