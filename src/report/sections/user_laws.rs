//! A report on the user's data: the shots, b0 per shot and across speeds,
//! the law forms calibrated on final depths with their weights, and the
//! constant b0 against the velocity-dependent laws.

use crate::data::{Dataset, Shot};
use crate::fit::{Calibration, LawForm, Refit};
use crate::report::figures::{band_series, grid, per_shot_points};
use crate::report::svg::{Chart, Series};
use crate::report::{Section, Table};

/// The quantities of the data table: (column base, heading, the unit the
/// table prints, the value in SI).
type Quantity<'a> = (
    &'static str,
    &'static str,
    &'static str,
    &'a dyn Fn(&Shot) -> Option<f64>,
);

/// The data section: what the files hold for `target`. Masses, diameters,
/// speeds and depths are printed in g, mm and km/s, and again in the unit
/// of the shots table's column where that is not metric (gr, in, ft/s).
pub(crate) fn data_section(set: &Dataset, shots: &[&Shot], target: &str) -> Section {
    let mass = |s: &Shot| Some(s.projectile.mass());
    let diameter = |s: &Shot| Some(s.projectile.diameter());
    let speed = |s: &Shot| Some(s.impact_velocity);
    let depth = |s: &Shot| s.final_depth.map(|o| o.value);
    let quantities: [Quantity; 4] = [
        ("mass", "mass", "g", &mass),
        ("diameter", "D0", "mm", &diameter),
        ("impact_velocity", "v0", "km/s", &speed),
        ("final_depth", "Lf", "mm", &depth),
    ];
    let table_file = set.files.iter().find(|f| f.kind == crate::data::TableKind::Shots);
    let given = |base: &str, shown: &str| {
        table_file
            .and_then(|f| f.unit_of(base))
            .filter(|u| u.symbol != shown && !u.is_metric())
    };
    let mut header = vec!["shot".to_string(), "source".into(), "nose".into()];
    for (base, name, unit, _) in &quantities {
        header.push(format!("{name} ({unit})"));
        if let Some(u) = given(base, unit) {
            header.push(format!("{name} ({}, as given)", u.symbol));
        }
    }
    header.push("history samples".into());
    let mut t = Table { header, rows: vec![] };
    for s in shots {
        let mut row = vec![
            s.id.clone(),
            s.source.label().to_string(),
            s.projectile.nose().describe(),
        ];
        for (base, _, unit, value) in &quantities {
            let shown = crate::units::lookup(unit).map_or(1.0, |u| u.from_si(1.0));
            let decimals = if matches!(*unit, "km/s" | "g") { 3 } else { 2 };
            row.push(value(s).map_or("-".into(), |v| format!("{:.*}", decimals, v * shown)));
            if let Some(u) = given(base, unit) {
                row.push(value(s).map_or("-".into(), |v| crate::units::compact(round_to(u.from_si(v), 6))));
            }
        }
        row.push(s.history.as_ref().map_or("-".into(), |h| h.len().to_string()));
        t.rows.push(row);
    }
    let histories = shots.iter().filter(|s| s.history.is_some()).count();
    let others = set.shots.len() - shots.len();
    let mut text = vec![format!(
        "{} shots on {target} from {} file(s): {} with a depth-time history, {} with a measured final depth.",
        shots.len(),
        set.files.len(),
        histories,
        shots.iter().filter(|s| s.final_depth.is_some()).count()
    )];
    if others > 0 {
        text.push(format!(
            "{others} shots on other targets are in the files and left out."
        ));
    }
    Section {
        heading: format!("The data: {target}"),
        text,
        plots: vec![],
        tables: vec![t],
    }
}

