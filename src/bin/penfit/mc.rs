//! `penfit mc`: Monte Carlo bands of Lf and tf, with Sobol indices on request.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use penfit::b0::LawLibrary;
use penfit::fit::artifact::{artifact_path, Artifact};
use penfit::mc::{propagate, sobol_depth, BandKind, Dist, LawDraw, McInputs, McOptions, McResult, ModelErrorDraw};
use penfit::nose::Nose;
use penfit::scene_spec::parse_speeds;
use penfit::units::{parse_quantity, Quantity};
use penfit::{A0Law, TargetLibrary};
use serde_json::json;

#[derive(clap::Args)]
#[command(
    after_help = "Each input is a value or a distribution, with units: --mass 'normal(3.6g, 0.02g)', \
--yield-stress 'lognormal(0.4GPa, 0.05)', --friction 'uniform(0.1, 0.15)', 'truncnormal(m, sd, lo, hi)', \
'triangular(lo, mode, hi)'. --v0 is the scatter about each grid speed, e.g. 'normal(0m/s, 10m/s)'."
)]
pub struct Args {
    /// Target preset supplying the fixed target properties.
    #[arg(long)]
    target: String,
    /// Grid of impact speeds, e.g. 0.5:2.5:0.25km/s.
    #[arg(long)]
    speeds: String,
    /// Scatter of v0 about each grid speed.
    #[arg(long, default_value = "0m/s")]
    v0: String,
    /// Projectile mass.
    #[arg(long)]
    mass: String,
    /// Shank diameter.
    #[arg(long)]
    diameter: String,
    /// Nose (as for predict).
    #[arg(long, default_value = "flat")]
    nose: String,
    /// Friction.
    #[arg(long, default_value = "0")]
    friction: String,
    /// Target density (default: the preset's).
    #[arg(long)]
    density: Option<String>,
    /// Young's modulus (default: the preset's).
    #[arg(long)]
    youngs_modulus: Option<String>,
    /// Poisson's ratio (default: the preset's).
    #[arg(long)]
    poisson_ratio: Option<String>,
    /// Yield stress (default: the preset's).
    #[arg(long)]
    yield_stress: Option<String>,
    /// Band: prediction (the next shot: coefficients, input scatter and the
    /// fit's model error) or confidence (the mean law: coefficients only).
    #[arg(long, default_value = "prediction")]
    band: String,
    /// b0 law: a name, a number, or a saved fit (fit:NAME or a .toml path) whose
    /// coefficients are drawn from its covariance.
    #[arg(long)]
    b0: String,
    /// A0 law: bishop, tate or a number (default: the saved fit's, else bishop).
    #[arg(long)]
    a0: Option<String>,
    /// Samples per grid speed.
    #[arg(long, default_value_t = 20_000)]
    samples: usize,
    /// Seed.
    #[arg(long, default_value_t = 20120322)]
    seed: u64,
    /// Threads (the numbers do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    /// Band percentiles.
    #[arg(long, value_delimiter = ',', default_value = "2.5,50,97.5")]
    percentiles: Vec<f64>,
    /// Keep sampling until every Lf band edge is known to this, e.g. 0.01mm.
    #[arg(long)]
    precision: Option<String>,
    /// Also compute Sobol indices of Lf with this many base samples.
    #[arg(long)]
    sobol: Option<usize>,
    /// Folder of saved fits for fit:NAME.
    #[arg(long, default_value = "fits")]
    fits: PathBuf,
    /// JSON output.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn dist(flag: &str, text: &str, q: Quantity) -> Result<Dist> {
    Dist::parse(text, q).map_err(|e| anyhow!("--{flag}: {e}"))
}

