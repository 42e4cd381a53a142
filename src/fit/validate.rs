//! Leave-one-group-out validation of calibrated laws: how well the prediction
//! bands of shots the fit did not see hold their stated coverage.
//!
//! For each group (a shot, a nose, a source or a target), the whole chain is
//! refitted on the other groups (every form, the selection rule, the model
//! error), and each held-out shot's final depth is predicted with its
//! prediction band. The scores:
//! - coverage of the central 50, 80 and 95% prediction bands;
//! - the PIT value `F(Lf_observed)` of each shot (uniform when calibrated);
//! - the interval score of Gneiting and Raftery (2007), J. Am. Stat. Assoc.
//!   102:359-378, eq. 43: `(u - l) + (2/alpha)(l - y)[y < l] + (2/alpha)(y - u)[y > u]`
//!   for the central (1 - alpha) band, averaged over shots (mm);
//! - sharpness: the median relative half-width `(u - l) / (2 median)` of the 95% band;
//! - bias (mean of predicted minus observed) and RMSE of the median (mm).

use serde::Serialize;

use super::calibration::{calibrate, SelectionRule};
use super::depth_law::{DepthLawOptions, DepthObservation};
use super::law::LawForm;

/// The levels whose coverage is reported.
pub const LEVELS: [f64; 3] = [0.5, 0.8, 0.95];

/// How shots are grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GroupBy {
    /// Each shot alone.
    Shot,
    /// The nose shape.
    Nose,
    /// The data source.
    Source,
    /// The target.
    Target,
}

impl GroupBy {
    /// Name as printed and parsed.
    pub fn label(self) -> &'static str {
        match self {
            GroupBy::Shot => "shot",
            GroupBy::Nose => "nose",
            GroupBy::Source => "source",
            GroupBy::Target => "target",
        }
    }

    /// Parses `shot`, `nose`, `source` or `target`.
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "shot" => Some(GroupBy::Shot),
            "nose" => Some(GroupBy::Nose),
            "source" => Some(GroupBy::Source),
            "target" => Some(GroupBy::Target),
            _ => None,
        }
    }

    /// The selection rule whose cross-validation asks what this grouping
    /// asks: a new nose for [`GroupBy::Nose`] ([`SelectionRule::LooNose`]),
    /// a new shot otherwise ([`SelectionRule::Loo`]).
    pub fn matching_rule(self) -> SelectionRule {
        match self {
            GroupBy::Nose => SelectionRule::LooNose,
            _ => SelectionRule::Loo,
        }
    }

    fn key(self, o: &DepthObservation) -> String {
        match self {
            GroupBy::Shot => o.shot_id.clone(),
            GroupBy::Nose => o.nose.clone(),
            GroupBy::Source => o.source.label().to_string(),
            GroupBy::Target => o.target.clone(),
        }
    }
}

/// One held-out shot's prediction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldOut {
    /// The shot.
    pub shot_id: String,
    /// Its group.
    pub group: String,
    /// Impact speed (m/s).
    pub v0_m_s: f64,
    /// Observed final depth (mm).
    pub observed_mm: f64,
    /// Predicted median (mm).
    pub predicted_mm: f64,
    /// The prediction band at each of [`LEVELS`] (mm).
    pub bands_mm: Vec<[f64; 2]>,
    /// The PIT value.
    pub pit: f64,
    /// The form the fold chose.
    pub form: String,
}

/// One fold: a group held out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fold {
    /// The group held out.
    pub group: String,
    /// Shots held out.
    pub shots: usize,
    /// The form chosen on the rest.
    pub form: String,
    /// Its model error (reference source).
    pub tau: f64,
}

/// The validation's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validation {
    /// How the shots were grouped.
    pub by: String,
    /// The selection rule.
    pub rule: String,
    /// Held-out shots predicted.
    pub n: usize,
    /// Coverage of the prediction bands, keyed by level ("0.5", "0.8", "0.95").
    pub coverage: std::collections::BTreeMap<String, f64>,
    /// Median relative half-width of the 95% band.
    pub median_relative_half_width: f64,
    /// Mean interval score of the 95% band (mm).
    pub interval_score: f64,
    /// Mean of predicted minus observed (mm).
    pub bias_mm: f64,
    /// Root-mean-square error of the predicted median (mm).
    pub rmse_mm: f64,
    /// Counts of PIT values in ten equal bins of [0, 1].
    pub pit_histogram: Vec<usize>,
    /// Each held-out shot.
    pub shots: Vec<HeldOut>,
    /// Each fold.
    pub folds: Vec<Fold>,
}

