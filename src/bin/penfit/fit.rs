//! `penfit fit shots`, `penfit fit law` and `penfit refit`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::b0::LawLibrary;
use penfit::data::{load, Dataset, LoadOptions};
use penfit::fit::artifact::Artifact;
use penfit::fit::{
    calibrate, check_against, fit_shot, observations, refit, Calibration, DepthLawOptions, DepthObservation, FitData,
    LawForm, ModelErrorForm, Refit, SelectionRule, ShotFitOptions, DEFAULT_FORMS,
};
use penfit::{A0Law, TargetLibrary};

/// How the law is calibrated on final depths.
#[derive(clap::Args, Clone)]
pub struct DepthArgs {
    /// How the law form is chosen: loo-nose (each nose's shots predicted
    /// from the other noses'; leave-one-out with one nose), loo
    /// (leave-one-out predictive density), aicc, aicc-simpler or bic.
    /// Default: loo-nose; for `validate`, the rule that matches --by
    /// (loo-nose for --by nose, loo otherwise).
    #[arg(long)]
    rule: Option<String>,
    /// Where the model error enters: ln-depth (a share of Lf, the default) or ln-b0.
    #[arg(long, default_value = "ln-depth")]
    model_error: String,
    /// Give each source after the first (experiments first) an offset of ln b0.
    #[arg(long)]
    source_offsets: bool,
    /// Fit a factor on A0 (the strength term) together with the law.
    #[arg(long)]
    joint_a0: bool,
}

/// The calibration options and the selection rule the flags ask for.
pub fn depth_options(
    d: &DepthArgs,
    level: f64,
    default_rule: SelectionRule,
) -> Result<(DepthLawOptions, SelectionRule)> {
    let model_error = ModelErrorForm::parse(&d.model_error)
        .ok_or_else(|| anyhow!("--model-error '{}' is not ln-depth or ln-b0", d.model_error))?;
    let rule = match &d.rule {
        None => default_rule,
        Some(r) => SelectionRule::parse(r)
            .ok_or_else(|| anyhow!("--rule '{r}' is not loo-nose, loo, aicc, aicc-simpler or bic"))?,
    };
    Ok((
        DepthLawOptions {
            fit_a0: d.joint_a0,
            source_offsets: d.source_offsets,
            model_error,
            level,
        },
        rule,
    ))
}

/// The law forms named by --forms (all when None).
pub fn parse_forms(list: Option<&[String]>) -> Result<Vec<LawForm>> {
    match list {
        None => Ok(DEFAULT_FORMS.to_vec()),
        Some(list) => list
            .iter()
            .map(|f| LawForm::parse(f).map_err(|e| anyhow!("--forms: {e}")))
            .collect(),
    }
}

/// Shots left out of a calibration, each with the reason.
pub type Skipped = Vec<(String, String)>;

/// Each shot's final depth as the calibration sees it, for the shots on
/// `target` (all when None): measured, or implied by its history fit.
pub fn depth_observations(data: &Dataset, target: Option<&str>, a0: A0Law) -> Result<(Vec<DepthObservation>, Skipped)> {
    let shots: Vec<_> = data
        .shots
        .iter()
        .filter(|s| target.is_none_or(|t| s.target.name().eq_ignore_ascii_case(t)))
        .collect();
    if shots.is_empty() {
        bail!("--target: no shot in the data is on target '{}'", target.unwrap_or("?"));
    }
    let options = ShotFitOptions {
        a0,
        ..Default::default()
    };
    let fits: Vec<_> = shots
        .iter()
        .filter(|s| s.final_depth.is_none())
        .filter_map(|s| fit_shot(s, &options).ok())
        .collect();
    Ok(observations(&shots, &fits, a0))
}

