//! `penfit predict`: a scene from flags and/or a scene file, printed as a table or JSON.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use penfit::b0::{B0AtShot, LawLibrary};
use penfit::scene_spec::{parse_speeds, SceneError, ScenePart, SceneSpec};
use penfit::units::{parse_quantity, Quantity};
use penfit::{Prediction, PreparedScene, Stop, TargetLibrary};
use serde_json::json;

#[derive(clap::Args)]
#[command(
    after_help = "Values carry their units: --mass 3.6g --diameter 6.4mm --speed 1.2km/s \
--speeds 0.5:2.5:0.25km/s. A scene file (TOML) holds the same, with units in the key names \
(mass_g, diameter_mm, velocities_km_s); flags override it. See data/scenes/ for examples."
)]
pub struct Args {
    /// Scene file (TOML); flags override its values.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Target preset name (data/targets.csv or --targets).
    #[arg(long)]
    target: Option<String>,
    /// Extra target presets (CSV with units in the column names).
    #[arg(long)]
    targets: Option<PathBuf>,
    /// Extra b0 laws (TOML).
    #[arg(long)]
    laws: Option<PathBuf>,
    /// Target density, e.g. 2710kg/m3.
    #[arg(long)]
    density: Option<String>,
    /// Young's modulus, e.g. 68.9GPa.
    #[arg(long)]
    youngs_modulus: Option<String>,
    /// Poisson's ratio.
    #[arg(long)]
    poisson_ratio: Option<f64>,
    /// Yield stress, e.g. 0.4GPa.
    #[arg(long)]
    yield_stress: Option<String>,
    /// Projectile mass, e.g. 3.6g.
    #[arg(long)]
    mass: Option<String>,
    /// Shank diameter, e.g. 6.4mm.
    #[arg(long)]
    diameter: Option<String>,
    /// Nose: flat, hemisphere, cone:18.352deg, ogive:3, ogive-radius:21.3mm, profile:FILE.csv.
    #[arg(long)]
    nose: Option<String>,
    /// Join a profile's points with a smooth spline instead of straight facets.
    #[arg(long)]
    spline: bool,
    /// Nose friction coefficient mu.
    #[arg(long)]
    friction: Option<f64>,
    /// Impact speed(s): 1km/s, 0.5,1,1.5km/s or 0.5:2.5:0.25km/s.
    #[arg(long, alias = "speed")]
    speeds: Option<String>,
    /// b0 law: a name (quartic, linear, forrestal1988, masri-durban, ...) or a number.
    #[arg(long)]
    b0: Option<String>,
    /// A0 law: bishop, tate or a number.
    #[arg(long)]
    a0: Option<String>,
    /// Solver: auto, closed-form, quadrature or ode.
    #[arg(long)]
    solver: Option<String>,
    /// Relative tolerance of the quadrature and ODE solvers.
    #[arg(long)]
    rel_tol: Option<f64>,
    /// Write t, depth, velocity and deceleration as CSV (long format, one shot per speed).
    #[arg(long)]
    history: Option<PathBuf>,
    /// Samples per history.
    #[arg(long, default_value_t = 1000)]
    samples: usize,
    /// End time of a history (needed when the projectile never stops), e.g. 100us.
    #[arg(long)]
    t_end: Option<String>,
    /// Replace an existing history file.
    #[arg(long)]
    force: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// The value of `--flag` in SI, checked in the unit it was given in: every
/// quantity here is positive, and a yield stress may be zero.
fn quantity(flag: &str, text: &Option<String>, q: Quantity) -> Result<Option<f64>> {
    let Some(t) = text.as_deref() else {
        return Ok(None);
    };
    let v = parse_quantity(t, q).map_err(|e| anyhow::anyhow!("--{flag}: {e}"))?;
    let zero_ok = flag == "yield-stress";
    if !v.is_finite() || v < 0.0 || (v == 0.0 && !zero_ok) {
        let want = if zero_ok { "zero or positive" } else { "positive" };
        anyhow::bail!("--{flag}: expected a finite, {want} {q}, got {}", t.trim());
    }
    Ok(Some(v))
}

pub fn run(args: Args) -> Result<()> {
    if let Some(path) = &args.history {
        penfit::io::check_output(path, args.force).map_err(crate::write_error)?;
    }
    let (scene, saved_fit) = scene_of(&args)?;
    let t_end = quantity("t-end", &args.t_end, Quantity::Time)?;
    let predictions = scene.predict_all()?;

    // Histories are computed in full before anything is written.
    let history_csv = match &args.history {
        Some(_) => Some(history_csv(&scene, args.samples, t_end)?),
        None => None,
    };

    let s = scene.scene();
    let bands = match &saved_fit {
        Some(path) => Some(fit_bands(s, path)?),
        None => None,
    };
    if args.json {
        print_json(&scene, &predictions, bands.as_ref())?;
    } else {
        print_table(&scene, &predictions, bands.as_ref())?;
    }
    let warnings = penfit::warning::summarise(predictions.iter().flat_map(|p| &p.warnings), predictions.len());
    for line in warnings {
        eprintln!("warning: {line}");
    }
    if let (Some(path), Some(csv)) = (&args.history, history_csv) {
        penfit::io::atomic_write(path, csv.as_bytes(), args.force).map_err(crate::write_error)?;
        let solver = scene
            .scene()
            .speeds
            .first()
            .map(|&v| scene.motion(v).and_then(|(m, _, _)| m.history_solver(s.solver)));
        let solver = solver.and_then(Result::ok).map_or("-", |x| x.label());
        eprintln!(
            "wrote {} ({} samples per speed, {solver} solver)",
            path.display(),
            args.samples
        );
    }
    Ok(())
}

/// The scene the flags and the scene file describe, and the saved fit its
/// b0 names, if any.
fn scene_of(args: &Args) -> Result<(PreparedScene, Option<PathBuf>)> {
    let mut targets = TargetLibrary::shipped();
    if let Some(p) = &args.targets {
        targets.extend(TargetLibrary::from_file(p)?);
    }
    let mut laws = LawLibrary::shipped();
    if let Some(p) = &args.laws {
        let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        for law in LawLibrary::parse(&text, &p.display().to_string())?.iter() {
            laws.push(law.clone());
        }
    }
    let mut spec = match &args.scene {
        Some(p) => SceneSpec::from_file(p)?,
        None => SceneSpec::default(),
    };
    let flags = SceneSpec {
        target: args.target.clone(),
        density: quantity("density", &args.density, Quantity::Density)?,
        youngs_modulus: quantity("youngs-modulus", &args.youngs_modulus, Quantity::Pressure)?,
        poisson_ratio: args.poisson_ratio,
        yield_stress: quantity("yield-stress", &args.yield_stress, Quantity::Pressure)?,
        mass: quantity("mass", &args.mass, Quantity::Mass)?,
        diameter: quantity("diameter", &args.diameter, Quantity::Length)?,
        nose: args.nose.clone(),
        profile: None,
        interpolation: args.spline.then_some(penfit::nose::Interpolation::Spline),
        friction: args.friction,
        speeds: args
            .speeds
            .as_deref()
            .map(parse_speeds)
            .transpose()
            .map_err(|e| anyhow::anyhow!("--speeds: {e}"))?,
        b0: args.b0.clone(),
        a0: args.a0.clone(),
        solver: args.solver.clone(),
        rel_tol: args.rel_tol,
        origins: Default::default(),
    };
    let mut flags = flags;
    flags.mark_origins(|field| match field {
        "speeds" => "--speeds".to_string(),
        "interpolation" => "--spline".to_string(),
        f => format!("--{}", f.replace('_', "-")),
    });
    spec.override_with(flags);
    let saved_fit = spec
        .b0
        .as_deref()
        .and_then(|name| penfit::fit::artifact::artifact_path(name, std::path::Path::new("fits")));
    let scene = PreparedScene::new(spec.build(&targets, &laws).map_err(with_flag_hint)?)?;
    Ok((scene, saved_fit))
}

/// A scene error for a part no file or flag gave, with the flags that give it.
fn with_flag_hint(e: SceneError) -> anyhow::Error {
    let flags = match e.missing {
        Some(ScenePart::Target) => "--target aluminium-1",
        Some(ScenePart::Mass) => "--mass 3.6g",
        Some(ScenePart::Diameter) => "--diameter 6.4mm",
        Some(ScenePart::Speed) => "--speed 1km/s or --speeds 0.5:2.5:0.25km/s",
        Some(ScenePart::B0) => "--b0 quartic, --b0 1.041 or --b0 masri-durban",
        _ => return e.into(),
    };
    anyhow::anyhow!("{e}; pass {flags}")
}

/// The predictions as one JSON document on stdout.
fn print_json(scene: &PreparedScene, predictions: &[Prediction], bands: Option<&FitBands>) -> Result<()> {
    let (s, f) = (scene.scene(), scene.factors());
    let rows: Vec<_> = predictions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let band = |k: usize| {
                bands
                    .as_ref()
                    .map(|b| json!([b.edges[i][k].0 * 1e3, b.edges[i][k].1 * 1e3]))
            };
            json!({
                "confidence_95_mm": band(0),
                "prediction_95_mm": band(1),
                "v0_m_s": p.v0,
                "b0": b0_json(&p.b0),
                "depth_mm": p.result.stop.depth().map(|d| d * 1e3),
                "stop_time_us": p.result.stop.time().map(|t| t * 1e6),
                "stops": p.result.stop != Stop::Never,
                "solver": p.result.solver.label(),
                "rel_error_estimate": p.result.rel_error,
                "evaluations": p.result.evaluations,
                "warnings": p.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
            })
        })
        .collect();
    let out = json!({
        "penfit_version": env!("CARGO_PKG_VERSION"),
        "target": {
            "name": s.target.name(), "density_kg_m3": s.target.density(),
            "youngs_modulus_gpa": s.target.youngs_modulus() / 1e9, "poisson_ratio": s.target.poisson_ratio(),
            "yield_stress_gpa": s.target.yield_stress() / 1e9, "wave_speed_m_s": s.target.wave_speed(),
        },
        "projectile": {
            "mass_g": s.projectile.mass() * 1e3, "diameter_mm": s.projectile.diameter() * 1e3,
            "nose": s.projectile.nose().describe(), "friction": s.projectile.friction(),
            "ka": f.ka, "kb": f.kb, "nose_factor_method": f.method.label(),
        },
        "a0_law": s.a0.label(), "a0": scene.a0(),
        "b0_law": s.b0.name, "b0_form": s.b0.law.form(),
        "bands": bands.map(|b| b.note.clone()),
        "predictions": rows,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// The predictions as a table on stdout, with the scene above it.
fn print_table(scene: &PreparedScene, predictions: &[Prediction], bands: Option<&FitBands>) -> Result<()> {
    let (s, f) = (scene.scene(), scene.factors());
    println!(
        "target {} (rho {} kg/m3, E {} GPa, nu {}, Y0 {} GPa, c {:.0} m/s)",
        s.target.name(),
        s.target.density(),
        s.target.youngs_modulus() / 1e9,
        s.target.poisson_ratio(),
        s.target.yield_stress() / 1e9,
        s.target.wave_speed()
    );
    println!(
        "projectile {} g, D0 {} mm, {} nose, mu {} (kA {:.6}, kB {:.6}, {})",
        short(s.projectile.mass() * 1e3),
        short(s.projectile.diameter() * 1e3),
        s.projectile.nose().describe(),
        s.projectile.friction(),
        f.ka,
        f.kb,
        f.method.label()
    );
    let a0 = scene.a0().map_or("none (Y0 = 0)".into(), |a| format!("{a:.4}"));
    println!("A0 {} = {a0}; b0 law {} ({})", s.a0.label(), s.b0.name, s.b0.law.form());
    let band_head = if bands.is_some() {
        format!("  {:>20} {:>20}", "95% confidence (mm)", "95% prediction (mm)")
    } else {
        String::new()
    };
    println!(
        "{:>10} {:>10} {:>10} {:>10}  {:<12} {:>10}{band_head}",
        "v0 (km/s)", "b0", "Lf (mm)", "tf (us)", "solver", "rel. error"
    );
    // One write per row would be a system call per speed on a large grid.
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (i, p) in predictions.iter().enumerate() {
        let (lf, tf) = match p.result.stop {
            Stop::At { depth, time } => (format!("{:.2}", depth * 1e3), format!("{:.2}", time * 1e6)),
            Stop::Never => ("never stops".into(), "-".into()),
        };
        let b0 = match p.b0 {
            B0AtShot::Impact(b) => format!("{b:.4}"),
            B0AtShot::Instantaneous { .. } => format!("{:.4}*", p.b0.at(p.v0)),
        };
        let cells = bands.map_or(String::new(), |b| {
            let cell = |(lo, hi): (f64, f64)| format!("{:>20}", format!("[{:.2}, {:.2}]", lo * 1e3, hi * 1e3));
            format!("  {} {}", cell(b.edges[i][0]), cell(b.edges[i][1]))
        });
        writeln!(
            out,
            "{:>10.4} {:>10} {:>10} {:>10}  {:<12} {:>10.1e}{cells}",
            p.v0 / 1e3,
            b0,
            lf,
            tf,
            p.result.solver.label(),
            p.result.rel_error
        )?;
    }
    out.flush()?;
    drop(out);
    if let Some(b) = bands {
        println!("{}", b.note);
    }
    if predictions
        .iter()
        .any(|p| matches!(p.b0, B0AtShot::Instantaneous { .. }))
    {
        println!("* b0 at impact; it changes with the instantaneous velocity during the shot");
    }
    Ok(())
}

/// The 95% confidence and prediction bands of Lf at each speed of a scene
/// whose b0 is a saved fit.
struct FitBands {
    /// Per speed: (confidence, prediction) as (low, high) in m.
    edges: Vec<[(f64, f64); 2]>,
    /// How they were computed, in one line.
    note: String,
}

/// Samples per band: the 2.5 and 97.5 percentiles to about 0.3% of their width.
const BAND_SAMPLES: usize = 40_960;

/// Monte Carlo bands of Lf for the scene's projectile and speeds with the saved
/// fit at `path`: the coefficients alone (confidence), and the coefficients
/// with the fit's model error (prediction). The scene's inputs are fixed; `mc`
/// adds their scatter.
fn fit_bands(s: &penfit::Scene, path: &std::path::Path) -> Result<FitBands> {
    use penfit::mc::{propagate, BandKind, LawDraw, McInputs, McOptions};
    let artifact = penfit::fit::artifact::Artifact::load(path).map_err(anyhow::Error::msg)?;
    let tau = artifact.model_error_draw().map_err(anyhow::Error::msg)?;
    let options = McOptions::default()
        .with_samples(BAND_SAMPLES)?
        .with_percentiles(vec![2.5, 97.5])?;
    let mut edges = vec![[(f64::NAN, f64::NAN); 2]; s.speeds.len()];
    for (k, kind) in [BandKind::Confidence, BandKind::Prediction].into_iter().enumerate() {
        let inputs = McInputs::nominal(
            &s.target,
            &s.projectile,
            s.speeds.clone(),
            s.a0,
            LawDraw::Artifact(Box::new(artifact.clone())),
        )
        .for_band(kind)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let r = propagate(&inputs, &options, &|_, _| {}).map_err(anyhow::Error::msg)?;
        for (e, b) in edges.iter_mut().zip(&r.bands) {
            e[k] = (b.depth[0].value, b.depth[1].value);
        }
    }
    let error = match tau.tau() {
        t if t > 0.0 => format!(
            "the fit's model error ({t:.4} in {})",
            if matches!(tau, penfit::mc::ModelErrorDraw::LnB0(_)) {
                "ln b0"
            } else {
                "ln Lf"
            }
        ),
        _ => "no model error (the saved fit has none)".to_string(),
    };
    Ok(FitBands {
        edges,
        note: format!(
            "bands: Monte Carlo, {BAND_SAMPLES} samples per speed, seed {}; confidence = the law's coefficients, prediction = coefficients and {error}; the scene's inputs are fixed (penfit mc adds their scatter)",
            options.seed()
        ),
    })
}

/// A number with at most 10 significant digits, trailing zeros dropped (3.6, not 3.6000000000000005).
fn short(x: f64) -> String {
    let s = format!("{:.10e}", x);
    s.parse::<f64>().map_or(s, |v| format!("{v}"))
}

fn b0_json(b0: &B0AtShot) -> serde_json::Value {
    match *b0 {
        B0AtShot::Impact(b) => json!({"at_impact": b}),
        B0AtShot::Instantaneous { b0_at_rest, slope } => {
            json!({"at_rest": b0_at_rest, "slope_s_m": slope})
        }
    }
}

fn history_csv(scene: &PreparedScene, samples: usize, t_end: Option<f64>) -> Result<String> {
    let mut out = String::from("shot_id,t_us,depth_mm,velocity_m_s,deceleration_m_s2\n");
    for &v0 in &scene.scene().speeds {
        let h = scene
            .history(v0, samples, t_end)
            .with_context(|| format!("history at v0 = {v0} m/s"))?;
        let id = format!("v{:.0}", v0);
        for i in 0..h.time.len() {
            out.push_str(&format!(
                "{id},{:.9e},{:.9e},{:.9e},{:.9e}\n",
                h.time[i] * 1e6,
                h.depth[i] * 1e3,
                h.velocity[i],
                h.deceleration[i],
            ));
        }
    }
    Ok(out)
}
