//! "Calibration against experiments": held-out coverage of the prediction
//! bands on the Forrestal (1988) shots, from `penfit validate`, with the PIT
//! histogram and the paper's model on the same shots beside it.

use crate::b0::LawLibrary;
use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::fit::validate::{validate, GroupBy, Validation, LEVELS};
use crate::fit::{observations, DepthLawOptions, DEFAULT_FORMS};
use crate::report::svg::{Chart, Series};
use crate::report::ReportError;
use crate::report::{Section, Table};
use crate::scene::{PreparedScene, Scene};

/// The summary row of one validation.
/// The header of [`summary_row`]'s table.
pub(crate) fn summary_header() -> Vec<String> {
    let mut header = vec!["held out".to_string(), "shots".to_string()];
    header.extend(LEVELS.iter().map(|l| format!("inside {:.0}% band", 100.0 * l)));
    header.extend(
        [
            "median half-width (95%)",
            "interval score (mm)",
            "bias (mm)",
            "RMSE (mm)",
        ]
        .map(String::from),
    );
    header
}

pub(crate) fn summary_row(label: &str, v: &Validation) -> Vec<String> {
    let mut row = vec![label.to_string(), v.n.to_string()];
    for level in LEVELS {
        let c = v.coverage.get(&format!("{level}")).copied().unwrap_or(f64::NAN);
        row.push(format!("{:.0} of {} ({:.0}%)", c * v.n as f64, v.n, 100.0 * c));
    }
    row.extend([
        format!("{:.1}%", 100.0 * v.median_relative_half_width),
        format!("{:.1}", v.interval_score),
        format!("{:+.2}", v.bias_mm),
        format!("{:.2}", v.rmse_mm),
    ]);
    row
}

/// The PIT histogram as a step line: flat at 1 when the bands are calibrated.
pub(crate) fn pit_chart(v: &Validation) -> Chart {
    let bins = v.pit_histogram.len().max(1) as f64;
    let expected = v.n as f64 / bins;
    let mut steps = Vec::new();
    for (i, &k) in v.pit_histogram.iter().enumerate() {
        let (a, b) = (i as f64 / bins, (i + 1) as f64 / bins);
        steps.push((a, k as f64 / expected));
        steps.push((b, k as f64 / expected));
    }
    Chart {
        title: format!("PIT histogram, leave-one-{}-out, {} held-out shots", v.by, v.n),
        x_label: "PIT, the predictive CDF at the observed depth (dimensionless)".into(),
        y_label: "count / count if calibrated (dimensionless)".into(),
        log_x: false,
        log_y: false,
        equal_aspect: false,
        series: vec![
            Series::Line {
                name: "held-out shots".into(),
                color: "#1f77b4",
                points: steps,
                dashed: false,
            },
            Series::Line {
                name: "calibrated".into(),
                color: "#7f7f7f",
                points: vec![(0.0, 1.0), (1.0, 1.0)],
                dashed: true,
            },
        ],
    }
}

/// RMSE (mm) of the paper's model (Shaw's quartic b0, Bishop A0) on `exp`.
fn paper_rmse(exp: &Dataset) -> Result<f64, ReportError> {
    let quartic = LawLibrary::shipped()
        .resolve("quartic", Some("aluminium-1"))
        .map_err(|e| e.to_string())?;
    let mut ss = 0.0;
    let mut n = 0usize;
    for s in &exp.shots {
        let Some(lf) = s.final_depth else { continue };
        let scene = PreparedScene::new(Scene::new(
            s.target.clone(),
            s.projectile.clone(),
            vec![],
            quartic.clone(),
            A0Law::Bishop,
        ))
        .map_err(|e| e.to_string())?;
        let d = scene
            .depth(s.impact_velocity)
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("{}: the paper's model never stops", s.id))?;
        ss += (d - lf.value).powi(2);
        n += 1;
    }
    Ok(1e3 * (ss / n.max(1) as f64).sqrt())
}

