//! The two sections of one SPH target of Shaw's Table 3: b0 refitted from
//! the SPH shots, with the fitted forms and Shaw's laws, and the Monte Carlo
//! confidence bands on the final depth that the chosen law gives.

use crate::b0::{LawLibrary, NamedLaw};
use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::fit::artifact::Artifact;
use crate::fit::{refit, LawFit, LawForm, Refit, ShotFitOptions, DEFAULT_FORMS};
use crate::mc::{propagate, LawDraw, McInputs, McOptions, McResult};
use crate::report::config::BandProjectile;
use crate::report::figures::{
    band_series, comparison_table, flat_projectile, grid, lf_curve, mc_series, per_shot_points, COLORS,
};
use crate::report::svg::{Chart, Series};
use crate::report::ReportError;
use crate::report::{ReportConfig, ReportOptions, Section, Table};

/// What one target gives the report.
pub(crate) struct TargetSections {
    /// b0 against v0: the refit, its comparison and Shaw's laws.
    pub b0: Section,
    /// Lf against v0: the Monte Carlo confidence bands.
    pub bands: Section,
    /// The bounded form fitted here, for the model comparison.
    pub bounded: Option<(String, NamedLaw)>,
    /// The Monte Carlo's notes, prefixed with the target.
    pub notes: Vec<String>,
}

/// Both sections of `target_name`, from the SPH shots `sph`.
///
/// # Errors
/// A message if no law can be fitted or a step of the chain fails.
pub(crate) fn sections(
    sph: &Dataset,
    target_name: &str,
    options: &ReportOptions,
) -> Result<TargetSections, ReportError> {
    let r = refit(sph, Some(target_name), &ShotFitOptions::default(), &DEFAULT_FORMS)?;
    let best = r
        .comparison
        .best()
        .ok_or_else(|| format!("{target_name}: no law could be fitted"))?
        .clone();
    let b0 = b0_section(sph, target_name, &r, &best)?;
    let mc = bands(sph, target_name, &r, &best, options)?;
    let notes = mc.notes.iter().map(|n| format!("{target_name}: {n}")).collect();
    Ok(TargetSections {
        b0,
        bands: bands_section(sph, target_name, &r, &mc, &options.config)?,
        bounded: bounded_law(&r, target_name),
        notes,
    })
}

/// The fitted form `form` of the refit, if it was fitted.
fn fitted(r: &Refit, form: LawForm) -> Option<&LawFit> {
    r.comparison
        .scores
        .iter()
        .find(|s| s.form == form)
        .and_then(|s| s.fit.as_ref().ok())
}

