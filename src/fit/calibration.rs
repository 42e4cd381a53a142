//! Choosing among law forms calibrated on final depths.
//!
//! Every form is fitted with its model error ([`super::depth_law`]), then
//! scored by AICc and BIC (from the ML likelihood, counting each model-error
//! term as a parameter) and by leave-one-out cross-validation: each shot is
//! left out in turn, the form refitted on the rest, and the held-out depth
//! scored by the log of its predictive density (the expected log predictive
//! density, elpd). Leave-one-out predicted best in the selection study
//! (docs/validation.md), whose shots share one nose. When the data hold
//! several noses the adopted rule, [`SelectionRule::LooNose`], holds out a
//! whole nose at a time instead: cross-validation should leave out what a
//! prediction will meet new (Roberts et al. 2017, Ecography 40:913-929), and
//! a new nose, or speeds past one nose's, is what a leave-one-shot-out score
//! never tests. How sure the choice is comes as pseudo-BMA weights from the
//! leave-one-out elpd, `w_f = exp(elpd_f) / sum exp(elpd)`.

use statrs::distribution::{Continuous, StudentsT};

use super::depth_law::{fit_core, DepthLawFit, DepthLawOptions, DepthObservation};
use super::law::LawForm;
use super::FitError;

/// How the law form is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SelectionRule {
    /// The lowest AICc.
    Aicc,
    /// The lowest AICc, except that a form with fewer parameters within 2 of
    /// it is preferred.
    AiccSimpler,
    /// The lowest BIC.
    Bic,
    /// The highest leave-one-out log predictive density.
    Loo,
    /// The highest log predictive density of each nose's shots predicted
    /// from the other noses' (the reference source's shots grouped by nose;
    /// other sources always stay in the training data). It asks what a
    /// prediction for a new nose, or past the speeds of one, needs; with one
    /// nose it is [`SelectionRule::Loo`].
    LooNose,
}

impl SelectionRule {
    /// Every rule, in the order the study prints them.
    pub const ALL: [SelectionRule; 5] = [
        SelectionRule::Aicc,
        SelectionRule::AiccSimpler,
        SelectionRule::Bic,
        SelectionRule::Loo,
        SelectionRule::LooNose,
    ];

    /// The adopted rule: [`SelectionRule::LooNose`], which is
    /// [`SelectionRule::Loo`] on data of one nose (docs/validation.md).
    pub const DEFAULT: SelectionRule = SelectionRule::LooNose;

    /// Name as printed and parsed.
    pub fn label(self) -> &'static str {
        match self {
            SelectionRule::Aicc => "aicc",
            SelectionRule::AiccSimpler => "aicc-simpler",
            SelectionRule::Bic => "bic",
            SelectionRule::Loo => "loo",
            SelectionRule::LooNose => "loo-nose",
        }
    }

    /// Parses a label.
    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|r| r.label() == text.trim().to_ascii_lowercase())
    }
}

/// One form's fit and scores.
#[derive(Debug, Clone, PartialEq)]
pub struct FormCalibration {
    /// The form.
    pub form: LawForm,
    /// The fit, or why it could not be made.
    pub fit: Result<DepthLawFit, FitError>,
    /// Leave-one-out elpd, summed over shots (-inf if a refit failed).
    pub elpd_loo: f64,
    /// Leave-one-out root-mean-square error of ln Lf.
    pub rmse_loo: f64,
    /// Leave-one-nose-out elpd, summed over the reference source's shots
    /// (computed for [`SelectionRule::LooNose`] only; otherwise NaN).
    pub elpd_nose: f64,
}

impl FormCalibration {
    fn score(&self, rule: SelectionRule) -> f64 {
        match &self.fit {
            Err(_) => f64::INFINITY,
            Ok(f) => match rule {
                SelectionRule::Aicc | SelectionRule::AiccSimpler => f.aicc(),
                SelectionRule::Bic => f.bic(),
                SelectionRule::Loo => -self.elpd_loo,
                SelectionRule::LooNose => -self.elpd_nose,
            },
        }
    }
}

/// Every form tried on final depths, and the choice.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Each form, in the order tried.
    pub forms: Vec<FormCalibration>,
    /// Index of the chosen form.
    pub chosen: Option<usize>,
    /// The rule used.
    pub rule: SelectionRule,
    /// Pseudo-BMA weight of each form from the rule's cross-validated elpd
    /// (leave-one-nose-out for [`SelectionRule::LooNose`], else
    /// leave-one-out; 0 for a form not fitted).
    pub weights: Vec<f64>,
    /// Why the form was chosen, in one sentence.
    pub reason: String,
}