pub fn build(args: &Args) -> Result<(McInputs, McOptions)> {
    let target = TargetLibrary::shipped().get(&args.target)?.clone();
    let or = |flag: &str, v: &Option<String>, q: Quantity, default: f64| match v {
        Some(t) => dist(flag, t, q),
        None => Ok(Dist::Fixed(default)),
    };
    let diameter = dist("diameter", &args.diameter, Quantity::Length)?;
    let law = match artifact_path(&args.b0, &args.fits) {
        Some(p) => LawDraw::Artifact(Box::new(Artifact::load(&p)?)),
        None => LawDraw::Fixed(
            LawLibrary::shipped()
                .resolve(&args.b0, Some(target.name()))
                .map_err(|e| anyhow::anyhow!("--b0: {e}"))?,
        ),
    };
    let inputs = McInputs {
        speeds: parse_speeds(&args.speeds).map_err(|e| anyhow!("--speeds: {e}"))?,
        v0_scatter: dist("v0", &args.v0, Quantity::Velocity)?,
        mass: dist("mass", &args.mass, Quantity::Mass)?,
        diameter,
        density: or("density", &args.density, Quantity::Density, target.density())?,
        youngs_modulus: or(
            "youngs-modulus",
            &args.youngs_modulus,
            Quantity::Pressure,
            target.youngs_modulus(),
        )?,
        poisson_ratio: or(
            "poisson-ratio",
            &args.poisson_ratio,
            Quantity::Dimensionless,
            target.poisson_ratio(),
        )?,
        yield_stress: or(
            "yield-stress",
            &args.yield_stress,
            Quantity::Pressure,
            target.yield_stress(),
        )?,
        friction: dist("friction", &args.friction, Quantity::Dimensionless)?,
        nose: Nose::parse(&args.nose, diameter.mean()).map_err(|e| anyhow!("--nose: {e}"))?,
        a0: match (&args.a0, &law) {
            (Some(text), _) => A0Law::parse(text).map_err(|e| anyhow!("--a0: {e}"))?,
            (None, LawDraw::Artifact(a)) => a.a0().map_err(anyhow::Error::msg)?,
            (None, _) => A0Law::Bishop,
        },
        law,
        model_error: ModelErrorDraw::None,
    };
    let band =
        BandKind::parse(&args.band).ok_or_else(|| anyhow!("--band '{}' is not prediction or confidence", args.band))?;
    let inputs = inputs.for_band(band).map_err(|e| anyhow!("--b0 {}: {e}", args.b0))?;
    let mut options = McOptions::default()
        .with_samples(args.samples)
        .map_err(|e| anyhow!("--samples: {e}"))?
        .with_seed(args.seed)
        .with_percentiles(args.percentiles.clone())
        .map_err(|e| anyhow!("--percentiles: {e}"))?;
    if let Some(t) = args.threads {
        if t == 0 {
            bail!("--threads must be at least 1");
        }
        options = options.with_threads(t);
    }
    if let Some(p) = &args.precision {
        let v = parse_quantity(p, Quantity::Length).map_err(|e| anyhow!("--precision: {e}"))?;
        if !(v.is_finite() && v > 0.0) {
            bail!("--precision '{p}' must be a positive length, e.g. 0.01mm");
        }
        options = options
            .with_precision(v, 5_000_000)
            .map_err(|e| anyhow!("--precision: {e}"))?;
    }
    if let Some(n) = args.sobol {
        penfit::mc::sobol_memory(n).map_err(|e| anyhow!("--sobol: {e}"))?;
    }
    Ok((inputs, options))
}

fn mm(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x * 1e3)
    } else {
        serde_json::Value::Null
    }
}

