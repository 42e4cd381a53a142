//! The whole refit chain for one target: per-shot fits, then every law form,
//! then the recommendation; and how a published law sits in the fitted band.

use super::law::{B0Point, LawFit, LawForm};
use super::select::{compare_laws, Comparison};
use super::shot::{fit_shot, ShotFit, ShotFitOptions};
use super::FitError;
use crate::b0::B0Law;
use crate::data::Dataset;
use crate::target::Target;

/// The forms tried by default: constant, linear, quadratic, cubic, quartic and
/// bounded (each only if the data allow it).
pub const DEFAULT_FORMS: [LawForm; 6] = [
    LawForm::Constant,
    LawForm::Polynomial(1),
    LawForm::Polynomial(2),
    LawForm::Polynomial(3),
    LawForm::Polynomial(4),
    LawForm::Bounded,
];

/// What a refit produced.
#[derive(Debug, Clone)]
pub struct Refit {
    /// The target.
    pub target: Target,
    /// Successful per-shot fits.
    pub shots: Vec<ShotFit>,
    /// Shots that could not be fitted, and why.
    pub failures: Vec<(String, String)>,
    /// The per-shot b0 points.
    pub points: Vec<B0Point>,
    /// The law comparison.
    pub comparison: Comparison,
}

/// Runs the chain on the shots of `target_name` in `data` (all shots when None
/// and the data hold one target).
///
/// # Errors
/// [`FitError::NoShots`], [`FitError::SeveralTargets`] when the data hold
/// several targets and none was named, or [`FitError::TargetAbsent`].
pub fn refit(
    data: &Dataset,
    target_name: Option<&str>,
    options: &ShotFitOptions,
    forms: &[LawForm],
) -> Result<Refit, FitError> {
    let name = pick_target(data, target_name)?;
    let shots: Vec<_> = data
        .shots
        .iter()
        .filter(|s| s.target.name().eq_ignore_ascii_case(&name))
        .collect();
    let Some(first) = shots.first() else {
        return Err(FitError::NoShots);
    };
    let target = first.target.clone();
    let mut fits = Vec::new();
    let mut failures = Vec::new();
    for shot in shots {
        match fit_shot(shot, options) {
            Ok(f) => fits.push(f),
            Err(e) => failures.push((shot.id.clone(), e.to_string())),
        }
    }
    let points: Vec<B0Point> = fits
        .iter()
        .map(|f| B0Point {
            shot_id: f.shot_id.clone(),
            v0: f.v0,
            b0: f.b0.value,
            se: Some(f.b0.se),
        })
        .collect();
    let comparison = compare_laws(&points, forms, options.level);
    Ok(Refit {
        target,
        shots: fits,
        failures,
        points,
        comparison,
    })
}

/// The target named, as the data spell it, or the data's only one.
///
/// # Errors
/// [`FitError::NoShots`], [`FitError::SeveralTargets`] when none is named
/// and the data hold several, or [`FitError::TargetAbsent`].
pub fn pick_target(data: &Dataset, target_name: Option<&str>) -> Result<String, FitError> {
    let mut names: Vec<&str> = data.shots.iter().map(|s| s.target.name()).collect();
    names.sort_unstable();
    names.dedup();
    let present = || names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
    match (target_name, names.as_slice()) {
        (Some(t), _) => names
            .iter()
            .find(|n| n.eq_ignore_ascii_case(t))
            .map(|n| n.to_string())
            .ok_or_else(|| FitError::TargetAbsent {
                target: t.to_string(),
                present: present(),
            }),
        (None, [one]) => Ok(one.to_string()),
        (None, []) => Err(FitError::NoShots),
        (None, _) => Err(FitError::SeveralTargets { targets: present() }),
    }
}

/// A published law against a fitted band, speed by speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandCheck {
    /// Speed (m/s).
    pub v0: f64,
    /// The published law's b0.
    pub law_b0: f64,
    /// The fitted b0.
    pub fitted: f64,
    /// The fitted confidence band.
    pub band: (f64, f64),
}

impl BandCheck {
    /// Whether the published value lies inside the band.
    pub fn inside(&self) -> bool {
        self.law_b0 >= self.band.0 && self.law_b0 <= self.band.1
    }
}

/// Evaluates `law` (a law of the impact speed) and the fit's band at `speeds`.
pub fn check_against(fit: &LawFit, law: &B0Law, speeds: &[f64]) -> Vec<BandCheck> {
    let law_b0 = |v: f64| match law {
        B0Law::Constant(c) => c.value(),
        B0Law::Polynomial(p) => p.eval(v),
        B0Law::Bounded(b) => b.eval(v),
        B0Law::MasriDurban(_) => f64::NAN,
    };
    speeds
        .iter()
        .map(|&v| BandCheck {
            v0: v,
            law_b0: law_b0(v),
            fitted: fit.eval(v),
            band: fit.band(v),
        })
        .collect()
}
