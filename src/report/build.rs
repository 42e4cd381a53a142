//! The main job: the whole chain on the shipped data, assembled into a
//! report, one section after another (`sections/`).

use std::path::PathBuf;

use super::sections;
use super::{Report, ReportConfig, ReportError};
use crate::data::{load, Dataset, FileInfo, LoadOptions, Problem};
use crate::fit::ShotFitOptions;

/// What the report is made from.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The folder holding shaw2012/, forrestal1988/ and synthetic/.
    pub data_dir: PathBuf,
    /// The SPH bands' projectile, speeds and input scatter (its first
    /// `[[projectile]]`; the flat 3.6 g, 6.4 mm projectile at 0.5-2.5 km/s
    /// with no scatter if it has none), the samples and the seed.
    pub config: ReportConfig,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            data_dir: PathBuf::from("data"),
            config: ReportConfig::default(),
        }
    }
}

impl ReportOptions {
    /// The shipped report: the data under `data_dir`, with the config in
    /// `data_dir/report.toml`.
    ///
    /// # Errors
    /// [`ReportError::Config`] if that file cannot be read or is not a
    /// valid config.
    pub fn shipped(data_dir: PathBuf) -> Result<Self, ReportError> {
        let config = ReportConfig::from_file(&data_dir.join("report.toml"))?;
        Ok(ReportOptions { data_dir, config })
    }
}

/// How data/sph/copper-ofhc_* were made (docs/sph.md).
const COPPER_HOW: &str = "The 3.6 g, 6.4 mm flat-nosed projectile of Shaw's Table 3 into OFHC copper (data/targets.csv; Mie-Gruneisen constants in data/sph_eos.csv) at 0.5 to 2.5 km/s, 0.4 mm spacing in a 20 x 40 mm target with absorbing walls: `penfit sph sweep --targets copper-ofhc --speeds 0.5:2.5:0.5km/s --mass 3.6g --diameter 6.4mm --spacing 0.4mm --target-radius 20mm --target-depth 40mm --out cu`, then `penfit sph merge cu --name copper-ofhc` with the defaults: velocity Verlet at CFL 0.4, a 1.5 GPa tension cutoff, artificial stress 0.15 and the hoop terms whole up to the axis (the midpoint rule at CFL 0.3 gives depths within 0.8% of these). The 2.5 km/s shot stops 7 mm above the target's bottom. The loader warns that the histories' initial slopes are 17-23% below the impact speed from 1 to 2.5 km/s: the flat face's impact shock slows the projectile within the first microsecond, which the rigid model does not describe.";

/// The shipped data sets the report reads.
struct Shipped {
    /// Shaw's Table 3 SPH shots.
    sph: Dataset,
    /// Forrestal et al.'s (1988) 21 experiments.
    exp: Dataset,
    /// The synthetic shots and histories.
    syn: Dataset,
}

impl Shipped {
    /// Reads the three data sets under `d`.
    fn load(d: &std::path::Path) -> Result<Self, ReportError> {
        let lo = LoadOptions::default();
        fn fail(what: &'static str) -> impl Fn(Vec<Problem>) -> ReportError {
            move |problems| ReportError::Data {
                what: Some(what),
                problems,
            }
        }
        let (sph, _) = load(&[d.join("shaw2012/flat_sph_shots.csv")], &lo).map_err(fail("SPH data"))?;
        let (exp, _) = load(&[d.join("forrestal1988/shots.csv")], &lo).map_err(fail("experiments"))?;
        let (syn, _) = load(
            &[
                d.join("synthetic/synthetic_shots.csv"),
                d.join("synthetic/synthetic_histories.csv"),
            ],
            &lo,
        )
        .map_err(fail("synthetic data"))?;
        Ok(Shipped { sph, exp, syn })
    }
}

/// Builds the report. Returns it with the data files read (for provenance).
///
/// # Errors
/// [`ReportError::Data`] if the shipped data cannot be read, or the error
/// of the step of the chain that fails.
pub fn build(options: &ReportOptions) -> Result<(Report, Vec<FileInfo>), ReportError> {
    let d = &options.data_dir;
    let Shipped { sph, exp, syn } = Shipped::load(d)?;
    let mut files: Vec<_> = sph.files.iter().chain(&exp.files).chain(&syn.files).cloned().collect();
    let mut report = Report {
        title: "penfit report: b0 refit, confidence bands and model comparison".into(),
        sections: vec![],
    };
    let mut bounded_laws = Vec::new();
    let mut notes = Vec::new();
    for target_name in ["aluminium-1", "aluminium-2"] {
        let t = sections::sph_target::sections(&sph, target_name, options)?;
        report.sections.push(t.b0);
        report.sections.push(t.bands);
        bounded_laws.extend(t.bounded);
        notes.extend(t.notes);
    }
    report.sections.push(sections::experiments::section(
        &exp,
        options.config.samples,
        options.config.seed,
    )?);
    report.sections.push(sections::calibration::section(&exp)?);
    let (copper, copper_files) = sections::new_target::section(d, "copper-ofhc", "copper-ofhc", COPPER_HOW)?;
    files.extend(copper_files);
    report.sections.push(copper);
    report
        .sections
        .push(sections::depth_time::section(d, &syn, &ShotFitOptions::default())?);
    report
        .sections
        .push(sections::comparison::section(&sph, &exp, &bounded_laws));
    report.sections.push(sections::speed::section(&sph)?);
    report.sections.push(sections::provenance::section(
        &files,
        options.config.seed,
        options.config.samples,
        notes,
    ));
    Ok((report, files))
}
