//! A report on the user's data: Monte Carlo confidence and prediction bands
//! of Lf from the law calibrated on the final depths, for each projectile of
//! the config (or each nose and diameter in the data), with the shots on top.

use crate::b0::NamedLaw;
use crate::data::Shot;
use crate::fit::artifact::Artifact;
use crate::fit::{Calibration, DepthLawFit, DepthObservation};
use crate::mc::McInputs;
use crate::projectile::Projectile;
use crate::report::config::{BandProjectile, ReportConfig};
use crate::report::figures::{grid, lf_curve, mc_band, prediction_and_confidence, COLORS};
use crate::report::sections::comparison::{table, Model};
use crate::report::svg::{Chart, Series};
use crate::report::ReportError;
use crate::report::Section;

/// The band projectiles: the config's, else one per nose and diameter in
/// the shots, at their mean mass and friction.
fn projectiles(config: &ReportConfig, shots: &[&Shot]) -> Result<Vec<BandProjectile>, ReportError> {
    if !config.projectiles.is_empty() {
        return Ok(config.projectiles.clone());
    }
    let mut groups: Vec<(String, Vec<&Shot>)> = Vec::new();
    for s in shots {
        let key = format!(
            "{} {:.2} mm",
            s.projectile.nose().describe(),
            s.projectile.diameter() * 1e3
        );
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(s),
            None => groups.push((key, vec![s])),
        }
    }
    groups
        .into_iter()
        .map(|(key, g)| {
            let n = g.len() as f64;
            let mass = g.iter().map(|s| s.projectile.mass()).sum::<f64>() / n;
            let friction = g.iter().map(|s| s.projectile.friction()).sum::<f64>() / n;
            let first = &g[0].projectile;
            let projectile =
                Projectile::new(mass, first.diameter(), first.nose().clone(), friction).map_err(|e| e.to_string())?;
            Ok(BandProjectile::fixed(
                format!("{key}, {:.2} g (the shots' mean)", mass * 1e3),
                projectile,
                None,
            ))
        })
        .collect()
}

/// Whether a shot was fired with (about) this projectile: same nose and
/// diameter, mass within 10%.
fn fired_with(s: &Shot, p: &Projectile) -> bool {
    s.projectile.nose().describe() == p.nose().describe()
        && (s.projectile.diameter() / p.diameter() - 1.0).abs() < 1e-6
        && (s.projectile.mass() / p.mass() - 1.0).abs() < 0.1
}

/// The bands section. `obs` are the shots' depth observations (for the
/// in-sample counts).
pub(crate) fn section(
    artifact: Option<&Artifact>,
    cal: &Calibration,
    shots: &[&Shot],
    obs: &[DepthObservation],
    config: &ReportConfig,
) -> Result<Section, ReportError> {
    let heading = "Final depth with confidence and prediction bands".to_string();
    let (Some(artifact), Some(fit)) = (artifact, cal.best()) else {
        return Ok(Section {
            heading,
            text: vec![format!(
                "No bands: no law could be calibrated on the final depths ({}).",
                cal.reason
            )],
            ..Default::default()
        });
    };
    let tau = fit.model_error.first().map_or(0.0, |m| m.tau);
    let laws = crate::b0::LawLibrary::shipped();
    let compared = config
        .compare
        .iter()
        .map(|name| laws.resolve(name, None))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut text = vec![format!(
        "From the {} law calibrated on the final depths, with a model error of {:.3} in ln Lf (about {:.0}% of the depth, one standard deviation). Dark: the 95% confidence band (the mean law: its coefficients only). Light: the 95% prediction band (the next shot: coefficients and model error). Monte Carlo, {} samples per speed, seed {}; the shots used to calibrate the law are drawn on top, so the counts are in-sample (the coverage section holds shots out).",
        fit.law.form.label(),
        tau,
        100.0 * tau,
        config.samples,
        config.seed
    )];
    if !config.scatter.given.is_empty() {
        text.push(format!(
            "Drawn in every prediction band: {}. The model error already holds the scatter of the shots it was calibrated on; these are inputs that vary more.",
            config.scatter.given.join("; ")
        ));
    }
    let target = shots.first().map(|s| s.target.clone()).ok_or("no shots")?;
    let (lo, hi) = shots
        .iter()
        .map(|s| s.impact_velocity)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let mut plots = Vec::new();
    for (i, bp) in projectiles(config, shots)?.iter().enumerate() {
        let (from, to) = bp.speeds.unwrap_or((lo, hi.max(lo + 1.0)));
        let speeds = grid(from, to, bp.points - 1);
        let scatter = |inputs: &mut McInputs| config.scatter.apply(bp, inputs);
        let runs = prediction_and_confidence(
            &target,
            &bp.projectile,
            &speeds,
            artifact,
            (config.samples, config.seed),
            &scatter,
        )?;
        let own: Vec<&&Shot> = shots.iter().filter(|s| fired_with(s, &bp.projectile)).collect();
        text.push(counts(&bp.name, fit, &own, obs));
        if !bp.given.is_empty() {
            text.push(format!(
                "{}: drawn in the prediction band: {}.",
                bp.name,
                bp.given.join("; ")
            ));
        }
        let chart = band_chart(bp, &runs, &compared, &target, &speeds, &own)?;
        plots.push((format!("lf-bands-{}", i + 1), chart.render()));
    }
    let tables = if compared.is_empty() {
        text.push("No published model is compared (name b0 laws in the config: compare = [\"forrestal1988\"]).".into());
        vec![]
    } else {
        vec![comparison_table(artifact, &compared, shots, &target)?]
    };
    Ok(Section {
        heading,
        text,
        plots,
        tables,
    })
}

