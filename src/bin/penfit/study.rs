//! `penfit study selection`: how often each law-choice rule picks the true form
//! of synthetic data, and how well the law it picks predicts.

use std::fmt::Write as _;

use anyhow::{bail, Result};
use penfit::fit::selection_study::{run_study, StudyConfig, StudyRow, TrueLaw};
use penfit::fit::DEFAULT_FORMS;

#[derive(clap::Subcommand)]
pub enum Command {
    /// The law-choice study: synthetic shots from constant, linear, bounded and
    /// quadratic laws with a known model error, scored per rule.
    Selection(SelectionArgs),
}

#[derive(clap::Args)]
pub struct SelectionArgs {
    /// Replicates per (law, number of shots).
    #[arg(long, default_value_t = 1000)]
    replicates: usize,
    /// Numbers of shots per replicate.
    #[arg(long, value_delimiter = ',', default_value = "5,9,20")]
    sizes: Vec<usize>,
    /// Model error: standard deviation of ln Lf about the law (dimensionless).
    #[arg(long, default_value_t = 0.05)]
    tau: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// JSON output.
    #[arg(long)]
    json: bool,
}

fn table(rows: &[StudyRow], config: &StudyConfig) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "law-choice study: {} replicates per cell, model error {} in ln Lf, 1% measurement error, seed {}",
        config.replicates, config.tau, config.seed
    );
    let _ = writeln!(
        out,
        "{:<10} {:>3} {:<13} {:>10} {:>10} {:>9} {:>10} {:>7}  picks",
        "true law", "n", "rule", "true form", "RMSE (%)", "cover95", "log score", "failed"
    );
    for r in rows {
        let picks: Vec<String> = r
            .picks
            .iter()
            .filter(|(_, k)| *k > 0)
            .map(|(f, k)| format!("{f} {k}"))
            .collect();
        let pct = |x: f64| {
            if x.is_finite() {
                format!("{:.1}%", 100.0 * x)
            } else {
                "n/a".into()
            }
        };
        let _ = writeln!(
            out,
            "{:<10} {:>3} {:<13} {:>10} {:>10.2} {:>9} {:>10.3} {:>7}  {}",
            r.truth.label(),
            r.n,
            r.rule,
            pct(r.true_form_rate),
            r.rmse_percent,
            pct(r.coverage_95),
            r.log_score,
            r.failed,
            picks.join(", ")
        );
    }
    out
}

pub fn run(command: Command) -> Result<()> {
    let Command::Selection(args) = command;
    if args.replicates == 0 {
        bail!("--replicates must be at least 1");
    }
    if let Some(&n) = args.sizes.iter().find(|&&n| n < 3) {
        bail!("--sizes: {n} shots is too few; each size must be at least 3 shots");
    }
    if !(args.tau.is_finite() && args.tau > 0.0 && args.tau < 1.0) {
        bail!(
            "--tau {} is not a model error in ln Lf between 0 and 1 (exclusive)",
            args.tau
        );
    }
    let threads = match args.threads {
        Some(0) => bail!("--threads must be at least 1"),
        Some(t) => t,
        None => penfit::threads::available(),
    };
    let config = StudyConfig {
        truths: TrueLaw::ALL.to_vec(),
        sizes: args.sizes,
        replicates: args.replicates,
        tau: args.tau,
        forms: DEFAULT_FORMS.to_vec(),
        seed: args.seed,
        threads,
    };
    let rows = run_study(&config);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", table(&rows, &config));
    }
    Ok(())
}
