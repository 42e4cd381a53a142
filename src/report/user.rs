//! The report on the user's own data: the same page as the shipped-data
//! report, for any shots and histories. The data decide which sections
//! appear; a section that cannot be made says why in one line.

use std::path::PathBuf;

use super::config::ReportConfig;
use super::sections::{provenance, speed, user_bands, user_coverage, user_histories, user_laws};
use super::{Report, ReportError};
use crate::cavity::A0Law;
use crate::data::{load, Dataset, FileInfo, LoadOptions, Shot};
use crate::fit::artifact::Artifact;
use crate::fit::{calibrate, observations, refit, DepthLawOptions, SelectionRule, ShotFitOptions, DEFAULT_FORMS};

/// Builds the report on the shots of `target` in `paths` (the only target
/// in the data when None), read with `load_options` (the target presets the
/// files may name). Returns it with the files read and the target's
/// name as the data spell it.
///
/// # Errors
/// [`ReportError::Data`] when the files do not load (every problem, with
/// file, row and column), [`ReportError::Fit`] when the target is not in
/// them, or the error of the step of the chain that fails.
pub fn build_for_data(
    paths: &[PathBuf],
    target: Option<&str>,
    config: &ReportConfig,
    load_options: &LoadOptions,
) -> Result<(Report, Vec<FileInfo>, String), ReportError> {
    let (set, problems) = load(paths, load_options).map_err(|problems| ReportError::Data { what: None, problems })?;
    let target = crate::fit::pick_target(&set, target)?;
    let shots: Vec<&Shot> = set
        .shots
        .iter()
        .filter(|s| s.target.name().eq_ignore_ascii_case(&target))
        .collect();
    let options = ShotFitOptions::default();
    let r = refit(&set, Some(&target), &options, &DEFAULT_FORMS)?;
    let (obs, skipped) = observations(&shots, &r.shots, A0Law::Bishop);
    let cal = calibrate(
        &obs,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::DEFAULT,
    );
    let artifact = match cal.best() {
        Some(fit) => Some(Artifact::calibrated(
            &format!("{target}-report"),
            &r,
            &cal,
            fit,
            A0Law::Bishop,
            "bishop",
            &set.files,
        )?),
        None => None,
    };
    let files_arg = paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let one = Dataset {
        shots: vec![shots[0].clone()],
        files: vec![],
    };
    let mut notes: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
    notes.extend(
        skipped
            .iter()
            .map(|(id, why)| format!("shot '{id}' has no final depth for the calibration: {why}")),
    );
    let mut report = Report {
        title: format!("penfit report: {target}, b0 refit, bands and model comparison"),
        sections: vec![
            user_laws::data_section(&set, &shots, &target),
            user_laws::b0_section(&r, &cal, &target),
            user_bands::section(artifact.as_ref(), &cal, &shots, &obs, config)?,
            user_histories::section(&r, &shots, &options)?,
            user_coverage::section(&obs, &files_arg),
            speed::section(&one)?,
            provenance::section(&set.files, config.seed, config.samples, notes),
        ],
    };
    // The plots go beside the shipped report's, so each name carries the target.
    for s in &mut report.sections {
        for (stem, _) in &mut s.plots {
            *stem = format!("{target}-{stem}");
        }
    }
    Ok((report, set.files, target))
}
