//! `penfit fit shots`, `penfit fit law` and `penfit refit`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::b0::LawLibrary;
use penfit::data::{load, Dataset, LoadOptions};
use penfit::fit::artifact::Artifact;
use penfit::fit::{check_against, fit_shot, refit, FitData, LawForm, Refit, ShotFitOptions, DEFAULT_FORMS};
use penfit::{A0Law, TargetLibrary};

#[derive(clap::Args, Clone)]
pub struct Common {
    /// Shots and history tables (CSV or Parquet).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Fit A0 together with b0 (needs histories that reach the slow part).
    #[arg(long)]
    fit_a0: bool,
    /// What to fit: auto (history if any), history (depth and velocity), depth, velocity or final.
    #[arg(long, default_value = "auto")]
    data: String,
    /// A0 law: bishop, tate or a number.
    #[arg(long, default_value = "bishop")]
    a0: String,
    /// Confidence level of the intervals.
    #[arg(long, default_value_t = 0.95)]
    level: f64,
    /// Extra target presets (CSV).
    #[arg(long)]
    targets: Option<PathBuf>,
}

#[derive(clap::Subcommand)]
pub enum Command {
    /// b0 (and A0) for each shot, with standard errors and intervals.
    Shots(Common),
    /// b0(v0) across shots: every form compared; the chosen one saved under fits/.
    Law(LawArgs),
}

#[derive(clap::Args)]
pub struct LawArgs {
    #[command(flatten)]
    common: Common,
    /// Target whose shots to fit (needed when the data hold several).
    #[arg(long)]
    target: Option<String>,
    /// Forms to compare, e.g. constant,linear,quartic,bounded (default: all).
    #[arg(long, value_delimiter = ',')]
    forms: Option<Vec<String>>,
    /// Save this form instead of the recommended one.
    #[arg(long)]
    save: Option<String>,
    /// Artifact name (fits/NAME.toml); default <target>-b0.
    #[arg(long)]
    name: Option<String>,
    /// Folder of the artifacts.
    #[arg(long, default_value = "fits")]
    fits: PathBuf,
    /// Replace an existing artifact.
    #[arg(long)]
    force: bool,
    /// Do not write an artifact.
    #[arg(long)]
    dry_run: bool,
}

#[derive(clap::Args)]
pub struct RefitArgs {
    #[command(flatten)]
    law: LawArgs,
    /// Folder of the short report.
    #[arg(long, default_value = "reports")]
    reports: PathBuf,
}

fn options(c: &Common) -> Result<ShotFitOptions> {
    let data = match c.data.as_str() {
        "auto" => FitData::Auto,
        "history" => FitData::History,
        "depth" => FitData::Depth,
        "velocity" => FitData::Velocity,
        "final" => FitData::Final,
        other => bail!("--data '{other}' is not auto, history, depth, velocity or final"),
    };
    if !(c.level > 0.0 && c.level < 1.0) {
        bail!("--level {} must be between 0 and 1", c.level);
    }
    Ok(ShotFitOptions {
        a0: A0Law::parse(&c.a0).map_err(|e| anyhow!("--a0: {e}"))?,
        fit_a0: c.fit_a0,
        level: c.level,
        data,
        profile: true,
    })
}

fn read(c: &Common) -> Result<Dataset> {
    let mut o = LoadOptions::default();
    if let Some(p) = &c.targets {
        o.targets.extend(TargetLibrary::from_file(p)?);
    }
    match load(&c.files, &o) {
        Ok((d, warnings)) => {
            for w in warnings {
                eprintln!("{w}");
            }
            Ok(d)
        }
        Err(problems) => {
            for p in &problems {
                eprintln!("{p}");
            }
            bail!(
                "the data have {} problem(s); see above (penfit data check lists them all)",
                problems.len()
            )
        }
    }
}

