//! The loop closed for a target that is not in the paper: b0 refitted from
//! penfit's own SPH shots (data/sph/, made by `penfit sph sweep`), per shot and
//! then across speeds, as `penfit refit` does it.

use crate::report::ReportError;
use std::path::Path;

use crate::cavity::A0Law;
use crate::data::{load, FileInfo, LoadOptions, Shot};
use crate::fit::{calibrate, observations, refit, DepthLawOptions, SelectionRule, ShotFitOptions, DEFAULT_FORMS};
use crate::report::crater_chart;
use crate::report::svg::{Chart, Series};
use crate::report::{Section, Table};
use crate::sph::snapshot::FinalState;

/// The section for `target` from `<data>/sph/<stem>_shots.csv` and
/// `_histories.csv`; `how` says how the shots were made (command, spacing).
/// If the fastest shot's final state is there too
/// (`<data>/sph/<shot id>_snapshot.csv`, as `sph run` writes it), the section
/// draws its crater.
///
/// # Errors
/// A message when the files cannot be loaded, a snapshot that is there cannot
/// be read, or no law can be fitted.
pub fn section(data: &Path, stem: &str, target: &str, how: &str) -> Result<(Section, Vec<FileInfo>), ReportError> {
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
    let of_target: Vec<_> = set.shots.iter().filter(|s| s.target.name() == target).collect();
    let (obs, _) = observations(&of_target, &r.shots, A0Law::Bishop);
    let cal = calibrate(
        &obs,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::DEFAULT,
    );
    let lo = r.points.iter().map(|p| p.v0).fold(f64::INFINITY, f64::min);
    let hi = r.points.iter().map(|p| p.v0).fold(0.0, f64::max);
    let speeds: Vec<f64> = (0..=40).map(|i| lo + (hi - lo) * f64::from(i) / 40.0).collect();
    let chart = Chart {
        title: format!("b0 against impact speed, {target} (penfit SPH)"),
        x_label: "impact speed v0 (km/s)".into(),
        y_label: "b0 (dimensionless)".into(),
        log_x: false,
        log_y: false,
        equal_aspect: false,
        series: vec![
            crate::report::figures::band_series(&best, &speeds, "#1f77b4"),
            Series::Line {
                name: format!("fitted {} (chosen)", best.form.label()),
                color: "#1f77b4",
                points: speeds.iter().map(|&v| (v / 1e3, best.eval(v))).collect(),
                dashed: false,
            },
            crate::report::figures::per_shot_points(&r, "per-shot b0 (SPH histories)"),
        ],
    };
    let mut chart = chart;
    if let Some(f) = cal.best() {
        chart.series.insert(
            1,
            Series::Line {
                name: format!("calibrated {} (chosen by cross-validation)", f.law.form.label()),
                color: "#d62728",
                points: speeds.iter().map(|&v| (v / 1e3, f.law.eval(v))).collect(),
                dashed: false,
            },
        );
    }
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
    let mut plots = vec![(format!("b0-{target}-sph"), chart.render())];
    let mut crater_text = None;
    if let Some(fastest) = set
        .shots
        .iter()
        .max_by(|a, b| a.impact_velocity.total_cmp(&b.impact_velocity))
    {
        let path = data.join(format!("sph/{}_snapshot.csv", fastest.id));
        if path.exists() {
            plots.push((format!("crater-{}", fastest.id), crater(fastest, &path, target)?));
            crater_text = Some(format!(
                "The crater of the fastest shot, {} at {:.1} km/s, from its final state ({}, which `sph run` and `sph sweep` write beside each shot): the particles within three diameters of the axis, banded by plastic strain, and the projectile at its final depth.",
                fastest.id,
                fastest.impact_velocity / 1e3,
                path.display()
            ));
        }
    }
    let mut text = vec![
            format!("{how} Each shot's whole depth-velocity history is fitted for b0 (A0 from Bishop's cavity expansion), then the law forms are compared across speeds, exactly as `penfit refit` does."),
            format!(
                "Law calibrated on the shots' final depths with its model error, chosen by leave-one-nose-out cross-validation, which on shots of one nose is leave-one-out (the rule the selection study supports, docs/validation.md): {}. The weights below say how sure the choice is.",
                cal.reason
            ),
            "Caveat: penfit's SPH is not converged in resolution: its flat face pushes on a disc about 1.2 spacings wider than the nose, so at 0.4 mm these depths are short of the converged model's (docs/sph.md, Convergence), and its at-rest interface stress carries about 3% of numerical scatter. These b0 values show the loop working end to end; they are not yet a validated copper law.".into(),
        ];
    text.extend(crater_text);
    let section = Section {
        heading: format!("A target not in the paper: {target}, from penfit's own SPH"),
        text,
        plots,
        tables: vec![shots, super::calibration::forms_table(&cal)],
    };
    Ok((section, set.files))
}

/// The crater chart (SVG) of `shot` from its snapshot at `path`.
fn crater(shot: &Shot, path: &Path, target: &str) -> Result<String, ReportError> {
    let state = FinalState::read_csv(path).map_err(|p| {
        let problem = p.to_string();
        format!("SPH snapshot of {target}: {}", problem.trim_start_matches("error: "))
    })?;
    let diameter = shot.projectile.diameter();
    let depth = shot.final_depth.as_ref().map_or(0.0, |o| o.value);
    let title = format!(
        "crater, {target} at {:.1} km/s: final state by plastic strain (penfit SPH)",
        shot.impact_velocity / 1e3
    );
    let chart = crater_chart(&state, depth, diameter, shot.projectile.nose(), &title)
        .map_err(|e| format!("{}: {e}", shot.id))?;
    Ok(chart.render())
}
