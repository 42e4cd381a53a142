//! A shot fit's uncertainty: the noise scale, cov(theta) = s^2 (J^T J)^-1,
//! the Wald intervals exp(theta +- q se), and the profile-likelihood interval
//! where the cost is visibly not quadratic over the Wald one.

use argmin::core::CostFunction;
use nalgebra::DMatrix;

use super::model::{Eval, Model};
use super::solve::{profile_edge, OneParam, LN_B0_RANGE};
use super::Estimate;
use crate::fit::error::FitError;
use crate::fit::stats::student_t_quantile;
use crate::solver::closed_form_state;

/// The noise variance factor s^2: 1 where the noise is stated, else
/// SSE / (n - p) from the residuals' half sum of squares `cost`.
pub(super) fn noise_scale(shot_id: &str, sigma_known: bool, cost: f64, n: usize, p: usize) -> Result<f64, FitError> {
    let dof = n - p;
    let s2 = if sigma_known {
        1.0
    } else {
        if dof == 0 {
            return Err(FitError::TooLittleData {
                what: format!("shot '{shot_id}': degrees of freedom to estimate the noise"),
                needed: p + 1,
                got: n,
            });
        }
        2.0 * cost / dof as f64
    };
    if s2.is_nan() || s2 <= 0.0 {
        return Err(FitError::Degenerate(format!(
            "shot '{shot_id}': the model fits the data exactly, so no honest interval exists"
        )));
    }
    Ok(s2)
}

/// cov(theta) = s^2 (J^T J)^-1 at the optimum, and the condition number of
/// the scaled Jacobian J.
pub(super) fn covariance(
    shot_id: &str,
    at_best: &Eval,
    fit_a0: bool,
    s2: f64,
) -> Result<(DMatrix<f64>, f64), FitError> {
    let j = at_best.jacobian(fit_a0);
    let jtj = j.transpose() * &j;
    // One column has one singular value, so its condition number is 1 exactly.
    let condition = if j.ncols() == 1 {
        1.0
    } else {
        let svd = j.clone().svd(false, false);
        svd.singular_values.max() / svd.singular_values.min()
    };
    let cov = jtj
        .try_inverse()
        .filter(|c| c.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            FitError::Degenerate(format!(
                "shot '{shot_id}': the data do not constrain b0{} (singular Jacobian)",
                if fit_a0 { " and A0" } else { "" }
            ))
        })?
        * s2;
    Ok((cov, condition))
}

/// What the intervals of one optimum need: the model, the cost there, the
/// quantile q and the cost rise `delta` that marks an interval's edge.
pub(super) struct Intervals<'a> {
    model: &'a Model,
    cost: f64,
    q: f64,
    delta: f64,
}

impl<'a> Intervals<'a> {
    /// Normal quantiles where the noise is stated, Student t on `dof`
    /// degrees of freedom where it is estimated.
    pub(super) fn new(model: &'a Model, cost: f64, level: f64, sigma_known: bool, dof: usize) -> Self {
        let q = student_t_quantile(level, if sigma_known { f64::INFINITY } else { dof as f64 });
        let delta = if sigma_known {
            0.5 * q * q
        } else {
            cost * q * q / dof as f64
        };
        Intervals { model, cost, q, delta }
    }

    /// Whether the cost at theta +- q se differs visibly (by over 10%) from
    /// the quadratic prediction.
    fn nonlinear(&self, ln_a0: Option<f64>, theta: f64, se: f64, evaluations: &mut usize) -> bool {
        let f = OneParam {
            model: self.model,
            ln_a0,
            offset: self.cost,
        };
        *evaluations += 2;
        [theta - self.q * se, theta + self.q * se]
            .iter()
            .any(|t| f.cost(t).map_or(true, |c| ((c / self.delta) - 1.0).abs() > 0.1))
    }

    /// b0's estimate from ln b0 = `theta` with standard error `se`; with
    /// `profile`, the profile-likelihood interval where the cost is visibly
    /// nonlinear (A0 profiled out where `ln_a0` is None).
    pub(super) fn b0(
        &self,
        theta: f64,
        se: f64,
        ln_a0: Option<f64>,
        profile: bool,
        evaluations: &mut usize,
        warnings: &mut Vec<String>,
    ) -> Estimate {
        let q = self.q;
        let profile_b = if profile && self.nonlinear(ln_a0, theta, se, evaluations) {
            let edge = |step: f64, evaluations: &mut usize| {
                profile_edge(self.model, ln_a0, theta, self.cost, self.delta, step, evaluations)
            };
            let lo = edge(-q * se, evaluations);
            let hi = edge(q * se, evaluations);
            let interval = (lo.map_or(0.0, f64::exp), hi.map_or(f64::INFINITY, f64::exp));
            warnings.push(format!(
                "the fit is visibly nonlinear in b0: the profile-likelihood interval [{:.4}, {:.4}] is reported{}",
                interval.0,
                interval.1,
                if lo.is_none() || hi.is_none() {
                    " (open: the data do not bound b0 on one side)"
                } else {
                    ""
                }
            ));
            Some(interval)
        } else {
            None
        };
        let b0 = Estimate {
            value: theta.exp(),
            se: theta.exp() * se,
            interval: ((theta - q * se).exp(), (theta + q * se).exp()),
            profile: profile_b,
        };
        if theta <= LN_B0_RANGE.0 + 0.05 || theta >= LN_B0_RANGE.1 - 0.05 {
            warnings.push(format!(
                "b0 = {:.4} is at the edge of the search range [0.001, 50]: the data do not constrain it",
                b0.value
            ));
        }
        b0
    }

    /// A0's estimate and the correlation of ln b0 and ln A0, with warnings
    /// where the history cannot separate them or ends before the projectile
    /// slows down.
    pub(super) fn a0(
        &self,
        (theta_b, theta_a): (f64, f64),
        cov: &DMatrix<f64>,
        warnings: &mut Vec<String>,
    ) -> (Estimate, f64) {
        let (q, model) = (self.q, self.model);
        let se_b = cov[(0, 0)].max(0.0).sqrt();
        let se_a = cov[(1, 1)].max(0.0).sqrt();
        let corr = cov[(0, 1)] / (se_a * se_b);
        if corr.abs() > 0.995 {
            warnings.push(format!(
                "ln b0 and ln A0 are almost perfectly correlated (r = {corr:.4}): this history cannot separate them"
            ));
        }
        // The history must reach the slow part, where the strength term dominates.
        if let Some(t_last) = model
            .blocks
            .iter()
            .filter(|b| !b.t.is_empty())
            .filter_map(|b| b.t.last().copied())
            .reduce(f64::max)
        {
            let (_, v_last) = closed_form_state(
                model.m,
                model.v0,
                model.f0_per_a0 * theta_a.exp(),
                model.k_per_b0 * theta_b.exp(),
                t_last,
            );
            if v_last > 0.5 * model.v0 {
                warnings.push(format!(
                    "A0 is not identifiable from this history: it ends before the projectile slows down (v = {:.0}% of v0 at the last sample)",
                    100.0 * v_last / model.v0
                ));
            }
        }
        let a0 = Estimate {
            value: theta_a.exp(),
            se: theta_a.exp() * se_a,
            interval: ((theta_a - q * se_a).exp(), (theta_a + q * se_a).exp()),
            profile: None,
        };
        (a0, corr)
    }
}