fn shot_table(out: &mut String, fits: &[penfit::fit::ShotFit], level: f64) {
    let pct = level * 100.0;
    let _ = writeln!(
        out,
        "{:<26} {:>9} {:>9} {:>9} {:>21} {:>12} {:>5} {:>12} {:>8}  data",
        "shot",
        "v0 (km/s)",
        "b0",
        "se",
        format!("{pct:.0}% interval"),
        "A0",
        "n",
        "rms",
        "cond",
    );
    for f in fits {
        let (lo, hi) = f.b0.best_interval();
        let a0 = f.a0.map_or("-".into(), |a| format!("{:.3}+-{:.3}", a.value, a.se));
        let rms = match f.residual_quantity {
            penfit::units::Quantity::Velocity => format!("{:.3} m/s", f.residual_rms),
            _ => format!("{:.4} mm", f.residual_rms * 1e3),
        };
        let _ = writeln!(
            out,
            "{:<26} {:>9.4} {:>9.5} {:>9.5} {:>21} {:>12} {:>5} {:>12} {:>8.1e}  {}{}",
            f.shot_id,
            f.v0 / 1e3,
            f.b0.value,
            f.b0.se,
            format!("[{lo:.4}, {hi:.4}]"),
            a0,
            f.n,
            rms,
            f.condition,
            f.data,
            if f.b0.profile.is_some() { " (profile)" } else { "" }
        );
        for w in &f.warnings {
            let _ = writeln!(out, "    note: {w}");
        }
    }
}

