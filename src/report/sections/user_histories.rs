//! A report on the user's data: each history with its fitted closed-form
//! depth L(t) and the residuals, six shots to a chart.

use crate::data::Shot;
use crate::fit::{Refit, ShotFitOptions};
use crate::report::figures::{fitted_motion, COLORS};
use crate::report::svg::{Chart, Series};
use crate::report::ReportError;
use crate::report::Section;

/// Shots per chart: more lines than this cannot be told apart.
const PER_CHART: usize = 6;

/// At most this many charts; the table of the b0 section lists every shot.
const MAX_CHARTS: usize = 40;

/// The most points of a history's fitted line and residuals drawn.
const MAX_POINTS: usize = 100;

/// The section: every shot of `shots` that has a history and a fit in `r`.
pub(crate) fn section(r: &Refit, shots: &[&Shot], options: &ShotFitOptions) -> Result<Section, ReportError> {
    let heading = "Depth-time fits and their residuals".to_string();
    let fitted: Vec<(&Shot, f64)> = shots
        .iter()
        .filter(|s| s.history.is_some())
        .filter_map(|s| {
            let f = r.shots.iter().find(|f| f.shot_id == s.id && f.data == "history")?;
            Some((*s, f.b0.value))
        })
        .collect();
    if fitted.is_empty() {
        return Ok(Section {
            heading,
            text: vec!["Not made: no shot of the data has a fitted depth-time history.".into()],
            ..Default::default()
        });
    }
    let mut plots = Vec::new();
    for (c, group) in fitted.chunks(PER_CHART).take(MAX_CHARTS).enumerate() {
        let (mut fits, mut residuals) = (Vec::new(), Vec::new());
        for (i, (shot, b0)) in group.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let motion = fitted_motion(shot, *b0, options.a0)?;
            let h = shot.history.as_ref().ok_or("a history vanished")?;
            let stride = (h.len() / 40).max(1);
            fits.push(Series::Points {
                name: format!("{} data", shot.id),
                color,
                points: h
                    .time
                    .iter()
                    .zip(&h.depth)
                    .step_by(stride)
                    .map(|(t, d)| (t * 1e6, d * 1e3))
                    .collect(),
                errors: None,
            });
            // The fit's line and the residuals at most every hundredth
            // sample (and the last): the page stays small with many shots.
            let fine = (h.len() / MAX_POINTS).max(1);
            let thinned = |k: usize| k % fine == 0 || k + 1 == h.len();
            fits.push(Series::Line {
                name: format!("fit, b0 = {b0:.4}"),
                color,
                points: h
                    .time
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| thinned(*k))
                    .map(|(_, &t)| (t * 1e6, motion.state(t).0 * 1e3))
                    .collect(),
                dashed: false,
            });
            residuals.push(Series::Points {
                name: shot.id.clone(),
                color,
                points: h
                    .time
                    .iter()
                    .zip(&h.depth)
                    .enumerate()
                    .filter(|(k, _)| thinned(*k))
                    .map(|(_, (&t, &d))| (t * 1e6, (d - motion.state(t).0) * 1e3))
                    .collect(),
                errors: None,
            });
        }
        let chart = |title: String, y: &str, series| Chart {
            title,
            x_label: "time t (us)".into(),
            y_label: y.into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series,
        };
        let part = if fitted.len() > PER_CHART {
            format!(" ({} of {})", c + 1, fitted.len().div_ceil(PER_CHART).min(MAX_CHARTS))
        } else {
            String::new()
        };
        plots.push((
            format!("histories-{}", c + 1),
            chart(format!("Depth-time histories and fits{part}"), "depth L (mm)", fits).render(),
        ));
        plots.push((
            format!("residuals-{}", c + 1),
            chart(format!("Residuals of the fits{part}"), "data - fit (mm)", residuals).render(),
        ));
    }
    let mut text = vec![format!(
        "{} histories, each with the closed-form L(t) at its fitted b0 (A0 from {}); below each, the residuals. They should scatter about zero with the stated noise; a trend means the model misses part of the motion.",
        fitted.len(),
        options.a0.label()
    )];
    if fitted.len() > PER_CHART * MAX_CHARTS {
        text.push(format!(
            "The first {} are drawn; the b0 section's table gives every shot's b0 and residual RMS.",
            PER_CHART * MAX_CHARTS
        ));
    }
    Ok(Section {
        heading,
        text,
        plots,
        tables: vec![],
    })
}
