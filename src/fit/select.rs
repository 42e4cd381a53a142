//! Choosing among law forms by information criteria and cross-validation.

use super::law::{fit_law, B0Point, LawFit, LawForm};
use super::FitError;

/// One form's result.
#[derive(Debug, Clone, PartialEq)]
pub struct FormScore {
    /// The form.
    pub form: LawForm,
    /// The fit, or why it could not be made.
    pub fit: Result<LawFit, FitError>,
}

/// All forms tried, and the recommendation.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Each form, in the order tried.
    pub scores: Vec<FormScore>,
    /// Index into `scores` of the recommended form.
    pub recommended: Option<usize>,
    /// Why it was chosen.
    pub reason: String,
}

impl Comparison {
    /// The recommended fit.
    pub fn best(&self) -> Option<&LawFit> {
        self.recommended.and_then(|i| self.scores[i].fit.as_ref().ok())
    }
}

/// Fits every form and recommends one: the lowest AICc, except that a form with
/// fewer parameters within 2 of it is preferred (the data cannot tell them apart,
/// so the simpler wins); leave-one-out CV is reported beside it.
pub fn compare_laws(points: &[B0Point], forms: &[LawForm], level: f64) -> Comparison {
    let scores: Vec<FormScore> = forms
        .iter()
        .map(|&form| FormScore {
            form,
            fit: fit_law(points, form, level),
        })
        .collect();
    let ok: Vec<(usize, &LawFit)> = scores
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.fit.as_ref().ok().map(|f| (i, f)))
        .collect();
    let Some(&(imin, fmin)) = ok
        .iter()
        .filter(|(_, f)| f.aicc().is_finite())
        .min_by(|a, b| a.1.aicc().total_cmp(&b.1.aicc()))
    else {
        return Comparison {
            scores,
            recommended: None,
            reason: "no form could be fitted with a finite AICc".into(),
        };
    };
    let simpler = ok
        .iter()
        .filter(|(_, f)| f.p() < fmin.p() && f.aicc() - fmin.aicc() < 2.0)
        .min_by(|a, b| a.1.p().cmp(&b.1.p()).then(a.1.aicc().total_cmp(&b.1.aicc())));
    let (pick, pf, mut reason) = match simpler {
        Some(&(i, f)) => (
            i,
            f,
            format!(
                "{} is within {:.2} AICc of the lowest ({}) with fewer parameters ({} vs {}), so the simpler form is preferred",
                f.form.label(),
                f.aicc() - fmin.aicc(),
                fmin.form.label(),
                f.p(),
                fmin.p()
            ),
        ),
        None => {
            let next = ok.iter().filter(|(i, f)| *i != imin && f.aicc().is_finite()).map(|(_, f)| f.aicc() - fmin.aicc()).fold(f64::INFINITY, f64::min);
            (imin, fmin, format!("{} has the lowest AICc (next best is {:.2} higher)", fmin.form.label(), next))
        }
    };
    let best_loo = ok.iter().min_by(|a, b| a.1.loo.total_cmp(&b.1.loo)).map(|(_, f)| f);
    if let Some(l) = best_loo {
        if l.form == pf.form {
            reason.push_str("; leave-one-out CV agrees");
        } else {
            reason.push_str(&format!(
                "; leave-one-out CV prefers {} ({:.3} vs {:.3})",
                l.form.label(),
                l.loo,
                pf.loo
            ));
        }
    }
    Comparison {
        scores,
        recommended: Some(pick),
        reason,
    }
}
