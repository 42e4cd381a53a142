//! Confidence and prediction bands against the Forrestal (1988) experiments,
//! from the law calibrated on their final depths.

use crate::b0::LawLibrary;
use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::fit::artifact::Artifact;
use crate::fit::{calibrate, observations, refit, DepthLawOptions, SelectionRule, ShotFitOptions, DEFAULT_FORMS};
use crate::projectile::Projectile;
use crate::report::figures::{mc_band, prediction_and_confidence};
use crate::report::svg::{Chart, Series};
use crate::report::ReportError;
use crate::report::Section;
use crate::scene::{PreparedScene, Scene};

/// The section, with Monte Carlo bands from `samples` draws per speed under `seed`.
///
/// # Errors
/// A message when no law can be calibrated or a propagation fails.
pub fn section(exp: &Dataset, samples: usize, seed: u64) -> Result<Section, ReportError> {
    let shots: Vec<_> = exp.shots.iter().collect();
    let (obs, _) = observations(&shots, &[], A0Law::Bishop);
    let cal = calibrate(
        &obs,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::DEFAULT,
    );
    let fit = cal.best().ok_or_else(|| format!("the experiments: {}", cal.reason))?;
    let r = refit(exp, Some("aluminium-1"), &ShotFitOptions::default(), &DEFAULT_FORMS)?;
    let artifact = Artifact::calibrated(
        "forrestal1988-calibrated",
        &r,
        &cal,
        fit,
        A0Law::Bishop,
        "bishop",
        &exp.files,
    )?;
    let quartic = LawLibrary::shipped()
        .resolve("quartic", Some("aluminium-1"))
        .map_err(|e| e.to_string())?;
    let tau = fit.model_error.first().map_or(0.0, |m| m.tau);
    let mut text = vec![
        format!(
            "The law calibrated on all 21 final depths of Forrestal, Okajima & Luk (1988): {}, with a model error of {:.3} in ln Lf ({:.0}% of the depth, one standard deviation). Chosen because {}.",
            fit.law.form.label(),
            tau,
            100.0 * tau,
            cal.reason
        ),
        "Dark: the confidence band (the mean law: its coefficients only). Light: the prediction band (the next shot: coefficients and model error). Both are Monte Carlo 2.5-97.5% bands at each nose's mean mass; the model error absorbs the experiments' own scatter of mass, speed and target. These shots trained the law, so the counts below are in-sample; the calibration section gives the held-out coverage.".into(),
    ];
    let mut plots = Vec::new();
    for (key, label) in [
        ("spherical", "hemisphere"),
        ("conical", "cone 18.35 deg"),
        ("ogival", "ogive CRH 3"),
    ] {
        let of_nose: Vec<_> = exp.shots.iter().filter(|s| s.id.contains(key)).collect();
        let Some(first) = of_nose.first() else { continue };
        let mean_mass = of_nose.iter().map(|s| s.projectile.mass()).sum::<f64>() / of_nose.len() as f64;
        let projectile = Projectile::new(
            mean_mass,
            first.projectile.diameter(),
            first.projectile.nose().clone(),
            first.projectile.friction(),
        )
        .map_err(|e| e.to_string())?;
        let speeds = crate::report::figures::grid(400.0, 1500.0, 22);
        let runs = prediction_and_confidence(&first.target, &projectile, &speeds, &artifact, (samples, seed), &|_| {})?;
        let qs = PreparedScene::new(Scene::new(
            first.target.clone(),
            projectile,
            vec![],
            quartic.clone(),
            A0Law::Bishop,
        ))
        .map_err(|e| e.to_string())?;
        let observed: Vec<_> = of_nose
            .iter()
            .filter_map(|s| Some((s, obs.iter().find(|o| o.shot_id == s.id)?)))
            .collect();
        let count = |prediction: bool| {
            observed
                .iter()
                .filter(|(_, o)| {
                    fit.predict(o).is_some_and(|p| {
                        let (lo, hi) = p.band(0.95, prediction);
                        (lo..=hi).contains(&o.depth)
                    })
                })
                .count()
        };
        text.push(format!(
            "{label}: {} of {} experiments inside the 95% prediction band at their own speed and mass, {} inside the confidence band.",
            count(true),
            of_nose.len(),
            count(false)
        ));
        let chart = Chart {
            title: format!(
                "Final depth, {label}, {:.1} g: calibrated law, both bands",
                mean_mass * 1e3
            ),
            x_label: "impact speed v0 (km/s)".into(),
            y_label: "final depth Lf (mm)".into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series: vec![
                mc_band(&runs[0], "95% prediction band", "#aec7e8"),
                mc_band(&runs[1], "95% confidence band", "#1f77b4"),
                Series::Line {
                    name: "Shaw quartic".into(),
                    color: "#ff7f0e",
                    points: speeds
                        .iter()
                        .filter_map(|&v| qs.depth(v).ok().flatten().map(|d| (v / 1e3, d * 1e3)))
                        .collect(),
                    dashed: true,
                },
                Series::Points {
                    name: "experiments".into(),
                    color: "#000000",
                    points: of_nose
                        .iter()
                        .filter_map(|s| s.final_depth.map(|o| (s.impact_velocity / 1e3, o.value * 1e3)))
                        .collect(),
                    errors: None,
                },
            ],
        };
        plots.push((format!("lf-experiments-{key}"), chart.render()));
    }
    Ok(Section {
        heading: "Confidence and prediction bands against the experiments".into(),
        text,
        plots,
        tables: vec![],
    })
}
