//! The weighted least-squares solve at fixed tau (Gauss-Newton with step
//! halving) and the -2 log-likelihood terms at its solution.

use nalgebra::{DMatrix, DVector};

use super::{Likelihood, MeanModel, Observations};

/// The model's values at one theta: mean, Jacobian (row-major), error scale
/// and total variance of each observation.
pub(super) struct Work {
    pub(super) mu: Vec<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) scale: Vec<f64>,
    pub(super) v: Vec<f64>,
}

impl Work {
    pub(super) fn new(n: usize, p: usize) -> Self {
        Work {
            mu: vec![0.0; n],
            jac: vec![0.0; n * p],
            scale: vec![0.0; n],
            v: vec![0.0; n],
        }
    }
}

/// The current point and a trial point, reused across Gauss-Newton solves.
/// The model's values do not depend on tau, so a solve that starts where the
/// last one ended (`cur_theta`) reuses them.
pub(super) struct Scratch {
    pub(super) cur: Work,
    pub(super) trial: Work,
    pub(super) theta: Vec<f64>,
    pub(super) cur_theta: Option<Vec<f64>>,
}

impl Scratch {
    pub(super) fn new(n: usize, p: usize) -> Self {
        Scratch {
            cur: Work::new(n, p),
            trial: Work::new(n, p),
            theta: vec![0.0; p],
            cur_theta: None,
        }
    }
}

/// One weighted least-squares solution at fixed tau: theta (updated in place)
/// and -2 log-likelihood terms. Returns None when no valid theta is found.
pub(super) struct Inner {
    pub(super) sum_ln_v: f64,
    pub(super) chi2: f64,
    pub(super) ln_det: f64,
}

pub(super) fn variances(obs: &Observations, tau: &[f64], scale: &[f64], v: &mut [f64]) {
    for i in 0..obs.y.len() {
        let t = tau[obs.group[i]] * scale[i];
        v[i] = obs.known_variance[i] + t * t;
    }
}

pub(super) fn cost_at(obs: &Observations, mu: &[f64], v: &[f64]) -> f64 {
    obs.y
        .iter()
        .zip(mu)
        .zip(v)
        .map(|((y, m), v)| (y - m) * (y - m) / v)
        .sum()
}

/// Gauss-Newton at fixed tau, from `theta`; leaves the solution in `theta` and
/// its Jacobian, mean and scale in `w`.
pub(super) fn weighted_fit(
    model: &dyn MeanModel,
    obs: &Observations,
    tau: &[f64],
    theta: &mut [f64],
    s: &mut Scratch,
) -> Option<Inner> {
    let p = model.p();
    let w = &mut s.cur;
    if s.cur_theta.as_deref() != Some(&*theta) {
        s.cur_theta = None;
        if !model.eval(theta, &mut w.mu, &mut w.jac, &mut w.scale) {
            return None;
        }
        s.cur_theta = Some(theta.to_vec());
    }
    variances(obs, tau, &w.scale, &mut w.v);
    if w.v.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return None;
    }
    let mut cost = cost_at(obs, &w.mu, &w.v);
    for _ in 0..200 {
        // Normal equations (J^T V^-1 J) d = J^T V^-1 r, in a p x p system.
        let a = normal_matrix(p, &s.cur);
        let mut b = DVector::<f64>::zeros(p);
        for (i, vi) in s.cur.v.iter().enumerate() {
            let row = &s.cur.jac[i * p..(i + 1) * p];
            let r = (obs.y[i] - s.cur.mu[i]) / vi;
            for j in 0..p {
                b[j] += row[j] * r;
            }
        }
        let chol = a.clone().cholesky();
        let step = match &chol {
            Some(c) => c.solve(&b),
            None => a.clone().svd(true, true).solve(&b, 1e-14).ok()?,
        };
        // Gauss-Newton's predicted decrease of the cost is b . step; when it is
        // at rounding level the fit has converged, and a line search would
        // only halve a step that cannot lower the cost.
        let predicted = step.dot(&b);
        if predicted <= 1e-12 * (1.0 + cost) {
            return Some(terms(&s.cur, cost, chol));
        }
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for j in 0..p {
                s.theta[j] = theta[j] + lambda * step[j];
            }
            let t = &mut s.trial;
            if model.eval(&s.theta, &mut t.mu, &mut t.jac, &mut t.scale) {
                variances(obs, tau, &t.scale, &mut t.v);
                if t.v.iter().all(|x| *x > 0.0 && x.is_finite()) {
                    let c = cost_at(obs, &t.mu, &t.v);
                    if c.is_finite() && c <= cost {
                        // A full step that was already small leaves a
                        // next one at rounding level (Gauss-Newton converges
                        // about quadratically on these small residuals).
                        let done =
                            cost - c <= 1e-13 * (1.0 + cost) || (lambda == 1.0 && predicted <= 1e-10 * (1.0 + cost));
                        theta.copy_from_slice(&s.theta);
                        std::mem::swap(&mut s.cur, &mut s.trial);
                        if let Some(t) = s.cur_theta.as_mut() {
                            t.copy_from_slice(theta);
                        }
                        cost = c;
                        accepted = true;
                        if done {
                            let chol = normal_matrix(p, &s.cur).cholesky();
                            return Some(terms(&s.cur, cost, chol));
                        }
                        break;
                    }
                }
            }
            lambda *= 0.5;
        }
        if !accepted {
            // No descent along the Gauss-Newton direction: at the optimum to
            // rounding.
            return Some(terms(&s.cur, cost, chol));
        }
    }
    let chol = normal_matrix(p, &s.cur).cholesky();
    Some(terms(&s.cur, cost, chol))
}

/// J^T V^-1 J at `w`.
pub(super) fn normal_matrix(p: usize, w: &Work) -> DMatrix<f64> {
    let mut a = DMatrix::<f64>::zeros(p, p);
    for (row, vi) in w.jac.chunks_exact(p).zip(&w.v) {
        for j in 0..p {
            let rj = row[j] / vi;
            for k in 0..=j {
                a[(j, k)] += rj * row[k];
            }
        }
    }
    for j in 0..p {
        for k in 0..j {
            a[(k, j)] = a[(j, k)];
        }
    }
    a
}

/// The likelihood terms at `w`, with the Cholesky factor of J^T V^-1 J there
/// (None when it is singular: the REML term is then infinite).
pub(super) fn terms(w: &Work, chi2: f64, chol: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>) -> Inner {
    let ln_det = match chol {
        Some(c) => 2.0 * c.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::INFINITY,
    };
    Inner {
        sum_ln_v: sum_ln(&w.v),
        chi2,
        ln_det,
    }
}

/// sum ln v_i, with one logarithm per 8 terms: a product of 8 variances stays
/// a normal number unless they are extreme, and then each is taken alone.
pub(super) fn sum_ln(v: &[f64]) -> f64 {
    v.chunks(8)
        .map(|c| {
            let p: f64 = c.iter().product();
            if p.is_normal() {
                p.ln()
            } else {
                c.iter().map(|x| x.ln()).sum()
            }
        })
        .sum()
}

/// -2 log-likelihood without the 2 pi terms.
pub(super) fn deviance(inner: &Inner, likelihood: Likelihood) -> f64 {
    let ml = inner.sum_ln_v + inner.chi2;
    match likelihood {
        Likelihood::Ml => ml,
        Likelihood::Reml => ml + inner.ln_det,
    }
}