impl Validation {
    /// The same scores over one group's held-out shots (a nose's, say).
    pub fn for_group(&self, group: &str) -> Validation {
        let rule = SelectionRule::parse(&self.rule).unwrap_or(SelectionRule::DEFAULT);
        let shots = self.shots.iter().filter(|s| s.group == group).cloned().collect();
        let folds = self.folds.iter().filter(|f| f.group == group).cloned().collect();
        scores(&self.by, rule, shots, folds)
    }
}

/// Why a validation could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ValidationError {
    /// Fewer than two groups.
    #[error("leave-one-{by}-out needs at least two groups; the data hold {groups}")]
    TooFewGroups {
        /// The grouping.
        by: &'static str,
        /// Groups found.
        groups: usize,
    },
    /// A fold's training data fit no form.
    #[error("with {by} '{group}' held out, no law could be fitted to the rest: {reason}")]
    Fold {
        /// The grouping.
        by: &'static str,
        /// The group held out.
        group: String,
        /// Why.
        reason: String,
    },
}

/// The Gneiting-Raftery interval score of the band [l, u] at 1 - alpha for y.
pub fn interval_score(l: f64, u: f64, alpha: f64, y: f64) -> f64 {
    (u - l) + if y < l { 2.0 / alpha * (l - y) } else { 0.0 } + if y > u { 2.0 / alpha * (y - u) } else { 0.0 }
}

/// Leave-one-group-out validation of the chain on `obs`.
///
/// # Errors
/// [`ValidationError`] with fewer than two groups, or when a fold's training
/// data fit no form.
pub fn validate(
    obs: &[DepthObservation],
    by: GroupBy,
    forms: &[LawForm],
    options: &DepthLawOptions,
    rule: SelectionRule,
) -> Result<Validation, ValidationError> {
    validate_held(obs, by, forms, options, rule, None)
}

/// As [`validate`], holding out only groups of shots from `held_source`
/// (when given): shots of other sources always stay in the training data.
///
/// # Errors
/// As [`validate`].
pub fn validate_held(
    obs: &[DepthObservation],
    by: GroupBy,
    forms: &[LawForm],
    options: &DepthLawOptions,
    rule: SelectionRule,
    held_source: Option<crate::data::Source>,
) -> Result<Validation, ValidationError> {
    let held: Vec<Option<String>> = obs
        .iter()
        .map(|o| held_source.is_none_or(|s| o.source == s).then(|| by.key(o)))
        .collect();
    let (shots, folds) = held_out(obs, &held, by.label(), forms, options, rule)?;
    Ok(scores(by.label(), rule, shots, folds))
}

/// Validation holding out `k` folds of shots in turn: the shots in order of
/// impact speed, every k-th in the same fold ("fold 1" ... "fold k"), so
/// each fold spans the speeds. Each fold's chain is as in [`validate`];
/// with many shots it costs k refits of the chain where leaving one shot
/// out at a time costs one per shot.
///
/// # Errors
/// As [`validate`].
pub fn validate_in_folds(
    obs: &[DepthObservation],
    k: usize,
    forms: &[LawForm],
    options: &DepthLawOptions,
    rule: SelectionRule,
) -> Result<Validation, ValidationError> {
    let mut order: Vec<usize> = (0..obs.len()).collect();
    order.sort_by(|&a, &b| obs[a].v0.total_cmp(&obs[b].v0).then(a.cmp(&b)));
    let mut held = vec![None; obs.len()];
    for (rank, &i) in order.iter().enumerate() {
        held[i] = Some(format!("fold {}", rank % k.max(1) + 1));
    }
    let (shots, folds) = held_out(obs, &held, "fold", forms, options, rule)?;
    Ok(scores("fold", rule, shots, folds))
}

