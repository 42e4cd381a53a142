//! Figures and tables more than one section draws: the colours, speed
//! grids, the shipped flat projectile, Monte Carlo bands, law bands and the
//! law comparison table.

use super::svg::Series;
use super::Table;
use crate::b0::NamedLaw;
use crate::cavity::A0Law;
use crate::nose::{Flat, Nose};
use crate::projectile::Projectile;
use crate::report::ReportError;
use crate::scene::{PreparedScene, Scene};

/// The colours of the series, in order.
pub(crate) const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#7f7f7f"];

/// n + 1 evenly spaced values from `from` to `to`.
pub(crate) fn grid(from: f64, to: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| from + (to - from) * i as f64 / n as f64).collect()
}

/// Shaw's Table 3 projectile: 3.6 g, 6.4 mm, flat nose, no friction.
pub(crate) fn flat_projectile() -> Result<Projectile, ReportError> {
    Ok(Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0)?)
}

/// The final depth (mm) against speed (km/s) of `projectile` into `target`
/// under `law`, at nominal inputs.
pub(crate) fn lf_curve(
    target: &crate::Target,
    projectile: &Projectile,
    law: &NamedLaw,
    speeds: &[f64],
) -> Result<Vec<(f64, f64)>, ReportError> {
    let s = PreparedScene::new(Scene::new(
        target.clone(),
        projectile.clone(),
        vec![],
        law.clone(),
        A0Law::Bishop,
    ))?;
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

/// The Monte Carlo 2.5-97.5% band of Lf, named `name`, and its median, in
/// mm against km/s.
pub(crate) fn mc_series(mc: &crate::mc::McResult, name: &str) -> Vec<Series> {
    vec![
        Series::Band {
            name: name.into(),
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

/// The fitted law's confidence band on b0 over `speeds` (m/s), drawn in km/s.
pub(crate) fn band_series(best: &crate::fit::LawFit, speeds: &[f64], color: &'static str) -> Series {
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
pub(crate) fn per_shot_points(r: &crate::fit::Refit, name: &str) -> Series {
    Series::Points {
        name: name.into(),
        color: "#000000",
        points: r.points.iter().map(|p| (p.v0 / 1e3, p.b0)).collect(),
        errors: Some(r.shots.iter().map(|f| f.b0.best_interval()).collect()),
    }
}

/// The law comparison as a table: each form's scores and parameters, the
/// chosen one marked.
pub(crate) fn comparison_table(comparison: &crate::fit::Comparison, best: &crate::fit::LawFit) -> Table {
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

/// One Monte Carlo run's outer band (its first and last percentile), in mm
/// against km/s.
pub(crate) fn mc_band(mc: &crate::mc::McResult, name: &str, color: &'static str) -> Series {
    Series::Band {
        name: name.into(),
        color,
        x: mc.bands.iter().map(|b| b.v0 / 1e3).collect(),
        low: mc.bands.iter().map(|b| b.depth[0].value * 1e3).collect(),
        high: mc.bands.iter().map(|b| b.depth[2].value * 1e3).collect(),
    }
}

/// The closed-form motion of `shot` at a constant `b0`, with A0 from `a0`.
pub(crate) fn fitted_motion(
    shot: &crate::data::Shot,
    b0: f64,
    a0: A0Law,
) -> Result<crate::solver::ClosedFormMotion, ReportError> {
    let scene = PreparedScene::new(Scene::new(
        shot.target.clone(),
        shot.projectile.clone(),
        vec![],
        NamedLaw {
            name: "fitted".into(),
            source: String::new(),
            target: None,
            law: crate::b0::B0Law::Constant(crate::b0::Constant::new(b0).map_err(|e| e.to_string())?),
        },
        a0,
    ))
    .map_err(|e| e.to_string())?;
    Ok(crate::solver::ClosedFormMotion::new(
        shot.projectile.mass(),
        shot.impact_velocity,
        scene.strength_force(),
        scene.inertia_per_b0() * b0,
    ))
}

/// The Monte Carlo prediction and confidence bands (in that order) of
/// `projectile` into `target` at `speeds`, with the saved fit's law, from
/// `samples` draws per speed with `seed`. `scatter` sets the inputs the
/// prediction band draws (the confidence band fixes them at their means).
pub(crate) fn prediction_and_confidence(
    target: &crate::Target,
    projectile: &Projectile,
    speeds: &[f64],
    artifact: &crate::fit::artifact::Artifact,
    (samples, seed): (usize, u64),
    scatter: &dyn Fn(&mut crate::mc::McInputs),
) -> Result<[crate::mc::McResult; 2], ReportError> {
    use crate::mc::{propagate, BandKind, LawDraw, McInputs, McOptions};
    let run = |kind: BandKind| {
        let mut inputs = McInputs::nominal(
            target,
            projectile,
            speeds.to_vec(),
            A0Law::Bishop,
            LawDraw::Artifact(Box::new(artifact.clone())),
        );
        scatter(&mut inputs);
        let inputs = inputs.for_band(kind)?;
        let options = McOptions::default().with_samples(samples)?.with_seed(seed);
        propagate(&inputs, &options, &|_, _| {})
    };
    Ok([run(BandKind::Prediction)?, run(BandKind::Confidence)?])
}