fn law_table(out: &mut String, r: &Refit) {
    let _ = writeln!(
        out,
        "{:<10} {:>3} {:>10} {:>10} {:>10} {:>10}  parameters",
        "form", "p", "AIC", "AICc", "BIC", "LOO-CV"
    );
    for (i, s) in r.comparison.scores.iter().enumerate() {
        let mark = if Some(i) == r.comparison.recommended { "*" } else { " " };
        match &s.fit {
            Ok(f) => {
                let params = f
                    .names
                    .iter()
                    .zip(&f.parameters)
                    .zip(&f.intervals)
                    .map(|((n, v), (lo, hi))| format!("{n} = {v:.5} [{lo:.5}, {hi:.5}]"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let _ = writeln!(
                    out,
                    "{mark}{:<9} {:>3} {:>10.2} {:>10.2} {:>10.2} {:>10.3}  {params}",
                    s.form.label(),
                    f.p(),
                    f.aic(),
                    f.aicc(),
                    f.bic(),
                    f.loo
                );
            }
            Err(e) => {
                let _ = writeln!(
                    out,
                    "{mark}{:<9} {:>3} not fitted: {e}",
                    s.form.label(),
                    s.form.parameters()
                );
            }
        }
    }
    let _ = writeln!(out, "recommended: {}", r.comparison.reason);
}

fn forms(args: &LawArgs) -> Result<Vec<LawForm>> {
    match &args.forms {
        None => Ok(DEFAULT_FORMS.to_vec()),
        Some(list) => list
            .iter()
            .map(|f| LawForm::parse(f).map_err(anyhow::Error::msg))
            .collect(),
    }
}

/// Runs the chain, prints it, saves the artifact; returns the report text.
fn law(args: &LawArgs, data: &Dataset) -> Result<(Refit, String, Option<PathBuf>)> {
    let opts = options(&args.common)?;
    let r = refit(data, args.target.as_deref(), &opts, &forms(args)?).map_err(anyhow::Error::msg)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "target {}: {} shot(s) fitted, {} could not be",
        r.target.name(),
        r.shots.len(),
        r.failures.len()
    );
    shot_table(&mut out, &r.shots, opts.level);
    for (id, why) in &r.failures {
        let _ = writeln!(out, "not fitted: {id}: {why}");
    }
    let _ = writeln!(out);
    law_table(&mut out, &r);
    let chosen = match &args.save {
        Some(f) => {
            let form = LawForm::parse(f).map_err(anyhow::Error::msg)?;
            r.comparison
                .scores
                .iter()
                .find(|s| s.form == form)
                .and_then(|s| s.fit.as_ref().ok())
                .ok_or_else(|| anyhow!("--save {f}: that form was not fitted"))?
        }
        None => r
            .comparison
            .best()
            .ok_or_else(|| anyhow!("no law form could be fitted: {}", r.comparison.reason))?,
    };
    // Where the target's published laws fall relative to the fitted band.
    let published: Vec<_> = LawLibrary::shipped()
        .iter()
        .filter(|l| l.target.as_deref() == Some(r.target.name()))
        .cloned()
        .collect();
    let mut speeds: Vec<f64> = r.points.iter().map(|p| p.v0).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    for law in &published {
        let checks = check_against(chosen, &law.law, &speeds);
        let inside = checks.iter().filter(|c| c.inside()).count();
        let _ = writeln!(
            out,
            "\n{} ({}) against the fitted {} band ({:.0}%): inside at {inside} of {} speeds",
            law.name,
            law.source,
            chosen.form.label(),
            chosen.level * 100.0,
            checks.len()
        );
        for c in &checks {
            let _ = writeln!(
                out,
                "  v0 {:.3} km/s: published {:.4}, fitted {:.4} [{:.4}, {:.4}] {}",
                c.v0 / 1e3,
                c.law_b0,
                c.fitted,
                c.band.0,
                c.band.1,
                if c.inside() {
                    "inside"
                } else if c.law_b0 > c.band.1 {
                    "above"
                } else {
                    "below"
                }
            );
        }
    }
    let saved = if args.dry_run {
        None
    } else {
        let name = args.name.clone().unwrap_or_else(|| format!("{}-b0", r.target.name()));
        let artifact = Artifact::new(
            &name,
            chosen,
            &r.comparison,
            &r.points,
            &r.target,
            &args.common.a0,
            &data.files,
        );
        Some(artifact.save(&args.fits, args.force).map_err(anyhow::Error::msg)?)
    };
    Ok((r, out, saved))
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Shots(c) => {
            let data = read(&c)?;
            let opts = options(&c)?;
            let mut fits = Vec::new();
            let mut failed = Vec::new();
            for shot in &data.shots {
                match fit_shot(shot, &opts) {
                    Ok(f) => fits.push(f),
                    Err(e) => failed.push(format!("{}: {e}", shot.id)),
                }
            }
            let mut out = String::new();
            shot_table(&mut out, &fits, opts.level);
            print!("{out}");
            for f in &failed {
                eprintln!("not fitted: {f}");
            }
            if fits.is_empty() {
                bail!("no shot could be fitted");
            }
            Ok(())
        }
        Command::Law(args) => {
            let data = read(&args.common)?;
            let (_, out, saved) = law(&args, &data)?;
            print!("{out}");
            if let Some(p) = saved {
                println!("\nsaved {}", p.display());
            }
            Ok(())
        }
    }
}

pub fn run_refit(args: RefitArgs) -> Result<()> {
    let data = read(&args.law.common)?;
    let (r, out, saved) = law(&args.law, &data)?;
    print!("{out}");
    let mut report = format!(
        "# b0 refit for target {}\n\npenfit {}; data: {}\n\n```text\n{out}```\n",
        r.target.name(),
        env!("CARGO_PKG_VERSION"),
        data.files
            .iter()
            .map(|f| format!("{} (sha256 {})", f.path, &f.sha256[..12]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(p) = &saved {
        let _ = writeln!(report, "\nArtifact: `{}`", p.display());
        println!("\nsaved {}", p.display());
    }
    if !args.law.dry_run {
        std::fs::create_dir_all(&args.reports)?;
        let name = args
            .law
            .name
            .clone()
            .unwrap_or_else(|| format!("{}-b0", r.target.name()));
        let path = args.reports.join(format!("{name}-refit.md"));
        penfit::io::atomic_write(&path, report.as_bytes(), true).map_err(anyhow::Error::msg)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
