//! A report on the user's data: coverage of the prediction bands on shots
//! the fit did not see, holding out one nose, and one shot, at a time (ten
//! folds of shots above 40).

use crate::fit::validate::{validate, validate_in_folds, GroupBy, Validation};
use crate::fit::{DepthLawOptions, DepthObservation, DEFAULT_FORMS};
use crate::report::sections::calibration::{pit_chart, summary_header, summary_row};
use crate::report::{Section, Table};

/// The most shots held out one at a time; above it, ten folds.
const MAX_ONE_AT_A_TIME: usize = 40;

/// The coverage section for `obs`; `files` is the data's files as a
/// command line gives them (for the reproduction command).
pub(crate) fn section(obs: &[DepthObservation], files: &str) -> Section {
    let heading = "Coverage on shots the fit did not see".to_string();
    let mut noses: Vec<&str> = obs.iter().map(|o| o.nose.as_str()).collect();
    noses.sort_unstable();
    noses.dedup();
    let mut runs: Vec<(&str, String, Validation)> = Vec::new();
    let mut text = Vec::new();
    let options = DepthLawOptions::default();
    if obs.len() > MAX_ONE_AT_A_TIME {
        // Leaving each shot out would refit the chain once per shot.
        let label = "ten folds of shots, every tenth by speed";
        match validate_in_folds(obs, 10, &DEFAULT_FORMS, &options, GroupBy::Shot.matching_rule()) {
            Ok(v) => runs.push((label, "--folds 10".into(), v)),
            Err(e) => text.push(format!("Held out {label}: {e}.")),
        }
    }
    for (label, by, enough) in [
        ("one nose at a time", GroupBy::Nose, noses.len() >= 2),
        ("one shot at a time", GroupBy::Shot, obs.len() >= 4),
    ] {
        if by == GroupBy::Shot && obs.len() > MAX_ONE_AT_A_TIME {
            continue;
        }
        if !enough {
            if !obs.is_empty() {
                text.push(match by {
                    GroupBy::Nose => format!("Not held out {label}: the data hold one nose ({}).", noses.join(", ")),
                    _ => format!(
                        "Not held out {label}: that needs four shots with final depths, and the data hold {}.",
                        obs.len()
                    ),
                });
            }
            continue;
        }
        match validate(obs, by, &DEFAULT_FORMS, &options, by.matching_rule()) {
            Ok(v) => runs.push((label, format!("--by {}", by.label()), v)),
            Err(e) => text.push(format!("Held out {label}: {e}.")),
        }
    }
    if runs.is_empty() && text.is_empty() {
        text.push(format!(
            "Not made: holding shots out needs two noses or four shots with final depths, and these data hold {} nose(s) and {} shot(s).",
            noses.len(),
            obs.len()
        ));
    }
    let mut summary = Table {
        header: summary_header(),
        rows: vec![],
    };
    let mut plots = Vec::new();
    for (label, how, v) in &runs {
        let inside = (v.coverage.get("0.95").copied().unwrap_or(0.0) * v.n as f64).round();
        text.push(format!(
            "Held out {label}: the law (six forms, chosen by the rule that matches the grouping) and its model error are calibrated on the other shots, and each held-out shot is predicted with its 95% prediction band: {inside} of {} fall inside, with a median half-width of {:.1}% of the depth. Reproduce with `penfit validate {files} {how}`.",
            v.n,
            100.0 * v.median_relative_half_width,
        ));
        summary.rows.push(summary_row(label, v));
        plots.push((format!("pit-by-{}", v.by), pit_chart(v).render()));
    }
    if !runs.is_empty() {
        text.push("The PIT histogram is flat when the bands are calibrated; a U shape means bands too narrow, a hump bands too wide.".into());
    }
    Section {
        heading,
        text,
        plots,
        tables: if summary.rows.is_empty() { vec![] } else { vec![summary] },
    }
}