/// The b0 section: per-shot b0 with intervals, the law fitted to them, the
/// law calibrated on final depths, and every calibrated form's scores.
pub(crate) fn b0_section(r: &Refit, cal: &Calibration, target: &str) -> Section {
    let mut text = Vec::new();
    let mut plots = Vec::new();
    if r.shots.is_empty() {
        text.push("No shot could be fitted for b0 (each shot's reason is in the table).".into());
    } else {
        let lo = r.points.iter().map(|p| p.v0).fold(f64::INFINITY, f64::min);
        let hi = r.points.iter().map(|p| p.v0).fold(0.0, f64::max);
        let speeds = grid(lo, hi.max(lo + 1.0), 40);
        let mut series = Vec::new();
        if let Some(best) = r.comparison.best() {
            series.push(band_series(best, &speeds, "#1f77b4"));
            series.push(Series::Line {
                name: format!("{} fitted to the per-shot b0", best.form.label()),
                color: "#1f77b4",
                points: speeds.iter().map(|&v| (v / 1e3, best.eval(v))).collect(),
                dashed: false,
            });
            text.push(format!(
                "Across speeds, the per-shot b0 are best described by {}: {}.",
                best.form.label(),
                r.comparison.reason
            ));
        }
        if let Some(f) = cal.best() {
            series.push(Series::Line {
                name: format!("{} calibrated on final depths", f.law.form.label()),
                color: "#d62728",
                points: speeds.iter().map(|&v| (v / 1e3, f.law.eval(v))).collect(),
                dashed: false,
            });
        }
        series.push(per_shot_points(r, "per-shot b0 (95% interval)"));
        let chart = Chart {
            title: format!("b0 against impact speed, {target}"),
            x_label: "impact speed v0 (km/s)".into(),
            y_label: "b0 (dimensionless)".into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series,
        };
        plots.push(("b0".to_string(), chart.render()));
    }
    text.push(match cal.best() {
        Some(f) => format!(
            "The law calibrated on the final depths, with its model error: {} ({}). The band in the b0 plot is a confidence band (the fitted law's coefficients only); the Lf section gives both bands.",
            f.law.form.label(),
            cal.reason
        ),
        None => format!("No law could be calibrated on the final depths: {}.", cal.reason),
    });
    text.extend(constant_against_laws(cal));
    let mut shots = Table {
        header: ["shot", "v0 (km/s)", "data fitted", "b0", "95% interval", "residual RMS"]
            .map(String::from)
            .to_vec(),
        rows: vec![],
    };
    for f in &r.shots {
        let (a, b) = f.b0.best_interval();
        let rms = match f.residual_quantity {
            crate::units::Quantity::Velocity => format!("{:.2} m/s", f.residual_rms),
            _ => format!("{:.4} mm", f.residual_rms * 1e3),
        };
        shots.rows.push(vec![
            f.shot_id.clone(),
            format!("{:.3}", f.v0 / 1e3),
            f.data.to_string(),
            format!("{:.4}", f.b0.value),
            format!("[{a:.4}, {b:.4}]"),
            rms,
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
    Section {
        heading: format!("b0 per shot and across speeds: {target}"),
        text,
        plots,
        tables: vec![shots, super::calibration::forms_table(cal)],
    }
}

/// The constant b0 against the velocity-dependent forms, by the selection
/// rule's weights and the held-out scores.
fn constant_against_laws(cal: &Calibration) -> Option<String> {
    let i = cal.forms.iter().position(|f| f.form == LawForm::Constant)?;
    let c = &cal.forms[i];
    let w_varying: f64 = (0..cal.forms.len()).filter(|&k| k != i).map(|k| cal.weights[k]).sum();
    Some(match (&c.fit, cal.chosen) {
        (Err(e), _) => format!("The constant b0 could not be calibrated: {e}."),
        (Ok(_), Some(k)) if k == i => format!(
            "Constant against velocity-dependent: the constant b0 is chosen (weight {:.0}%; the velocity-dependent forms together {:.0}%), so these data do not show b0 changing with the impact speed.",
            100.0 * cal.weights[i],
            100.0 * w_varying
        ),
        (Ok(_), _) => format!(
            "Constant against velocity-dependent: the constant b0 has weight {:.0}% and the velocity-dependent forms together {:.0}%; its leave-one-out elpd is {:.2} against the chosen form's {:.2}.",
            100.0 * cal.weights[i],
            100.0 * w_varying,
            c.elpd_loo,
            cal.chosen.map_or(f64::NAN, |k| cal.forms[k].elpd_loo)
        ),
    })
}

/// `v` to `digits` significant digits (for a value given in another unit and
/// converted back, which carries the conversion's last-digit noise).
fn round_to(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}
