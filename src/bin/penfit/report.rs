//! `penfit report`: the whole chain, as HTML and Markdown, on the shipped
//! data or on the user's own files.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::fit::FitError;
use penfit::report::{build, build_for_data, to_html, to_markdown, Report, ReportConfig, ReportError, ReportOptions};

#[derive(clap::Args)]
#[command(
    after_help = "Without FILES, the report on the shipped data (--data). With FILES (shots and history tables, \
CSV or Parquet), the same report on them: per-shot b0, the law forms calibrated on final depths, \
confidence and prediction bands on Lf, depth-time fits, held-out coverage, speed against error and \
provenance, written to OUT/TARGET-report.html and .md. The config (TOML, units in the key names) \
names the band projectiles and speeds, the input scatter, the published laws to compare, the samples and the seed; see docs/cli.md."
)]
pub struct Args {
    /// Shot and history tables of your own (CSV or Parquet).
    files: Vec<PathBuf>,
    /// The target to report on (needed when the files hold several).
    #[arg(long)]
    target: Option<String>,
    /// Report config (TOML): band projectiles, speeds, input scatter,
    /// published laws to compare, samples, seed.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Extra target presets (CSV) that FILES may name.
    #[arg(long)]
    targets: Option<PathBuf>,
    /// Folder of the shipped data.
    #[arg(long, default_value = "data")]
    data: PathBuf,
    /// Output folder (penfit-report.html, penfit-report.md, plots/).
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Monte Carlo seed.
    #[arg(long, default_value_t = 20120322)]
    seed: u64,
    /// Monte Carlo samples per speed.
    #[arg(long, default_value_t = 16384)]
    samples: usize,
}

pub fn run(args: Args) -> Result<()> {
    if args.samples == 0 {
        anyhow::bail!("--samples: expected at least 1 Monte Carlo sample per speed");
    }
    let start = std::time::Instant::now();
    let (report, stem) = if args.files.is_empty() {
        if args.target.is_some() || args.targets.is_some() {
            bail!("--target and --targets are for a report on your own FILES; the shipped-data report takes neither");
        }
        let mut options = match &args.config {
            Some(p) => ReportOptions {
                data_dir: args.data.clone(),
                config: ReportConfig::from_file(p).map_err(|e| anyhow!("--config: {e}"))?,
            },
            None if !args.data.join("report.toml").is_file() => bail!(
                "--data: {} has no report.toml; expected the shipped data folder, whose report.toml configures the report (or pass --config FILE)",
                args.data.display()
            ),
            None => ReportOptions::shipped(args.data.clone()).map_err(|e| anyhow!("--data: {e}"))?,
        };
        with_flags(&mut options.config, &args);
        (build(&options).map_err(|e| anyhow!("{e}"))?.0, "penfit".to_string())
    } else {
        user_report(&args)?
    };
    // Everything is built before anything is written; each file is written atomically.
    let html = to_html(&report);
    let (md, plots) = to_markdown(&report);
    let plot_dir = args.out.join("plots");
    std::fs::create_dir_all(&plot_dir).map_err(|e| anyhow!("cannot create {}: {e}", plot_dir.display()))?;
    for (name, svg) in &plots {
        penfit::io::atomic_write(&plot_dir.join(name), svg.as_bytes(), true).map_err(crate::write_error)?;
    }
    let html_path = args.out.join(format!("{stem}-report.html"));
    let md_path = args.out.join(format!("{stem}-report.md"));
    penfit::io::atomic_write(&md_path, md.as_bytes(), true).map_err(crate::write_error)?;
    penfit::io::atomic_write(&html_path, html.as_bytes(), true).map_err(crate::write_error)?;
    for s in &report.sections {
        if s.heading.starts_with("b0 refitted") {
            if let Some(t) = s.text.get(1) {
                println!("{}: {t}", s.heading);
            }
        }
    }
    println!(
        "wrote {} and {} ({} plots) in {:.1} s",
        html_path.display(),
        md_path.display(),
        plots.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The config's samples and seed give way to the flags when those differ
/// from their defaults.
fn with_flags(config: &mut ReportConfig, args: &Args) {
    let defaults = ReportConfig::default();
    if args.samples != defaults.samples {
        config.samples = args.samples;
    }
    if args.seed != defaults.seed {
        config.seed = args.seed;
    }
}

/// The report on the user's FILES, and the stem of its file names (the
/// target).
fn user_report(args: &Args) -> Result<(Report, String)> {
    let mut config = match &args.config {
        Some(p) => ReportConfig::from_file(p).map_err(|e| anyhow!("--config: {e}"))?,
        None => ReportConfig::default(),
    };
    with_flags(&mut config, args);
    let mut load_options = penfit::data::LoadOptions::default();
    if let Some(p) = &args.targets {
        load_options
            .targets
            .extend(penfit::TargetLibrary::from_file(p).map_err(|e| anyhow!("--targets: {e}"))?);
    }
    let (report, _, target) =
        build_for_data(&args.files, args.target.as_deref(), &config, &load_options).map_err(|e| match e {
            ReportError::Fit(FitError::TargetAbsent { .. } | FitError::SeveralTargets { .. }) => {
                anyhow!("--target: {e}")
            }
            e => anyhow!("{e}"),
        })?;
    penfit::io::check_file_stem("the target's name", &target).map_err(crate::write_error)?;
    Ok((report, target))
}