pub fn print(r: &McResult, json_out: bool) {
    if json_out {
        let bands: Vec<_> = r
            .bands
            .iter()
            .map(|b| {
                json!({
                    "v0_m_s": b.v0,
                    "depth_mm": b.depth.iter().map(|e| json!({"percentile": e.percentile, "value": mm(e.value), "mc_se": mm(e.mc_se)})).collect::<Vec<_>>(),
                    "stop_time_us": b.time.iter().map(|e| json!({"percentile": e.percentile, "value": mm(e.value * 1e3), "mc_se": mm(e.mc_se * 1e3)})).collect::<Vec<_>>(),
                    "depth_mean_mm": mm(b.depth_mean), "depth_sd_mm": mm(b.depth_sd),
                    "depth_nominal_mm": mm(b.depth_nominal), "delta_method_sd_mm": mm(b.delta_sd), "delta_method_agrees": b.delta_agrees,
                    "samples": b.samples, "invalid_draws": b.invalid, "never_stop": b.never_stop,
                })
            })
            .collect();
        let out = json!({"penfit_version": env!("CARGO_PKG_VERSION"), "seed": r.seed, "samples": r.samples, "bands": bands, "notes": r.notes});
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
        return;
    }
    println!("Monte Carlo: {} samples per speed, seed {}", r.samples, r.seed);
    let head: Vec<String> = r.bands[0]
        .depth
        .iter()
        .map(|e| format!("Lf p{} (mm)", e.percentile))
        .collect();
    println!(
        "{:>9}  {}  {:>9} {:>8} {:>9} {:>6}  {:>10}",
        "v0 (km/s)",
        head.iter().map(|h| format!("{h:>18}")).collect::<String>(),
        "mean",
        "sd",
        "delta sd",
        "agree",
        "tf p50 (us)"
    );
    for b in &r.bands {
        let cells: String = b
            .depth
            .iter()
            .map(|e| format!("{:>18}", format!("{:.3} +- {:.3}", e.value * 1e3, e.mc_se * 1e3)))
            .collect();
        let tf50 = b
            .time
            .iter()
            .find(|e| e.percentile == 50.0)
            .map_or("-".into(), |e| format!("{:.2}", e.value * 1e6));
        println!(
            "{:>9.3}  {cells}  {:>9.3} {:>8.3} {:>9.3} {:>6}  {:>10}",
            b.v0 / 1e3,
            b.depth_mean * 1e3,
            b.depth_sd * 1e3,
            b.delta_sd * 1e3,
            if b.delta_agrees { "yes" } else { "NO" },
            tf50
        );
    }
    for n in &r.notes {
        println!("note: {n}");
    }
}

pub fn run(args: Args) -> Result<()> {
    if args.samples == 0 {
        bail!(
            "--samples: expected at least 1 sample per speed (the count is rounded up to a multiple of {})",
            penfit::mc::CHUNK
        );
    }
    if let Some(p) = args.percentiles.iter().find(|p| !(**p > 0.0 && **p < 100.0)) {
        bail!("--percentiles: {p} is not a percentile strictly between 0 and 100");
    }
    if let Some(n) = args.sobol {
        if n < 2 {
            bail!("--sobol: expected at least 2 base samples (a few thousand for two digits), got {n}");
        }
        penfit::mc::sobol_memory(n).map_err(|e| anyhow!("--sobol: {e}"))?;
    }
    let (inputs, options) = build(&args)?;
    let bar = crate::progress::progress_bar("Monte Carlo", args.quiet || args.json);
    let bar = move |done: usize, total: usize| bar(done as f64, total as f64);
    let r = propagate(&inputs, &options, &bar).map_err(anyhow::Error::msg)?;
    print(&r, args.json);
    if let Some(n) = args.sobol {
        println!(
            "\nSobol indices of Lf ({n} base samples, seed {}): first-order / total, +- MC error",
            args.seed
        );
        for &v in &inputs.speeds {
            let idx = sobol_depth(&inputs, v, n, args.seed).map_err(anyhow::Error::msg)?;
            let cells: Vec<String> = idx
                .iter()
                .filter(|(_, s)| s.total != 0.0 || s.first != 0.0)
                .map(|(name, s)| {
                    format!(
                        "{name} {:.3}+-{:.3}/{:.3}+-{:.3}",
                        s.first, s.first_se, s.total, s.total_se
                    )
                })
                .collect();
            println!(
                "  v0 {:.3} km/s: {}",
                v / 1e3,
                if cells.is_empty() {
                    "no random input".into()
                } else {
                    cells.join(", ")
                }
            );
        }
    }
    Ok(())
}