/// An error with each shot's reason when no shot can enter a law on final
/// depths (each shot once).
pub fn require_observations<'a>(
    obs: &[DepthObservation],
    reasons: impl IntoIterator<Item = &'a (String, String)>,
) -> Result<()> {
    if !obs.is_empty() {
        return Ok(());
    }
    let mut seen: Vec<&str> = Vec::new();
    let mut why: Vec<(&str, &str)> = Vec::new();
    for (id, reason) in reasons {
        if !seen.contains(&id.as_str()) {
            seen.push(id);
            why.push((id, reason));
        }
    }
    // One reason for every shot is said once.
    if why.len() > 1 && why.iter().all(|(_, r)| *r == why[0].1) {
        bail!("no shot can enter the law: every shot ({}): {}", why.len(), why[0].1);
    }
    let why: Vec<String> = why.iter().map(|(id, r)| format!("{id}: {r}")).collect();
    bail!("no shot can enter the law: {}", why.join("; "))
}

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
    #[command(flatten)]
    depth: DepthArgs,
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
    read_files(&c.files, c.targets.as_deref())
}

/// Loads the tables, printing the loader's warnings; the problems are an error.
pub fn read_files(files: &[PathBuf], targets: Option<&std::path::Path>) -> Result<Dataset> {
    let mut o = LoadOptions::default();
    if let Some(p) = targets {
        o.targets.extend(TargetLibrary::from_file(p)?);
    }
    match load(files, &o) {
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

fn forms(args: &LawArgs) -> Result<Vec<LawForm>> {
    parse_forms(args.forms.as_deref())
}

fn calibration_table(out: &mut String, cal: &Calibration) {
    let _ = writeln!(
        out,
        "laws calibrated on final depths, model error in {} (chosen by {}):",
        cal.forms
            .iter()
            .find_map(|f| f.fit.as_ref().ok())
            .map_or("ln-depth", |f| f.error_form.label()),
        cal.rule.label()
    );
    let _ = writeln!(
        out,
        "{:<10} {:>3} {:>22} {:>9} {:>9} {:>9} {:>7}  parameters",
        "form", "p", "model error tau (95%)", "AICc", "BIC", "LOO elpd", "weight"
    );
    for (i, f) in cal.forms.iter().enumerate() {
        let mark = if Some(i) == cal.chosen { "*" } else { " " };
        match &f.fit {
            Ok(fit) => {
                let tau = fit.model_error.first().map_or("-".into(), |m| {
                    format!("{:.4} [{:.4}, {:.4}]", m.tau, m.interval.0, m.interval.1)
                });
                let params = fit
                    .law
                    .names
                    .iter()
                    .zip(&fit.law.parameters)
                    .zip(&fit.law.intervals)
                    .map(|((n, v), (lo, hi))| format!("{n} = {v:.5} [{lo:.5}, {hi:.5}]"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let _ = writeln!(
                    out,
                    "{mark}{:<9} {:>3} {:>22} {:>9.2} {:>9.2} {:>9.2} {:>6.0}%  {params}",
                    f.form.label(),
                    fit.law.p(),
                    tau,
                    fit.aicc(),
                    fit.bic(),
                    f.elpd_loo,
                    100.0 * cal.weights[i]
                );
            }
            Err(e) => {
                let _ = writeln!(
                    out,
                    "{mark}{:<9} {:>3} not fitted: {e}",
                    f.form.label(),
                    f.form.parameters()
                );
            }
        }
    }
    if let Some(best) = cal.best() {
        for m in best.model_error.iter().skip(1) {
            let _ = writeln!(
                out,
                "model error of the {} shots ({}): {:.4} [{:.4}, {:.4}]",
                m.source.label(),
                m.shots,
                m.tau,
                m.interval.0,
                m.interval.1
            );
        }
        for (src, c) in &best.offsets {
            let _ = writeln!(
                out,
                "{} b0 sits at {:.3}x the law's (ln offset {:+.4} +- {:.4})",
                src.label(),
                c.value.exp(),
                c.value,
                c.se
            );
        }
        if let Some(a) = best.a0_factor {
            let _ = writeln!(out, "A0 fitted: {:.4} +- {:.4} times the A0 law", a.value, a.se);
        }
        for w in &best.law.warnings {
            let _ = writeln!(out, "note: {w}");
        }
    }
    let _ = writeln!(out, "chosen: {}", cal.reason);
}

fn calibrated_artifact(
    name: &str,
    r: &Refit,
    cal: &Calibration,
    fit: &penfit::fit::DepthLawFit,
    a0: &str,
    data: &Dataset,
) -> Result<Artifact> {
    let law = A0Law::parse(a0).map_err(|e| anyhow!("--a0: {e}"))?;
    Artifact::calibrated(name, r, cal, fit, law, a0, &data.files).map_err(anyhow::Error::msg)
}

/// Runs the chain, prints it, saves the artifact; returns the report text.
fn law(args: &LawArgs, data: &Dataset) -> Result<(Refit, String, Option<PathBuf>)> {
    if let Some(name) = &args.name {
        penfit::io::check_file_stem("--name", name).map_err(crate::write_error)?;
    }
    let opts = options(&args.common)?;
    let forms = forms(args)?;
    let r = refit(data, args.target.as_deref(), &opts, &forms).map_err(|e| match e {
        penfit::fit::FitError::NoShots => anyhow::anyhow!("{e}"),
        e => anyhow::anyhow!("--target: {e}"),
    })?;
    let (depth_opts, rule) = depth_options(&args.depth, opts.level, SelectionRule::DEFAULT)?;
    let shots: Vec<_> = data
        .shots
        .iter()
        .filter(|s| s.target.name().eq_ignore_ascii_case(r.target.name()))
        .collect();
    let (obs, skipped) = observations(&shots, &r.shots, opts.a0);
    require_observations(&obs, r.failures.iter().chain(&skipped))?;
    let cal = calibrate(&obs, &forms, &depth_opts, rule);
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
    for (id, why) in &skipped {
        let _ = writeln!(out, "not in the law: {id}: {why}");
    }
    let _ = writeln!(out);
    calibration_table(&mut out, &cal);
    let chosen = match &args.save {
        Some(f) => {
            let form = LawForm::parse(f).map_err(anyhow::Error::msg)?;
            cal.get(form)
                .ok_or_else(|| anyhow!("--save {f}: that form was not fitted"))?
        }
        None => cal
            .best()
            .ok_or_else(|| anyhow!("no law form could be fitted: {}", cal.reason))?,
    };
    // Where the target's published laws fall relative to the fitted band.
    let published: Vec<_> = LawLibrary::shipped()
        .iter()
        .filter(|l| l.target.as_deref() == Some(r.target.name()))
        .cloned()
        .collect();
    let mut speeds: Vec<f64> = obs.iter().map(|p| p.v0).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    for law in &published {
        let checks = check_against(&chosen.law, &law.law, &speeds);
        let inside = checks.iter().filter(|c| c.inside()).count();
        let _ = writeln!(
            out,
            "\n{} ({}) against the fitted {} confidence band of b0 ({:.0}%): inside at {inside} of {} speeds",
            law.name,
            law.source,
            chosen.law.form.label(),
            chosen.law.level * 100.0,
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
        let artifact = calibrated_artifact(&name, &r, &cal, chosen, &args.common.a0, data)?;
        Some(artifact.save(&args.fits, args.force).map_err(crate::write_error)?)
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
    // Every output place is checked before anything is fitted or saved.
    if !args.law.dry_run && std::fs::metadata(&args.reports).is_ok_and(|m| !m.is_dir()) {
        bail!(
            "--reports {}: exists and is not a folder; give a folder for the refit report",
            args.reports.display()
        );
    }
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
        penfit::io::atomic_write(&path, report.as_bytes(), true).map_err(crate::write_error)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
