//! The depth-law fit: REML for the law's coefficients and each source's
//! model error, then the ML likelihood and the model errors' profile
//! intervals for the full fit.

use super::model::{basis, start, DepthModel, Layout};
use super::{sources_of, Coefficient, DepthLawFit, DepthLawOptions, DepthObservation, ModelError};
use crate::data::Source;
use crate::fit::error::FitError;
use crate::fit::law::{LawFit, LawForm};
use crate::fit::random_effects::{
    fit_random_effects, fit_random_effects_near, tau_interval, Likelihood, MeanModel, Observations, RandomEffectsFit,
};
use crate::fit::stats::student_t_quantile;

/// The fit, from `warm` coefficients if given. `full` adds the ML likelihood
/// and the model errors' profile intervals (leave-one-out refits skip them).
pub(crate) fn fit_core(
    all: &[DepthObservation],
    form: LawForm,
    options: &DepthLawOptions,
    warm: Option<&[f64]>,
    full: bool,
) -> Result<DepthLawFit, FitError> {
    // A depth that no b0 >= 0 reaches lies outside what the model can
    // represent (its strength term alone stops the projectile sooner): it is
    // reported, not fitted. Validation still predicts and scores such shots.
    let (kept, unreachable): (Vec<DepthObservation>, Vec<DepthObservation>) =
        all.iter().cloned().partition(|o| o.feasible());
    let obs = kept.as_slice();
    check_speeds(obs, form)?;
    let sources = sources_of(obs);
    let (model, data, range) = problem(obs, form, options, &sources);
    let theta0: Vec<f64> = match warm {
        Some(t) => t.to_vec(),
        None => {
            let mut t = start(obs, form, model.layout.center, model.layout.scale);
            t.resize(model.p(), 0.0);
            t
        }
    };
    let fit = fit_random_effects(&model, &data, &theta0, Likelihood::Reml)?;
    let log_likelihood_ml = if full {
        fit_random_effects_near(&model, &data, &fit.theta, Likelihood::Ml, Some(&fit.tau))?.log_likelihood_ml
    } else {
        f64::NAN
    };
    let mut law = law_fit(&fit, &model, options.level, range, log_likelihood_ml)?;
    law.warnings = unreachable.iter().map(unreachable_warning).collect();
    let model_error = model_errors(&model, &data, &fit, &sources, options.level, full)?;
    let coefficient = |j: usize| Coefficient {
        value: fit.theta[j],
        se: fit.covariance[(j, j)].max(0.0).sqrt(),
    };
    let pl = form.parameters();
    let a0_factor = options.fit_a0.then(|| {
        let c = coefficient(pl);
        Coefficient {
            value: c.value.exp(),
            se: c.se * c.value.exp(),
        }
    });
    let first_offset = pl + usize::from(options.fit_a0);
    let offsets: Vec<(Source, Coefficient)> = (0..model.offsets)
        .map(|k| (sources[k + 1], coefficient(first_offset + k)))
        .collect();
    let k = model.p() + model_error.len();
    Ok(DepthLawFit {
        law,
        fit,
        sources,
        model_error,
        error_form: options.model_error,
        a0_factor,
        offsets,
        observations: kept,
        unreachable,
        log_likelihood_ml,
        k,
        options: *options,
    })
}

/// Refuses fewer distinct impact speeds than the form has parameters.
fn check_speeds(obs: &[DepthObservation], form: LawForm) -> Result<(), FitError> {
    let mut speeds: Vec<f64> = obs.iter().map(|o| o.v0).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1.0));
    let pl = form.parameters();
    if speeds.len() < pl {
        return Err(FitError::TooLittleData {
            what: format!("a {} law has {pl} parameter(s): distinct impact speeds", form.label()),
            needed: pl,
            got: speeds.len(),
        });
    }
    Ok(())
}