/// The section, from the experiments in `exp`.
///
/// # Errors
/// A message when a validation cannot be made.
pub fn section(exp: &Dataset) -> Result<Section, ReportError> {
    let shots: Vec<_> = exp.shots.iter().collect();
    let (obs, _) = observations(&shots, &[], A0Law::Bishop);
    let options = DepthLawOptions::default();
    let by_nose = validate(
        &obs,
        GroupBy::Nose,
        &DEFAULT_FORMS,
        &options,
        GroupBy::Nose.matching_rule(),
    )
    .map_err(|e| e.to_string())?;
    let by_shot = validate(
        &obs,
        GroupBy::Shot,
        &DEFAULT_FORMS,
        &options,
        GroupBy::Shot.matching_rule(),
    )
    .map_err(|e| e.to_string())?;
    let header = summary_header();
    let summary = Table {
        header,
        rows: std::iter::once(summary_row("one nose at a time", &by_nose))
            .chain(
                by_nose
                    .folds
                    .iter()
                    .map(|f| summary_row(&format!("- the {} shots", f.group), &by_nose.for_group(&f.group))),
            )
            .chain(std::iter::once(summary_row("one shot at a time", &by_shot)))
            .collect(),
    };
    let mut per_shot = Table {
        header: [
            "shot",
            "v0 (m/s)",
            "Lf measured (mm)",
            "predicted (mm)",
            "95% prediction band (mm)",
            "PIT",
            "form chosen without its nose",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![],
    };
    for s in &by_nose.shots {
        let top = s.bands_mm[LEVELS.len() - 1];
        per_shot.rows.push(vec![
            s.shot_id.clone(),
            format!("{:.0}", s.v0_m_s),
            format!("{:.1}", s.observed_mm),
            format!("{:.1}", s.predicted_mm),
            format!("[{:.1}, {:.1}]", top[0], top[1]),
            format!("{:.3}", s.pit),
            s.form.clone(),
        ]);
    }
    let inside = |v: &Validation| (v.coverage.get("0.95").copied().unwrap_or(0.0) * v.n as f64).round();
    let text = vec![
        format!(
            "Each nose of Forrestal, Okajima & Luk (1988) is held out in turn; the law (six forms, chosen by how well each predicts one of those two noses from the other) and its model error are calibrated on the other two noses' final depths, and the held-out shots are predicted with 95% prediction bands: the law's coefficients and its model error together. {} of {} held-out shots fall inside; the median half-width is {:.1}% of the depth. Reproduce with `penfit validate data/forrestal1988/shots.csv --by nose`.",
            inside(&by_nose),
            by_nose.n,
            100.0 * by_nose.median_relative_half_width
        ),
        format!(
            "The paper's model (Shaw's quartic b0 from SPH, not fitted to these shots) has an RMSE of {:.2} mm on the same {} shots. The held-out predictions' RMSE is {:.2} mm; their largest errors: {}. forrestal-ogival-1 lies outside the model: its 44 mm is deeper than the strength term alone allows, so no b0 >= 0 reaches it.",
            paper_rmse(exp)?,
            by_nose.n,
            by_nose.rmse_mm,
            largest_errors(&by_nose, 3)
        ),
        "The PIT histogram is flat when the bands are calibrated; a U shape means bands too narrow, a hump bands too wide.".into(),
    ];
    Ok(Section {
        heading: "Calibration against experiments".into(),
        text,
        plots: vec![("pit-by-nose".into(), pit_chart(&by_nose).render())],
        tables: vec![summary, per_shot],
    })
}

/// The forms calibrated on final depths: model error, scores and weight (from
/// the selection rule's cross-validation); the chosen one marked.
pub(crate) fn forms_table(cal: &crate::fit::Calibration) -> Table {
    let mut t = Table {
        header: [
            "form",
            "model error tau (95%)",
            "AICc",
            "BIC",
            "LOO elpd",
            "leave-one-nose-out elpd",
            "weight",
            "parameters",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![],
    };
    let num = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "-".into() };
    for (i, f) in cal.forms.iter().enumerate() {
        let mark = if Some(i) == cal.chosen { " (chosen)" } else { "" };
        let row = match &f.fit {
            Ok(fit) => vec![
                format!("{}{mark}", f.form.label()),
                fit.model_error.first().map_or("-".into(), |m| {
                    format!("{:.4} [{:.4}, {:.4}]", m.tau, m.interval.0, m.interval.1)
                }),
                num(fit.aicc()),
                num(fit.bic()),
                num(f.elpd_loo),
                num(f.elpd_nose),
                format!("{:.0}%", 100.0 * cal.weights[i]),
                fit.law
                    .names
                    .iter()
                    .zip(&fit.law.parameters)
                    .map(|(n, v)| format!("{n} = {v:.5}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            ],
            Err(e) => vec![
                f.form.label(),
                format!("not fitted: {e}"),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "0%".into(),
                "-".into(),
            ],
        };
        t.rows.push(row);
    }
    t
}

/// The `k` held-out shots with the largest errors, as "id (+x.x mm)".
fn largest_errors(v: &crate::fit::validate::Validation, k: usize) -> String {
    let mut shots: Vec<_> = v.shots.iter().collect();
    shots.sort_by(|a, b| {
        (b.predicted_mm - b.observed_mm)
            .abs()
            .total_cmp(&(a.predicted_mm - a.observed_mm).abs())
    });
    shots
        .iter()
        .take(k)
        .map(|s| format!("{} ({:+.1} mm)", s.shot_id, s.predicted_mm - s.observed_mm))
        .collect::<Vec<_>>()
        .join(", ")
}