/// How many of a projectile's shots fall inside each band at their own speed
/// and mass.
fn counts(name: &str, fit: &DepthLawFit, own: &[&&Shot], obs: &[DepthObservation]) -> String {
    let observed: Vec<&DepthObservation> = own
        .iter()
        .filter_map(|s| obs.iter().find(|o| o.shot_id == s.id))
        .collect();
    if observed.is_empty() {
        return format!("{name}: no shot in the data was fired with this projectile.");
    }
    let inside = |prediction: bool| {
        observed
            .iter()
            .filter(|o| {
                fit.predict(o).is_some_and(|p| {
                    let (lo, hi) = p.band(0.95, prediction);
                    (lo..=hi).contains(&o.depth)
                })
            })
            .count()
    };
    format!(
        "{name}: {} of {} shots inside the 95% prediction band at their own speed and mass, {} inside the confidence band.",
        inside(true),
        observed.len(),
        inside(false)
    )
}

/// Bias, RMSE and maximum error of the calibrated law (in-sample) and of
/// each compared law on the shots with a final depth, each at its own speed
/// and projectile.
fn comparison_table(
    artifact: &Artifact,
    compared: &[NamedLaw],
    shots: &[&Shot],
    target: &crate::Target,
) -> Result<crate::report::Table, ReportError> {
    let own = artifact.named_law()?;
    let mut models = vec![Model {
        name: format!("{} (calibrated here, in-sample)", own.name),
        law_for: Box::new(move |_: &str| Some(own.clone())),
    }];
    for law in compared {
        let law = law.clone();
        models.push(Model {
            name: law.name.clone(),
            law_for: Box::new(move |_: &str| Some(law.clone())),
        });
    }
    let data = crate::data::Dataset {
        shots: shots.iter().map(|s| (*s).clone()).collect(),
        files: vec![],
    };
    let ids = data.shots.iter().map(|s| s.id.clone()).collect();
    Ok(table(&[(target.name().to_string(), &data, ids)], &models))
}

/// The band plot of one projectile: both bands, the median, each compared
/// law at nominal inputs (dashed) and the shots fired with it.
fn band_chart(
    bp: &BandProjectile,
    runs: &[crate::mc::McResult; 2],
    compared: &[NamedLaw],
    target: &crate::Target,
    speeds: &[f64],
    own: &[&&Shot],
) -> Result<Chart, ReportError> {
    let mut series = vec![
        mc_band(&runs[0], "95% prediction band", "#aec7e8"),
        mc_band(&runs[1], "95% confidence band", "#1f77b4"),
        Series::Line {
            name: "median".into(),
            color: "#1f77b4",
            points: runs[1]
                .bands
                .iter()
                .map(|b| (b.v0 / 1e3, b.depth[1].value * 1e3))
                .collect(),
            dashed: false,
        },
    ];
    for (k, law) in compared.iter().enumerate() {
        series.push(Series::Line {
            name: law.name.clone(),
            color: COLORS[(k + 1) % COLORS.len()],
            points: lf_curve(target, &bp.projectile, law, speeds)?,
            dashed: true,
        });
    }
    series.push(Series::Points {
        name: "shots".into(),
        color: "#000000",
        points: own
            .iter()
            .filter_map(|s| s.final_depth_seen().map(|d| (s.impact_velocity / 1e3, d * 1e3)))
            .collect(),
        errors: None,
    });
    Ok(Chart {
        title: format!("Final depth, {}", bp.name),
        x_label: "impact speed v0 (km/s)".into(),
        y_label: "final depth Lf (mm)".into(),
        log_x: false,
        log_y: false,
        equal_aspect: false,
        series,
    })
}
