//! The loop closed for a target that is not in the paper: b0 refitted from
//! penfit's own SPH shots (data/sph/, made by `penfit sph sweep`), per shot and
//! then across speeds, as `penfit refit` does it.

use std::path::Path;

use super::svg::{Chart, Series};
use super::{Section, Table};
use crate::data::{load, FileInfo, LoadOptions};
use crate::fit::{refit, ShotFitOptions, DEFAULT_FORMS};

/// The section for `target` from `<data>/sph/<stem>_shots.csv` and
/// `_histories.csv`; `how` says how the shots were made (command, spacing).
///
/// # Errors
/// A message when the files cannot be loaded or no law can be fitted.
pub fn section(data: &Path, stem: &str, target: &str, how: &str) -> Result<(Section, Vec<FileInfo>), String> {
    let files = [
        data.join(format!("sph/{stem}_shots.csv")),
        data.join(format!("sph/{stem}_histories.csv")),
    ];
    let (set, _) = load(&files, &LoadOptions::default()).map_err(|p| {
        format!(
            "SPH shots of {target}: {}",
            p.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("; ")
        )
    })?;
    let r = refit(&set, Some(target), &ShotFitOptions::default(), &DEFAULT_FORMS)?;
    let best = r
        .comparison
        .best()
        .ok_or_else(|| format!("{target}: no law could be fitted to the SPH shots"))?
        .clone();
    let lo = r.points.iter().map(|p| p.v0).fold(f64::INFINITY, f64::min);
    let hi = r.points.iter().map(|p| p.v0).fold(0.0, f64::max);
    let speeds: Vec<f64> = (0..=40).map(|i| lo + (hi - lo) * f64::from(i) / 40.0).collect();
    let chart = Chart {
        title: format!("b0 against impact speed, {target} (penfit SPH)"),
        x_label: "impact speed v0 (km/s)".into(),
        y_label: "b0 (dimensionless)".into(),
        log_x: false,
        log_y: false,
        series: vec![
            super::build::band_series(&best, &speeds, "#1f77b4"),
            Series::Line {
                name: format!("fitted {} (chosen)", best.form.label()),
                color: "#1f77b4",
                points: speeds.iter().map(|&v| (v / 1e3, best.eval(v))).collect(),
                dashed: false,
            },
            super::build::per_shot_points(&r, "per-shot b0 (SPH histories)"),
        ],
    };
    let mut shots = Table {
        header: [
            "shot",
            "v0 (km/s)",
            "Lf SPH (mm)",
            "b0",
            "95% interval",
            "history rms (mm)",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![],
    };
    for f in &r.shots {
        let lf = set
            .shots
            .iter()
            .find(|s| s.id == f.shot_id)
            .and_then(|s| s.final_depth.as_ref())
            .map_or("-".into(), |o| format!("{:.2}", o.value * 1e3));
        let (a, b) = f.b0.best_interval();
        shots.rows.push(vec![
            f.shot_id.clone(),
            format!("{:.2}", f.v0 / 1e3),
            lf,
            format!("{:.4}", f.b0.value),
            format!("[{a:.4}, {b:.4}]"),
            format!("{:.3}", f.residual_rms * 1e3),
        ]);
    }
    for (id, why) in &r.failures {
        shots.rows.push(vec![
            id.clone(),
            "-".into(),
            "-".into(),
            "not fitted".into(),
            why.clone(),
            "-".into(),
        ]);
    }
    let section = Section {
        heading: format!("A target not in the paper: {target}, from penfit's own SPH"),
        text: vec![
            format!("{how} Each shot's whole depth-velocity history is fitted for b0 (A0 from Bishop's cavity expansion), then the law forms are compared across speeds, exactly as `penfit refit` does."),
            format!("Recommended law: {}.", r.comparison.reason),
            "Caveat: penfit's SPH is not yet converged in resolution (the depth's observed order is about 0.6) and its at-rest interface stress carries about 3% of numerical scatter (README, SPH section), so these b0 values show the loop working end to end; they are not yet a validated copper law.".into(),
        ],
        plots: vec![(format!("b0-{target}-sph"), chart.render())],
        tables: vec![shots, super::build::comparison_table(&r.comparison, &best)],
    };
    Ok((section, set.files))
}