/// The mean model and the observations in ln Lf (each with its own known
/// variance and its source's group), and the speeds' range.
fn problem<'a>(
    obs: &'a [DepthObservation],
    form: LawForm,
    options: &DepthLawOptions,
    sources: &[Source],
) -> (DepthModel<'a>, Observations, (f64, f64)) {
    let (center, scale, range) = basis(obs, form);
    let offsets = if options.source_offsets { sources.len() - 1 } else { 0 };
    let group_of = |o: &DepthObservation| sources.iter().position(|s| *s == o.source).unwrap_or(0);
    let offset_of: Vec<Option<usize>> = obs
        .iter()
        .map(|o| {
            let s = group_of(o);
            (offsets > 0 && s > 0).then(|| s - 1)
        })
        .collect();
    let model = DepthModel {
        obs,
        layout: Layout {
            form,
            center,
            scale,
            fit_a0: options.fit_a0,
            error_form: options.model_error,
        },
        offset_of,
        offsets,
        ln_work_ratio: obs.iter().map(DepthObservation::ln_work_ratio).collect(),
    };
    let data = Observations {
        y: obs.iter().map(|o| o.depth.ln()).collect(),
        known_variance: obs.iter().map(|o| (o.depth_sd / o.depth).powi(2)).collect(),
        group: obs.iter().map(group_of).collect(),
        groups: sources.len(),
    };
    (model, data, range)
}

/// The law's block of the fit, with Student-t intervals on n - p degrees of
/// freedom; refuses a bounded form whose shots fall below its limit.
fn law_fit(
    fit: &RandomEffectsFit,
    model: &DepthModel<'_>,
    level: f64,
    range: (f64, f64),
    log_likelihood_ml: f64,
) -> Result<LawFit, FitError> {
    let form = model.layout.form;
    let pl = form.parameters();
    let n = model.obs.len();
    let dof = n - model.p();
    let q = student_t_quantile(level, dof.max(1) as f64);
    let law_cov = fit.covariance.view((0, 0), (pl, pl)).into_owned();
    let parameters: Vec<f64> = fit.theta[..pl].to_vec();
    if form == LawForm::Bounded && parameters[0] < 0.0 {
        return Err(FitError::Degenerate(
            "the bounded form needs b0 above its limit 0.5; these shots fall below it".into(),
        ));
    }
    let intervals = (0..pl)
        .map(|j| {
            let se = law_cov[(j, j)].max(0.0).sqrt();
            (parameters[j] - q * se, parameters[j] + q * se)
        })
        .collect();
    let names = match form {
        LawForm::Constant => vec!["b0".to_string()],
        LawForm::Polynomial(d) => (0..=d).map(|j| format!("c{j}")).collect(),
        LawForm::Bounded => vec!["d".into(), "v_s_m_s".into()],
    };
    Ok(LawFit {
        form,
        names,
        parameters,
        covariance: law_cov,
        intervals,
        level,
        center: model.layout.center,
        scale: model.layout.scale,
        range,
        n,
        dof,
        chi2: fit.chi2(),
        condition: fit.condition,
        weighted: true,
        log_likelihood: log_likelihood_ml,
        loo: f64::NAN,
        warnings: Vec::new(),
    })
}

/// Each source's model error, with its profile interval where `full`.
fn model_errors(
    model: &DepthModel<'_>,
    data: &Observations,
    fit: &RandomEffectsFit,
    sources: &[Source],
    level: f64,
    full: bool,
) -> Result<Vec<ModelError>, FitError> {
    let mut out = Vec::new();
    for (g, s) in sources.iter().enumerate() {
        let interval = if full {
            tau_interval(model, data, fit, g, level)?
        } else {
            (f64::NAN, f64::NAN)
        };
        out.push(ModelError {
            source: *s,
            shots: data.group.iter().filter(|&&x| x == g).count(),
            tau: fit.tau[g],
            interval,
        });
    }
    Ok(out)
}

fn unreachable_warning(o: &DepthObservation) -> String {
    format!(
        "shot '{}' is not fitted: its {:.1} mm is deeper than the strength term alone allows ({:.1} mm with b0 = 0 at {:.0} m/s), so no b0 >= 0 reproduces it",
        o.shot_id,
        o.depth * 1e3,
        o.strength_only_depth() * 1e3,
        o.v0
    )
}