impl Calibration {
    /// The chosen fit.
    pub fn best(&self) -> Option<&DepthLawFit> {
        self.chosen.and_then(|i| self.forms[i].fit.as_ref().ok())
    }

    /// The form that `rule` would choose from these same fits.
    pub fn pick(&self, rule: SelectionRule) -> Option<usize> {
        choose(&self.forms, &self.weights, rule).0
    }

    /// The fit of `form`, if it was made.
    pub fn get(&self, form: LawForm) -> Option<&DepthLawFit> {
        self.forms
            .iter()
            .find(|f| f.form == form)
            .and_then(|f| f.fit.as_ref().ok())
    }
}

/// Log predictive density of `o` under `fit`'s prediction (Student t in ln Lf).
pub(crate) fn log_density(fit: &DepthLawFit, o: &DepthObservation) -> Option<(f64, f64)> {
    let p = fit.predict(o)?;
    let z = (o.depth.ln() - p.mu) / p.sd_prediction;
    let t = StudentsT::new(0.0, 1.0, p.dof).ok()?;
    Some((t.ln_pdf(z) - p.sd_prediction.ln(), o.depth.ln() - p.mu))
}

/// Leave-one-out elpd and RMSE of `form`, warm-started from the full fit.
fn leave_one_out(full: &DepthLawFit, options: &DepthLawOptions) -> (f64, f64) {
    let (mut elpd, mut ss) = (0.0, 0.0);
    let obs = &full.observations;
    for i in 0..obs.len() {
        let rest: Vec<DepthObservation> = obs
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != i)
            .map(|(_, o)| o.clone())
            .collect();
        // A held-out shot whose source has no other shot cannot be predicted
        // with that source's model error or offset.
        if !rest.iter().any(|o| o.source == obs[i].source) {
            return (f64::NEG_INFINITY, f64::INFINITY);
        }
        let fit = match fit_core(&rest, full.law.form, options, Some(&full.fit.theta), false) {
            Ok(f) => f,
            Err(_) => return (f64::NEG_INFINITY, f64::INFINITY),
        };
        match log_density(&fit, &obs[i]) {
            Some((l, r)) => {
                elpd += l;
                ss += r * r;
            }
            None => return (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
    (elpd, (ss / obs.len() as f64).sqrt())
}

/// Leave-one-nose-out elpd of `full`'s form: each nose of the reference
/// source (the first observation's) held out in turn, refitted on the rest,
/// its shots scored. With fewer than two such noses, the leave-one-out elpd.
fn leave_one_nose_out(full: &DepthLawFit, options: &DepthLawOptions, loo: f64) -> f64 {
    let obs = &full.observations;
    let Some(reference) = obs.first().map(|o| o.source) else {
        return f64::NEG_INFINITY;
    };
    let mut noses: Vec<&str> = Vec::new();
    for o in obs.iter().filter(|o| o.source == reference) {
        if !noses.contains(&o.nose.as_str()) {
            noses.push(&o.nose);
        }
    }
    if noses.len() < 2 {
        return loo;
    }
    let mut elpd = 0.0;
    for nose in noses {
        let held = |o: &DepthObservation| o.source == reference && o.nose == nose;
        let rest: Vec<DepthObservation> = obs.iter().filter(|o| !held(o)).cloned().collect();
        let Ok(fit) = fit_core(&rest, full.law.form, options, Some(&full.fit.theta), false) else {
            return f64::NEG_INFINITY;
        };
        for o in obs.iter().filter(|o| held(o)) {
            match log_density(&fit, o) {
                Some((l, _)) => elpd += l,
                None => return f64::NEG_INFINITY,
            }
        }
    }
    elpd
}

/// Fits every form, scores them and chooses one by `rule`.
pub fn calibrate(
    obs: &[DepthObservation],
    forms: &[LawForm],
    options: &DepthLawOptions,
    rule: SelectionRule,
) -> Calibration {
    let scored: Vec<FormCalibration> = forms
        .iter()
        .map(|&form| match fit_core(obs, form, options, None, true) {
            Ok(fit) => {
                let (elpd_loo, rmse_loo) = leave_one_out(&fit, options);
                let elpd_nose = match rule {
                    SelectionRule::LooNose => leave_one_nose_out(&fit, options, elpd_loo),
                    _ => f64::NAN,
                };
                let mut fit = fit;
                fit.law.loo = rmse_loo * rmse_loo;
                FormCalibration {
                    form,
                    fit: Ok(fit),
                    elpd_loo,
                    rmse_loo,
                    elpd_nose,
                }
            }
            Err(e) => FormCalibration {
                form,
                fit: Err(e),
                elpd_loo: f64::NEG_INFINITY,
                rmse_loo: f64::INFINITY,
                elpd_nose: f64::NEG_INFINITY,
            },
        })
        .collect();
    // The weights come from the cross-validation the rule uses.
    let elpd = |f: &FormCalibration| match rule {
        SelectionRule::LooNose => f.elpd_nose,
        _ => f.elpd_loo,
    };
    let top = scored
        .iter()
        .map(elpd)
        .filter(|e| e.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let raw: Vec<f64> = scored
        .iter()
        .map(|f| {
            let e = elpd(f);
            if e.is_finite() {
                (e - top).exp()
            } else {
                0.0
            }
        })
        .collect();
    let total: f64 = raw.iter().sum();
    let weights: Vec<f64> = raw.iter().map(|w| if total > 0.0 { w / total } else { 0.0 }).collect();
    let (chosen, reason) = choose(&scored, &weights, rule);
    Calibration {
        forms: scored,
        chosen,
        rule,
        weights,
        reason,
    }
}

fn choose(scored: &[FormCalibration], weights: &[f64], rule: SelectionRule) -> (Option<usize>, String) {
    let best = (0..scored.len())
        .filter(|&i| scored[i].score(rule).is_finite())
        .min_by(|&a, &b| scored[a].score(rule).total_cmp(&scored[b].score(rule)));
    let Some(mut pick) = best else {
        return (None, no_form_reason(scored, rule));
    };
    if rule == SelectionRule::AiccSimpler {
        let p = |i: usize| scored[i].form.parameters();
        let floor = scored[pick].score(rule);
        if let Some(s) = (0..scored.len())
            .filter(|&i| p(i) < p(pick) && scored[i].score(rule) - floor < 2.0)
            .min_by_key(|&i| p(i))
        {
            pick = s;
        }
    }
    let label = scored[pick].form.label();
    let runner = (0..scored.len())
        .filter(|&i| i != pick && weights[i] > 0.0)
        .max_by(|&a, &b| weights[a].total_cmp(&weights[b]));
    let next = runner.map_or(String::new(), |r| {
        format!(", next {} at {:.0}%", scored[r].form.label(), 100.0 * weights[r])
    });
    let reason = match rule {
        SelectionRule::Loo => format!(
            "{label} predicts held-out shots best (leave-one-out elpd {:.2}); its weight among the forms is {:.0}%{next}",
            scored[pick].elpd_loo,
            100.0 * weights[pick],
        ),
        SelectionRule::LooNose => format!(
            "{label} predicts each nose's shots from the other noses best (leave-one-nose-out elpd {:.2}); its weight among the forms is {:.0}%{next}",
            scored[pick].elpd_nose,
            100.0 * weights[pick],
        ),
        _ => format!(
            "{label} has the best {} ({:.2}); its leave-one-out weight is {:.0}%",
            rule.label(),
            scored[pick].score(rule),
            100.0 * weights[pick]
        ),
    };
    (Some(pick), reason)
}

/// Why no form could be chosen, with the forms' own reasons: the same reason
/// for every form is said once.
fn no_form_reason(scored: &[FormCalibration], rule: SelectionRule) -> String {
    let mut reasons: Vec<(String, Vec<String>)> = Vec::new();
    for f in scored {
        let why = match &f.fit {
            Err(e) => e.to_string(),
            Ok(_) => format!(
                "its {} score is not finite (leave-one-out needs every source to keep a shot, and every refit to succeed)",
                rule.label()
            ),
        };
        match reasons.iter_mut().find(|(r, _)| *r == why) {
            Some((_, forms)) => forms.push(f.form.label()),
            None => reasons.push((why, vec![f.form.label()])),
        }
    }
    match reasons.as_slice() {
        [] => "no law form was tried".into(),
        [(why, _)] if scored.len() > 1 => format!("no form could be fitted: every form: {why}"),
        _ => format!(
            "no form could be fitted: {}",
            reasons
                .iter()
                .map(|(why, forms)| format!("{}: {why}", forms.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        ),
    }
}