/// The b0 section: the chosen form's band, the other fitted forms, Shaw's
/// quartic and linear laws and the per-shot points; the comparison table.
fn b0_section(sph: &Dataset, target_name: &str, r: &Refit, best: &LawFit) -> Result<Section, ReportError> {
    let laws = LawLibrary::shipped();
    let speeds = grid(500.0, 2500.0, 40);
    let mut series = vec![band_series(best, &speeds, COLORS[0])];
    for (i, form) in [best.form, LawForm::Polynomial(1), LawForm::Bounded, LawForm::Constant]
        .iter()
        .enumerate()
    {
        if i > 0 && *form == best.form {
            continue;
        }
        if let Some(f) = fitted(r, *form) {
            series.push(Series::Line {
                name: format!("fitted {}{}", f.form.label(), if i == 0 { " (chosen)" } else { "" }),
                color: COLORS[i.min(5)],
                points: speeds.iter().map(|&v| (v / 1e3, f.eval(v))).collect(),
                dashed: false,
            });
        }
    }
    for (j, form) in ["quartic", "linear"].iter().enumerate() {
        if let Ok(l) = laws.resolve(form, Some(target_name)) {
            let pts = speeds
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
    series.push(per_shot_points(r, "per-shot b0 (Table 3-4)"));
    let chart = Chart {
        title: format!("b0 against impact speed, {target_name}"),
        x_label: "impact speed v0 (km/s)".into(),
        y_label: "b0 (dimensionless)".into(),
        log_x: false,
        log_y: false,
        equal_aspect: false,
        series,
    };
    let quartic = laws.resolve("quartic", Some(target_name)).map_err(|e| e.to_string())?;
    let checks = crate::fit::check_against(best, &quartic.law, &r.points.iter().map(|p| p.v0).collect::<Vec<_>>());
    let speeds_in: Vec<String> = checks
        .iter()
        .filter(|c| c.inside())
        .map(|c| format!("{:.2}", c.v0 / 1e3))
        .collect();
    Ok(Section {
        heading: format!("b0 refitted for {target_name} from Shaw's SPH depths and stop times"),
        text: vec![
            "Each point is one SPH shot of Shaw (2012) Tables 3-4, fitted from its final depth and stop time, both rounded as printed (whole mm and us: sd = step/sqrt(12)). Bars are 95% intervals (profile likelihood where the fit is visibly nonlinear).".into(),
            format!("Recommended law: {}.", r.comparison.reason),
            format!(
                "Shaw's quartic (his eq. 19) lies inside the fitted {} band at {} of {} speeds ({} km/s).",
                best.form.label(),
                speeds_in.len(),
                checks.len(),
                speeds_in.join(", ")
            ),
        ],
        plots: vec![(format!("b0-{target_name}"), chart.render())],
        tables: vec![comparison_table(&r.comparison, best)],
    })
}

/// The bounded form fitted here, as a law the model comparison can run.
fn bounded_law(r: &Refit, target_name: &str) -> Option<(String, NamedLaw)> {
    let law = fitted(r, LawForm::Bounded)?.to_law().ok()?;
    Some((
        target_name.to_string(),
        NamedLaw {
            name: format!("bounded fit ({target_name})"),
            source: "penfit refit".into(),
            target: Some(target_name.into()),
            law,
        },
    ))
}

/// The band projectile of the config (its first), or the flat 3.6 g,
/// 6.4 mm projectile with no scatter.
fn band_projectile(config: &ReportConfig) -> Result<BandProjectile, ReportError> {
    match config.projectiles.first() {
        Some(bp) => Ok(bp.clone()),
        None => Ok(BandProjectile::fixed(
            "flat nose 3.6 g, 6.4 mm".into(),
            flat_projectile()?,
            None,
        )),
    }
}

/// The Monte Carlo of the chosen law with the config's projectile and
/// input scatter (data/report.toml: v0 ~ N(grid, 10 m/s), m ~ N(3.6 g,
/// 0.01 g), Y0 lognormal (3%)).
fn bands(
    sph: &Dataset,
    name: &str,
    r: &Refit,
    best: &LawFit,
    options: &ReportOptions,
) -> Result<McResult, ReportError> {
    let artifact = Artifact::new(
        &format!("{name}-b0"),
        best,
        &r.comparison,
        &r.points,
        &r.target,
        "bishop",
        &sph.files,
    );
    let config = &options.config;
    let bp = band_projectile(config)?;
    let (from, to) = bp.speeds.unwrap_or((500.0, 2500.0));
    let mut inputs = McInputs::nominal(
        &r.target,
        &bp.projectile,
        grid(from, to, bp.points - 1),
        A0Law::Bishop,
        LawDraw::Artifact(Box::new(artifact)),
    );
    config.scatter.apply(&bp, &mut inputs);
    let options = McOptions::default()
        .with_samples(config.samples)?
        .with_seed(config.seed);
    Ok(propagate(&inputs, &options, &|_, _| {})?)
}

/// The bands section: the Monte Carlo band, the printed models at nominal
/// inputs and the SPH depths on one chart, and a table of the band edges.
fn bands_section(
    sph: &Dataset,
    target_name: &str,
    r: &Refit,
    mc: &McResult,
    config: &ReportConfig,
) -> Result<Section, ReportError> {
    let bp = band_projectile(config)?;
    let drawn_inputs: Vec<String> = config.scatter.given.iter().chain(&bp.given).cloned().collect();
    let drawn = if drawn_inputs.is_empty() {
        "no input scatter".to_string()
    } else {
        format!(
            "the inputs drawn as the report config says: {}",
            drawn_inputs.join("; ")
        )
    };
    let laws = LawLibrary::shipped();
    let target = &r.target;
    let speeds = grid(500.0, 2500.0, 40);
    // A band with input scatter but no model error is neither the mean
    // law's confidence band nor the next shot's prediction band.
    let scattered = !drawn_inputs.is_empty();
    let band_name = if scattered {
        "95% band: coefficients and input scatter"
    } else {
        "95% confidence band"
    };
    let mut series = mc_series(mc, band_name);
    for (j, name) in ["quartic", "forrestal1988", "masri-durban"].iter().enumerate() {
        let law = laws.resolve(name, Some(target_name)).map_err(|e| e.to_string())?;
        series.push(Series::Line {
            name: format!("{} model", law.name),
            color: COLORS[1 + j],
            points: lf_curve(target, &flat_projectile()?, &law, &speeds)?,
            dashed: true,
        });
    }
    let shots: Vec<_> = sph
        .shots
        .iter()
        .filter(|s| s.target.name() == target_name)
        .filter_map(|s| s.final_depth.map(|o| (s.impact_velocity / 1e3, o.value * 1e3)))
        .collect();
    series.push(Series::Points {
        name: "SPH (Table 3)".into(),
        color: "#000000",
        errors: Some(shots.iter().map(|&(_, d)| (d - 0.5, d + 0.5)).collect()),
        points: shots,
    });
    let chart = Chart {
        title: format!("Final depth against impact speed, {target_name}, {}", bp.name),
        x_label: "impact speed v0 (km/s)".into(),
        y_label: "final depth Lf (mm)".into(),
        log_x: false,
        log_y: false,
        equal_aspect: false,
        series,
    };
    Ok(Section {
        heading: if scattered {
            format!("Bands from the law's coefficients and the inputs' scatter on the final depth, {target_name}")
        } else {
            format!("Confidence bands (the mean law) on the final depth, {target_name}")
        },
        text: vec![format!(
            "{} Monte Carlo, {} samples per speed, seed {}: the chosen law's coefficients drawn jointly from their covariance; {drawn} (this target's Y0 is {} GPa). Each band edge is given +- its Monte Carlo standard error. Dashed: the constant (1.041), Shaw's quartic and the Masri-Durban models at nominal inputs.",
            if scattered {
                "Not a prediction band for the next shot: SPH shots at exact inputs have no shot-to-shot scatter to calibrate a model error on, so none is drawn; the band holds the law's coefficients and the stated scatter of the inputs, wider than the mean law's confidence band."
            } else {
                "Confidence bands for the mean law, not for the next shot."
            },
            mc.samples,
            mc.seed,
            target.yield_stress() / 1e9
        )],
        plots: vec![(format!("lf-{target_name}"), chart.render())],
        tables: vec![bands_table(mc)],
    })
}

/// Every fourth speed's band edges (each +- its Monte Carlo error), sd, the
/// delta method's sd and the median stop time.
fn bands_table(mc: &McResult) -> Table {
    let mut table = Table {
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
        table.rows.push(vec![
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
    table
}
