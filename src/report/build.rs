//! The main job: the whole chain on the shipped data, assembled into a report.

use std::path::PathBuf;

use super::svg::{Chart, Series};
use super::{comparison, speed, Report, Section, Table};
use crate::b0::{LawLibrary, NamedLaw};
use crate::cavity::A0Law;
use crate::data::{load, Dataset, LoadOptions};
use crate::fit::artifact::Artifact;
use crate::fit::{refit, LawForm, ShotFitOptions, DEFAULT_FORMS};
use crate::mc::{propagate, Dist, LawDraw, McInputs, McOptions};
use crate::nose::{Flat, Nose};
use crate::projectile::Projectile;
use crate::scene::{PreparedScene, Scene};

/// What the report is made from.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The folder holding shaw2012/, forrestal1988/ and synthetic/.
    pub data_dir: PathBuf,
    /// Monte Carlo seed.
    pub seed: u64,
    /// Monte Carlo samples per speed.
    pub samples: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            data_dir: PathBuf::from("data"),
            seed: 20120322,
            samples: 16384,
        }
    }
}

/// How data/sph/copper-ofhc_* were made (docs/sph.md).
const COPPER_HOW: &str = "The 3.6 g, 6.4 mm flat-nosed projectile of Shaw's Table 3 into OFHC copper (data/targets.csv; Mie-Gruneisen constants in data/sph_eos.csv) at 0.5 to 2.5 km/s, 0.4 mm spacing in a 20 x 40 mm target with absorbing walls: `penfit sph sweep --targets copper-ofhc --speeds 0.5:2.5:0.5km/s --mass 3.6g --diameter 6.4mm --spacing 0.4mm --target-radius 20mm --target-depth 40mm --out cu`, then `penfit sph merge cu --name copper-ofhc` with the defaults: velocity Verlet at CFL 0.4, a 1.5 GPa tension cutoff, artificial stress 0.15 and the hoop terms whole up to the axis (the midpoint rule at CFL 0.3 gives depths within 0.8% of these). The 2.5 km/s shot stops 7 mm above the target's bottom. The loader warns that the histories' initial slopes are 17-23% below the impact speed from 1 to 2.5 km/s: the flat face's impact shock slows the projectile within the first microsecond, which the rigid model does not describe.";

const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#7f7f7f"];

pub(super) fn grid(from: f64, to: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| from + (to - from) * i as f64 / n as f64).collect()
}

fn flat_projectile() -> Result<Projectile, String> {
    Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).map_err(|e| e.to_string())
}

fn lf_curve(target: &crate::Target, law: &NamedLaw, speeds: &[f64]) -> Result<Vec<(f64, f64)>, String> {
    let s = PreparedScene::new(Scene::new(
        target.clone(),
        flat_projectile()?,
        vec![],
        law.clone(),
        A0Law::Bishop,
    ))
    .map_err(|e| e.to_string())?;
    Ok(speeds
        .iter()
        .filter_map(|&v| {
            s.predict(v)
                .ok()
                .and_then(|p| p.result.stop.depth())
                .map(|d| (v / 1e3, d * 1e3))
        })
        .collect())
}

/// The Monte Carlo 2.5-97.5% band of Lf and its median, in mm against km/s.
fn mc_series(mc: &crate::mc::McResult) -> Vec<Series> {
    vec![
        Series::Band {
            name: "MC 2.5-97.5%".into(),
            color: COLORS[0],
            x: mc.bands.iter().map(|b| b.v0 / 1e3).collect(),
            low: mc.bands.iter().map(|b| b.depth[0].value * 1e3).collect(),
            high: mc.bands.iter().map(|b| b.depth[2].value * 1e3).collect(),
        },
        Series::Line {
            name: "MC median".into(),
            color: COLORS[0],
            points: mc.bands.iter().map(|b| (b.v0 / 1e3, b.depth[1].value * 1e3)).collect(),
            dashed: false,
        },
    ]
}

/// Builds the report. Returns it with the data files read (for provenance).
///
/// # Errors
/// A message if the shipped data cannot be read or a step of the chain fails.
/// The fitted law's confidence band on b0 over `speeds` (m/s), drawn in km/s.
pub(super) fn band_series(best: &crate::fit::LawFit, speeds: &[f64], color: &'static str) -> Series {
    let band: Vec<(f64, f64)> = speeds.iter().map(|&v| best.band(v)).collect();
    Series::Band {
        name: format!("{} {:.0}% band", best.form.label(), best.level * 100.0),
        color,
        x: speeds.iter().map(|v| v / 1e3).collect(),
        low: band.iter().map(|b| b.0).collect(),
        high: band.iter().map(|b| b.1).collect(),
    }
}