/// The held-out predictions and the folds: each group of `held` (None:
/// never held out) held out in turn, the chain refitted on the rest. The
/// folds run in parallel, on every core.
fn held_out(
    obs: &[DepthObservation],
    held: &[Option<String>],
    by: &'static str,
    forms: &[LawForm],
    options: &DepthLawOptions,
    rule: SelectionRule,
) -> Result<(Vec<HeldOut>, Vec<Fold>), ValidationError> {
    let mut groups: Vec<&str> = Vec::new();
    for g in held.iter().flatten() {
        if !groups.contains(&g.as_str()) {
            groups.push(g);
        }
    }
    if groups.len() < 2 {
        return Err(ValidationError::TooFewGroups {
            by,
            groups: groups.len(),
        });
    }
    let one = |g: &str| -> Result<(Vec<HeldOut>, Fold), ValidationError> {
        let (held, rest): (Vec<_>, Vec<_>) = obs.iter().zip(held).partition(|(_, h)| h.as_deref() == Some(g));
        let rest: Vec<DepthObservation> = rest.into_iter().map(|(o, _)| o.clone()).collect();
        let cal = calibrate(&rest, forms, options, rule);
        let fail = |reason: String| ValidationError::Fold {
            by,
            group: g.to_string(),
            reason,
        };
        let fit = cal.best().ok_or_else(|| fail(cal.reason.clone()))?;
        let fold = Fold {
            group: g.to_string(),
            shots: held.len(),
            form: fit.law.form.label(),
            tau: fit.model_error.first().map_or(0.0, |m| m.tau),
        };
        let mut shots = Vec::new();
        for (o, _) in held {
            let p = fit
                .predict(o)
                .ok_or_else(|| fail(format!("the law gives no valid b0 at {:.0} m/s", o.v0)))?;
            shots.push(HeldOut {
                shot_id: o.shot_id.clone(),
                group: g.to_string(),
                v0_m_s: o.v0,
                observed_mm: o.depth * 1e3,
                predicted_mm: p.median * 1e3,
                bands_mm: LEVELS
                    .iter()
                    .map(|&l| {
                        let (a, b) = p.band(l, true);
                        [a * 1e3, b * 1e3]
                    })
                    .collect(),
                pit: p.cdf(o.depth),
                form: fit.law.form.label(),
            });
        }
        Ok((shots, fold))
    };
    let results = crate::threads::pull(
        groups.len(),
        crate::threads::available(),
        || (),
        |i, _| one(groups[i]),
        |_| {},
    );
    let (mut shots, mut folds) = (Vec::new(), Vec::new());
    for r in results {
        let (s, f) = r?;
        shots.extend(s);
        folds.push(f);
    }
    Ok((shots, folds))
}

fn scores(by: &str, rule: SelectionRule, shots: Vec<HeldOut>, folds: Vec<Fold>) -> Validation {
    let n = shots.len();
    let nf = n.max(1) as f64;
    let coverage = LEVELS
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let inside = shots
                .iter()
                .filter(|s| s.observed_mm >= s.bands_mm[k][0] && s.observed_mm <= s.bands_mm[k][1])
                .count();
            (format!("{l}"), inside as f64 / nf)
        })
        .collect();
    let top = LEVELS.len() - 1;
    let mut half: Vec<f64> = shots
        .iter()
        .map(|s| (s.bands_mm[top][1] - s.bands_mm[top][0]) / (2.0 * s.predicted_mm))
        .collect();
    half.sort_by(f64::total_cmp);
    let median_relative_half_width = match half.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => half[m / 2],
        m => 0.5 * (half[m / 2 - 1] + half[m / 2]),
    };
    let alpha = 1.0 - LEVELS[top];
    let interval_score = shots
        .iter()
        .map(|s| self::interval_score(s.bands_mm[top][0], s.bands_mm[top][1], alpha, s.observed_mm))
        .sum::<f64>()
        / nf;
    let bias_mm = shots.iter().map(|s| s.predicted_mm - s.observed_mm).sum::<f64>() / nf;
    let rmse_mm = (shots
        .iter()
        .map(|s| (s.predicted_mm - s.observed_mm).powi(2))
        .sum::<f64>()
        / nf)
        .sqrt();
    let mut pit_histogram = vec![0; 10];
    for s in &shots {
        pit_histogram[((s.pit * 10.0).floor() as usize).min(9)] += 1;
    }
    Validation {
        by: by.into(),
        rule: rule.label().into(),
        n,
        coverage,
        median_relative_half_width,
        interval_score,
        bias_mm,
        rmse_mm,
        pit_histogram,
        shots,
        folds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_score_matches_its_definition() {
        // Inside: the width alone.
        assert_eq!(interval_score(1.0, 3.0, 0.05, 2.0), 2.0);
        // Below by 1 at alpha 0.05: width + 40.
        assert_eq!(interval_score(1.0, 3.0, 0.05, 0.0), 42.0);
        // Above by 0.5 at alpha 0.2: width + 5.
        assert!((interval_score(1.0, 3.0, 0.2, 3.5) - 7.0).abs() < 1e-12);
    }
}
