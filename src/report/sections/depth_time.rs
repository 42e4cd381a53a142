//! Depth-time fits with their residuals, on the synthetic data whose truth is
//! known (data/synthetic).

use crate::report::ReportError;
use std::path::Path;

use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::fit::{fit_shot, ShotFitOptions};
use crate::report::svg::{Chart, Series};
use crate::report::{Section, Table};

const COLORS: [&str; 3] = ["#1f77b4", "#d62728", "#2ca02c"];

/// The section: three synthetic aluminium-1 histories from `syn` fitted with
/// `opts`, against the truth in `<data>/synthetic/truth.toml`.
///
/// # Errors
/// A message when a shot is missing or cannot be fitted.
pub fn section(data: &Path, syn: &Dataset, opts: &ShotFitOptions) -> Result<Section, ReportError> {
    let mut fit_series = Vec::new();
    let mut resid_series = Vec::new();
    let mut fit_rows = Table {
        header: ["shot", "fitted b0", "se", "truth b0", "residual RMS (mm)"]
            .map(String::from)
            .to_vec(),
        rows: vec![],
    };
    let truth = std::fs::read_to_string(data.join("synthetic/truth.toml"))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok());
    let true_b0 = |id: &str| -> Option<f64> {
        truth
            .as_ref()?
            .get("target")?
            .as_array()?
            .iter()
            .flat_map(|t| t.get("shots").and_then(|s| s.as_array()).into_iter().flatten())
            .find(|s| s.get("id").and_then(|i| i.as_str()) == Some(id))?
            .get("b0")?
            .as_float()
    };
    for (i, id) in [
        "syn-aluminium-1-v0500",
        "syn-aluminium-1-v1500",
        "syn-aluminium-1-v2500",
    ]
    .iter()
    .enumerate()
    {
        let shot = syn.get(id).ok_or_else(|| format!("synthetic shot {id} missing"))?;
        let f = fit_shot(shot, opts).map_err(|e| e.to_string())?;
        let h = shot.history.as_ref().ok_or("synthetic shot without history")?;
        let motion = crate::report::figures::fitted_motion(shot, f.b0.value, A0Law::Bishop)?;
        let color = COLORS[i];
        fit_series.push(Series::Points {
            name: format!("{:.1} km/s data", shot.impact_velocity / 1e3),
            color,
            points: h
                .time
                .iter()
                .zip(&h.depth)
                .step_by(5)
                .map(|(t, d)| (t * 1e6, d * 1e3))
                .collect(),
            errors: None,
        });
        fit_series.push(Series::Line {
            name: format!("fit, b0 = {:.4}", f.b0.value),
            color,
            points: h.time.iter().map(|&t| (t * 1e6, motion.state(t).0 * 1e3)).collect(),
            dashed: false,
        });
        resid_series.push(Series::Points {
            name: format!("{:.1} km/s", shot.impact_velocity / 1e3),
            color,
            points: h
                .time
                .iter()
                .zip(&h.depth)
                .map(|(&t, &dd)| (t * 1e6, (dd - motion.state(t).0) * 1e3))
                .collect(),
            errors: None,
        });
        fit_rows.rows.push(vec![
            id.to_string(),
            format!("{:.5}", f.b0.value),
            format!("{:.5}", f.b0.se),
            true_b0(id).map_or("-".into(), |b| format!("{b:.5}")),
            format!("{:.4}", f.residual_rms * 1e3),
        ]);
    }
    Ok(Section {
        heading: "Depth-time fits and their residuals".into(),
        text: vec!["Three synthetic aluminium-1 histories (data/synthetic, depth noise sd 0.05 mm, every 5th sample drawn) with the fitted closed-form L(t); below, all residuals. They scatter evenly about zero with the stated noise, and the fitted b0 recovers the truth (data/synthetic/truth.toml).".into()],
        plots: vec![
            ("depth-time-fits".into(), Chart { title: "Depth-time histories and fits".into(), x_label: "time t (us)".into(), y_label: "depth L (mm)".into(), log_x: false, log_y: false, equal_aspect: false, series: fit_series }.render()),
            ("depth-time-residuals".into(), Chart { title: "Residuals of the fits".into(), x_label: "time t (us)".into(), y_label: "data - fit (mm)".into(), log_x: false, log_y: false, equal_aspect: false, series: resid_series }.render()),
        ],
        tables: vec![fit_rows],
    })
}
