//! The statistics of the output columns: band edges with their Monte Carlo
//! errors, mean and sd, and the delta method's first-order sd.

use nalgebra::DVector;

use super::super::{order, ModelErrorDraw};
use super::*;
use crate::solver::Stop;

/// The positions (h = (n - 1) p, R type 7) a band edge and its MC error need.
pub(super) fn positions(n: usize, percentiles: &[f64]) -> Vec<(f64, f64, f64)> {
    let nf = n as f64;
    percentiles
        .iter()
        .map(|&pc| {
            let p = pc / 100.0;
            let half = (nf * p * (1.0 - p)).sqrt();
            let h = |q: f64| (nf - 1.0).max(0.0) * q.clamp(0.0, 1.0);
            (h(p), h((nf * p - half) / nf), h((nf * p + half) / nf))
        })
        .collect()
}

/// Band edges from the order statistics (linear interpolation between ranks);
/// the MC error is half the distance between the quantiles at n p +- sqrt(n p (1-p)).
pub(super) fn edges(data: &mut [f64], percentiles: &[f64]) -> Vec<BandEdge> {
    if data.is_empty() {
        return percentiles
            .iter()
            .map(|&p| BandEdge {
                percentile: p,
                value: f64::NAN,
                mc_se: f64::NAN,
            })
            .collect();
    }
    let pos = positions(data.len(), percentiles);
    let mut ranks: Vec<usize> = pos
        .iter()
        .flat_map(|&(a, b, c)| [a, b, c])
        .flat_map(|h| [h.floor() as usize, h.ceil() as usize])
        .collect();
    let last = data.len() - 1;
    for r in ranks.iter_mut() {
        *r = (*r).min(last);
    }
    ranks.sort_unstable();
    ranks.dedup();
    let values = order::order_statistics(data, &ranks);
    let value = |r: usize| values[ranks.binary_search(&r.min(last)).unwrap_or(0)];
    let at = |h: f64| {
        let (lo, hi) = (h.floor() as usize, (h.ceil() as usize).min(last));
        let (a, b) = (value(lo), value(hi));
        if lo == hi || a == b {
            a
        } else {
            a + (h - lo as f64) * (b - a)
        }
    };
    percentiles
        .iter()
        .zip(&pos)
        .map(|(&pc, &(h, lo, hi))| BandEdge {
            percentile: pc,
            value: at(h),
            mc_se: 0.5 * (at(hi) - at(lo)),
        })
        .collect()
}

/// Mean and sd of the finite values, in one pass: sums of the values less the
/// first finite one, so a narrow spread about a large mean loses no digits.
pub(super) fn mean_sd(x: &[f64]) -> (f64, f64) {
    let Some(&shift) = x.iter().find(|v| v.is_finite()) else {
        return (f64::NAN, f64::NAN);
    };
    let (mut n, mut s1, mut s2) = (0usize, 0.0, 0.0);
    for &v in x {
        let finite = v.is_finite();
        let d = if finite { v - shift } else { 0.0 };
        n += usize::from(finite);
        s1 += d;
        s2 += d * d;
    }
    let nf = n as f64;
    let m = s1 / nf;
    let var = ((s2 - s1 * m) / (nf - 1.0).max(1.0)).max(0.0);
    (shift + m, var.sqrt())
}

/// First-order propagation of Lf at grid speed v: the nominal value and sd.
pub(super) fn delta(inputs: &McInputs, prep: &Prepared, v: f64) -> (f64, f64) {
    let dists = inputs.dists();
    let mut x0 = [0.0; 8];
    for (slot, (_, d)) in x0.iter_mut().zip(dists) {
        *slot = d.mean();
    }
    x0[0] += v;
    let lf = |x: &[f64; 8], theta: &[f64]| match evaluate(inputs, prep, x, theta) {
        Some(Stop::At { depth, .. }) => depth,
        _ => f64::NAN,
    };
    let nominal = lf(&x0, &prep.theta);
    let mut var = 0.0;
    for (i, (_, d)) in dists.iter().enumerate() {
        let sd = d.sd();
        if sd == 0.0 {
            continue;
        }
        let h = 1e-4 * sd;
        let (mut xp, mut xm) = (x0, x0);
        xp[i] += h;
        xm[i] -= h;
        let g = (lf(&xp, &prep.theta) - lf(&xm, &prep.theta)) / (2.0 * h);
        var += g * g * sd * sd;
    }
    if let Some(cov) = &prep.covariance {
        let p = prep.theta.len();
        let mut g = DVector::zeros(p);
        for j in 0..p {
            let h = 1e-4 * cov[(j, j)].sqrt().max(1e-12);
            let (mut tp, mut tm) = (prep.theta.clone(), prep.theta.clone());
            tp[j] += h;
            tm[j] -= h;
            g[j] = (lf(&x0, &tp) - lf(&x0, &tm)) / (2.0 * h);
        }
        var += (g.transpose() * cov * &g)[(0, 0)];
    }
    // The model error to first order: ln Lf moves by tau, or by tau d ln Lf / d ln b0.
    match inputs.model_error {
        ModelErrorDraw::None => {}
        ModelErrorDraw::LnDepth(tau) => var += (nominal * tau).powi(2),
        ModelErrorDraw::LnB0(tau) => {
            let h: f64 = 1e-4;
            let at = |f: f64| match evaluate_scaled(inputs, prep, &x0, &prep.theta, f) {
                Some(Stop::At { depth, .. }) => depth,
                _ => f64::NAN,
            };
            let g = (at((h).exp()) - at((-h).exp())) / (2.0 * h);
            var += (g * tau).powi(2);
        }
    }
    (nominal, var.max(0.0).sqrt())
}
