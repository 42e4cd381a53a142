//! The whole refit chain for one target: per-shot fits, then every law form,
//! then the recommendation; and how a published law sits in the fitted band.

use super::law::{B0Point, LawFit, LawForm};
use super::select::{compare_laws, Comparison};
use super::shot::{fit_shot, ShotFit, ShotFitOptions};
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
/// A message when the data hold several targets and none was named, or no
/// shot of the target is in the data.
pub fn refit(
    data: &Dataset,
    target_name: Option<&str>,
    options: &ShotFitOptions,
    forms: &[LawForm],
) -> Result<Refit, String> {
    let mut names: Vec<&str> = data.shots.iter().map(|s| s.target.name()).collect();
    names.sort_unstable();
    names.dedup();
    let name = match (target_name, names.as_slice()) {
        (Some(n), _) => n.to_string(),
        (None, [one]) => one.to_string(),
        (None, []) => return Err("the data hold no shots".into()),
        (None, many) => {
            return Err(format!(
                "the data hold shots on {} targets ({}); name one of them",
                many.len(),
                many.join(", ")
            ))
        }
    };
    let shots: Vec<_> = data
        .shots
        .iter()
        .filter(|s| s.target.name().eq_ignore_ascii_case(&name))
        .collect();
    let Some(first) = shots.first() else {
        return Err(format!(
            "no shot in the data is on target '{name}' (targets present: {})",
            names.join(", ")
        ));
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