/// Each shot's fitted b0 against its speed (km/s), with its interval as a bar.
pub(super) fn per_shot_points(r: &crate::fit::Refit, name: &str) -> Series {
    Series::Points {
        name: name.into(),
        color: "#000000",
        points: r.points.iter().map(|p| (p.v0 / 1e3, p.b0)).collect(),
        errors: Some(r.shots.iter().map(|f| f.b0.best_interval()).collect()),
    }
}

/// The law comparison as a table: each form's scores and parameters, the
/// chosen one marked.
pub(super) fn comparison_table(comparison: &crate::fit::Comparison, best: &crate::fit::LawFit) -> Table {
    let mut cmp = Table {
        header: [
            "form",
            "p",
            "AIC",
            "AICc",
            "BIC",
            "LOO-CV",
            "parameters (95% intervals)",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![],
    };
    for s in &comparison.scores {
        match &s.fit {
            Ok(f) => cmp.rows.push(vec![
                format!(
                    "{}{}",
                    f.form.label(),
                    if f.form == best.form { " (chosen)" } else { "" }
                ),
                f.p().to_string(),
                format!("{:.2}", f.aic()),
                format!("{:.2}", f.aicc()),
                format!("{:.2}", f.bic()),
                format!("{:.3}", f.loo),
                f.names
                    .iter()
                    .zip(&f.parameters)
                    .zip(&f.intervals)
                    .map(|((n, v), (a, b))| format!("{n} = {v:.4} [{a:.4}, {b:.4}]"))
                    .collect::<Vec<_>>()
                    .join("; "),
            ]),
            Err(e) => cmp.rows.push(vec![
                s.form.label(),
                s.form.parameters().to_string(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                format!("not fitted: {e}"),
            ]),
        }
    }
    cmp
}

pub fn build(options: &ReportOptions) -> Result<(Report, Vec<crate::data::FileInfo>), String> {
    let d = &options.data_dir;
    let lo = LoadOptions::default();
    fn fail(what: &'static str) -> impl Fn(Vec<crate::data::Problem>) -> String {
        move |p| {
            format!(
                "{what}: {}",
                p.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("; ")
            )
        }
    }
    let (sph, _) = load(&[d.join("shaw2012/flat_sph_shots.csv")], &lo).map_err(fail("SPH data"))?;
    let (exp, _) = load(&[d.join("forrestal1988/shots.csv")], &lo).map_err(fail("experiments"))?;
    let (syn, _) = load(
        &[
            d.join("synthetic/synthetic_shots.csv"),
            d.join("synthetic/synthetic_histories.csv"),
        ],
        &lo,
    )
    .map_err(fail("synthetic data"))?;
    let mut files: Vec<_> = sph.files.iter().chain(&exp.files).chain(&syn.files).cloned().collect();
    let laws = LawLibrary::shipped();
    let mut report = Report {
        title: "penfit report: b0 refit, confidence bands and model comparison".into(),
        sections: vec![],
    };
    let opts = ShotFitOptions::default();
    let speeds_fine = grid(500.0, 2500.0, 40);
    let mut bounded_laws: Vec<(String, NamedLaw)> = Vec::new();
    let mut mc_notes = Vec::new();

    for target_name in ["aluminium-1", "aluminium-2"] {
        let r = refit(&sph, Some(target_name), &opts, &DEFAULT_FORMS)?;
        let best = r
            .comparison
            .best()
            .ok_or_else(|| format!("{target_name}: no law could be fitted"))?
            .clone();
        // --- b0 against v0 ---
        let mut series = Vec::new();
        series.push(band_series(&best, &speeds_fine, COLORS[0]));
        for (i, form) in [best.form, LawForm::Polynomial(1), LawForm::Bounded, LawForm::Constant]
            .iter()
            .enumerate()
        {
            if i > 0 && *form == best.form {
                continue;
            }
            if let Some(Ok(f)) = r
                .comparison
                .scores
                .iter()
                .find(|s| s.form == *form)
                .map(|s| s.fit.as_ref())
            {
                series.push(Series::Line {
                    name: format!("fitted {}{}", f.form.label(), if i == 0 { " (chosen)" } else { "" }),
                    color: COLORS[i.min(5)],
                    points: speeds_fine.iter().map(|&v| (v / 1e3, f.eval(v))).collect(),
                    dashed: false,
                });
            }
        }
        for (j, form) in ["quartic", "linear"].iter().enumerate() {
            if let Ok(l) = laws.resolve(form, Some(target_name)) {
                let pts = speeds_fine
                    .iter()
                    .filter_map(|&v| {
                        l.law
                            .at_shot(&l.name, v, &sph.shots[0].target)
                            .ok()
                            .map(|(b, _)| (v / 1e3, b.at(v)))
                    })
                    .collect();
                series.push(Series::Line {
                    name: format!("Shaw {form}"),
                    color: COLORS[4 + j],
                    points: pts,
                    dashed: true,
                });
            }
        }
        series.push(per_shot_points(&r, "per-shot b0 (Table 3-4)"));
        let b0_chart = Chart {
            title: format!("b0 against impact speed, {target_name}"),
            x_label: "impact speed v0 (km/s)".into(),
            y_label: "b0 (dimensionless)".into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series,
        };
        let cmp = comparison_table(&r.comparison, &best);
        let quartic = laws.resolve("quartic", Some(target_name)).map_err(|e| e.to_string())?;
        let checks = crate::fit::check_against(&best, &quartic.law, &r.points.iter().map(|p| p.v0).collect::<Vec<_>>());
        let inside = checks.iter().filter(|c| c.inside()).count();
        let speeds_in: Vec<String> = checks
            .iter()
            .filter(|c| c.inside())
            .map(|c| format!("{:.2}", c.v0 / 1e3))
            .collect();
        report.sections.push(Section {
            heading: format!("b0 refitted for {target_name} from Shaw's SPH depths and stop times"),
            text: vec![
                format!("Each point is one SPH shot of Shaw (2012) Tables 3-4, fitted from its final depth and stop time, both rounded as printed (whole mm and us: sd = step/sqrt(12)). Bars are 95% intervals (profile likelihood where the fit is visibly nonlinear)."),
                format!("Recommended law: {}.", r.comparison.reason),
                format!("Shaw's quartic (his eq. 19) lies inside the fitted {} band at {inside} of {} speeds ({} km/s).", best.form.label(), checks.len(), speeds_in.join(", ")),
            ],
            plots: vec![(format!("b0-{target_name}"), b0_chart.render())],
            tables: vec![cmp],
        });
        if let Some(Ok(bf)) = r
            .comparison
            .scores
            .iter()
            .find(|s| s.form == LawForm::Bounded)
            .map(|s| s.fit.as_ref())
        {
            if let Ok(law) = bf.to_law() {
                bounded_laws.push((
                    target_name.to_string(),
                    NamedLaw {
                        name: format!("bounded fit ({target_name})"),
                        source: "penfit refit".into(),
                        target: Some(target_name.into()),
                        law,
                    },
                ));
            }
        }
        // --- Lf against v0: Monte Carlo bands ---
        let artifact = Artifact::new(
            &format!("{target_name}-b0"),
            &best,
            &r.comparison,
            &r.points,
            &r.target,
            "bishop",
            &sph.files,
        );
        let target = r.target.clone();
        let mut inputs = McInputs::nominal(
            &target,
            &flat_projectile()?,
            grid(500.0, 2500.0, 16),
            A0Law::Bishop,
            LawDraw::Artifact(Box::new(artifact)),
        );
        inputs.v0_scatter = Dist::Normal { mean: 0.0, sd: 10.0 };
        inputs.mass = Dist::Normal {
            mean: 3.6e-3,
            sd: 0.01e-3,
        };
        inputs.yield_stress = Dist::LogNormal {
            median: target.yield_stress(),
            sigma: 0.03,
        };
        let mc = propagate(
            &inputs,
            &McOptions {
                samples: options.samples,
                seed: options.seed,
                ..Default::default()
            },
            &|_, _| {},
        )?;
        mc_notes.extend(mc.notes.iter().map(|n| format!("{target_name}: {n}")));
        let mut series = mc_series(&mc);
        for (j, name) in ["quartic", "forrestal1988", "masri-durban"].iter().enumerate() {
            let law = laws.resolve(name, Some(target_name)).map_err(|e| e.to_string())?;
            series.push(Series::Line {
                name: format!("{} model", law.name),
                color: COLORS[1 + j],
                points: lf_curve(&target, &law, &speeds_fine)?,
                dashed: true,
            });
        }
        series.push(Series::Points {
            name: "SPH (Table 3)".into(),
            color: "#000000",
            points: sph
                .shots
                .iter()
                .filter(|s| s.target.name() == target_name)
                .filter_map(|s| s.final_depth.map(|o| (s.impact_velocity / 1e3, o.value * 1e3)))
                .collect(),
            errors: Some(
                sph.shots
                    .iter()
                    .filter(|s| s.target.name() == target_name)
                    .filter_map(|s| s.final_depth.map(|o| (o.value * 1e3 - 0.5, o.value * 1e3 + 0.5)))
                    .collect(),
            ),
        });
        let lf_chart = Chart {
            title: format!("Final depth against impact speed, {target_name}, flat nose 3.6 g"),
            x_label: "impact speed v0 (km/s)".into(),
            y_label: "final depth Lf (mm)".into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series,
        };
        let mut bands = Table {
            header: [
                "v0 (km/s)",
                "Lf 2.5% (mm)",
                "Lf 50% (mm)",
                "Lf 97.5% (mm)",
                "sd (mm)",
                "delta-method sd (mm)",
                "tf 50% (us)",
            ]
            .map(String::from)
            .to_vec(),
            rows: vec![],
        };
        for b in mc.bands.iter().step_by(4) {
            let e = |i: usize| format!("{:.2} +- {:.3}", b.depth[i].value * 1e3, b.depth[i].mc_se * 1e3);
            bands.rows.push(vec![
                format!("{:.3}", b.v0 / 1e3),
                e(0),
                e(1),
                e(2),
                format!("{:.3}", b.depth_sd * 1e3),
                format!(
                    "{:.3}{}",
                    b.delta_sd * 1e3,
                    if b.delta_agrees { "" } else { " (disagrees)" }
                ),
                format!("{:.2}", b.time[1].value * 1e6),
            ]);
        }
        report.sections.push(Section {
            heading: format!("Confidence bands (the mean law) on the final depth, {target_name}"),
            text: vec![format!(
                "Confidence bands for the mean law, not for the next shot: Monte Carlo, {} samples per speed, seed {}: the chosen law's coefficients drawn jointly from their covariance; v0 ~ N(grid, 10 m/s); m ~ N(3.6 g, 0.01 g); Y0 lognormal, median {} GPa, sigma 3%. Each band edge is given +- its Monte Carlo standard error. Dashed: the constant (1.041), Shaw's quartic and the Masri-Durban models at nominal inputs.",
                mc.samples, mc.seed, target.yield_stress() / 1e9
            )],
            plots: vec![(format!("lf-{target_name}"), lf_chart.render())],
            tables: vec![bands],
        });
    }

    // --- The experiments: calibrated law, both bands, held-out coverage ---
    report
        .sections
        .push(super::experiments::section(&exp, options.samples, options.seed)?);
    report.sections.push(super::calibration::section(&exp)?);

    let (copper, copper_files) = super::new_target::section(d, "copper-ofhc", "copper-ofhc", COPPER_HOW)?;
    files.extend(copper_files);
    report.sections.push(copper);
    report.sections.push(super::depth_time::section(d, &syn, &opts)?);

    // --- Model comparison on the shipped data ---
    let by_nose = |data: &Dataset, key: &str| {
        data.shots
            .iter()
            .filter(|s| s.id.contains(key))
            .map(|s| s.id.clone())
            .collect::<Vec<_>>()
    };
    let sets = vec![
        (
            "SPH aluminium-1 (Table 3)".to_string(),
            &sph,
            by_nose(&sph, "aluminium-1"),
        ),
        (
            "SPH aluminium-2 (Table 3)".to_string(),
            &sph,
            by_nose(&sph, "aluminium-2"),
        ),
        (
            "experiments, hemisphere (Table 6)".to_string(),
            &exp,
            by_nose(&exp, "spherical"),
        ),
        (
            "experiments, cone (Table 7)".to_string(),
            &exp,
            by_nose(&exp, "conical"),
        ),
        (
            "experiments, ogive (Table 8)".to_string(),
            &exp,
            by_nose(&exp, "ogival"),
        ),
    ];
    let named = |name: &'static str| comparison::Model {
        name: name.to_string(),
        law_for: Box::new(move |t: &str| LawLibrary::shipped().resolve(name, Some(t)).ok()),
    };
    let bounded = bounded_laws.clone();
    let models = vec![
        comparison::Model {
            name: "constant b0 = 1.041".into(),
            law_for: Box::new(|_| LawLibrary::shipped().resolve("forrestal1988", None).ok()),
        },
        named("linear"),
        named("quartic"),
        comparison::Model {
            name: "bounded (fitted here)".into(),
            law_for: Box::new(move |t: &str| bounded.iter().find(|(n, _)| n == t).map(|(_, l)| l.clone())),
        },
        named("masri-durban"),
    ];
    report.sections.push(Section {
        heading: "Constant against velocity-dependent models".into(),
        text: vec!["Model minus data for the final depth, per data set, in the style of Shaw (2012) Tables 3 and 6-9. The linear and quartic laws are Shaw's for each target; the bounded law is the one fitted above from the SPH data; the experiments are on aluminium-1 only. Cones use kB with the sin^2 correction (docs/physics.md, nose factors).".into()],
        plots: vec![],
        tables: vec![comparison::table(&sets, &models)],
    });

    // --- Speed against error ---
    let target = sph.shots[0].target.clone();
    let law = LawLibrary::shipped()
        .resolve("forrestal1988", None)
        .map_err(|e| e.to_string())?;
    let scene = PreparedScene::new(Scene::new(
        target,
        flat_projectile()?,
        vec![],
        law.clone(),
        A0Law::Bishop,
    ))
    .map_err(|e| e.to_string())?;
    let (solvers, mc) = speed::measure(&scene, 1500.0, &law)?;
    let group = |prefix: &str, pts: &[speed::Point]| {
        pts.iter()
            .filter(|p| p.0.starts_with(prefix))
            .map(|p| (p.1, p.2))
            .collect::<Vec<_>>()
    };
    let speed_chart = Chart {
        title: "Speed against error (Lf, aluminium-1, 1.5 km/s)".into(),
        x_label: "relative error of Lf".into(),
        y_label: "time per call (s)".into(),
        log_x: true,
        log_y: true,
        equal_aspect: false,
        series: vec![
            Series::Points {
                name: "closed form".into(),
                color: COLORS[0],
                points: group("closed", &solvers),
                errors: None,
            },
            Series::Line {
                name: "quadrature".into(),
                color: COLORS[1],
                points: group("quadrature", &solvers),
                dashed: false,
            },
            Series::Line {
                name: "ODE".into(),
                color: COLORS[2],
                points: group("ODE", &solvers),
                dashed: false,
            },
            Series::Line {
                name: "Monte Carlo band edge".into(),
                color: COLORS[3],
                points: group("Monte", &mc),
                dashed: true,
            },
        ],
    };
    report.sections.push(Section {
        heading: "Speed against error".into(),
        text: vec![
            format!("One scene with an exact answer (constant b0, so the closed form is exact to rounding): each solver forced at several tolerances, timed on this machine ({} build). Monte Carlo: the 97.5% edge of Lf for v0 ~ N(1.5 km/s, 20 m/s) against its exact value (the model is monotone in v0), with the stated MC error beside the true error.", if cfg!(debug_assertions) { "debug" } else { "release" }),
            "The solver penfit chooses is the cheapest exact one: the closed form whenever b0 is fixed during the shot.".into(),
        ],
        plots: vec![("speed-error".into(), speed_chart.render())],
        tables: vec![speed::table(&solvers), speed::table(&mc)],
    });

    // --- Provenance ---
    let mut prov = Table {
        header: ["file", "SHA-256"].map(String::from).to_vec(),
        rows: vec![],
    };
    for f in &files {
        prov.rows.push(vec![f.path.clone(), f.sha256.clone()]);
    }
    let mut text = vec![format!(
        "penfit {}; Monte Carlo seed {}; {} samples per speed.",
        env!("CARGO_PKG_VERSION"),
        options.seed,
        options.samples
    )];
    text.extend(mc_notes);
    report.sections.push(Section {
        heading: "Provenance and notes".into(),
        text,
        plots: vec![],
        tables: vec![prov],
    });
    Ok((report, files))
}
