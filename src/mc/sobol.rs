//! Sobol sensitivity indices by the Saltelli (2010) first-order and Jansen (1999)
//! total-effect estimators.
//!
//! With independent matrices A and B (n x k) and AB_i = A with column i from B:
//! ```text
//! V    = Var(f(A), f(B))
//! S_i  = mean(f(B) (f(AB_i) - f(A))) / V          (Saltelli et al. 2010, Table 2 (b))
//! ST_i = mean((f(A) - f(AB_i))^2) / (2 V)          (Jansen 1999)
//! ```
//! Each index's Monte Carlo standard error is that of the mean of its terms,
//! divided by V. Outputs are centred on their pooled mean first: the estimators
//! are unchanged by a shift of f, but their variance grows with E[f]^2 (a depth
//! of 20 mm that varies by 0.6 mm would otherwise swamp S_i in noise).
//! Cost: n (k + 2) model evaluations.
//!
//! ## Reference
//! Saltelli, Annoni, Azzini, Campolongo, Ratto & Tarantola, Comput. Phys. Commun.
//! 181 (2010) 259-270.

use super::{chunk_rng, Dist};

/// One input's indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SobolIndex {
    /// First-order index.
    pub first: f64,
    /// Its MC standard error.
    pub first_se: f64,
    /// Total-effect index.
    pub total: f64,
    /// Its MC standard error.
    pub total_se: f64,
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|t| (t - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

/// Indices of each input of `f` under `inputs` (fixed inputs get 0), from `n`
/// base samples, seeded.
pub fn sobol<F: Fn(&[f64]) -> f64>(f: F, inputs: &[Dist], n: usize, seed: u64) -> Vec<SobolIndex> {
    let k = inputs.len();
    let mut rng_a = chunk_rng(seed, 1, 0);
    let mut rng_b = chunk_rng(seed, 2, 0);
    let a: Vec<Vec<f64>> = (0..n)
        .map(|_| inputs.iter().map(|d| d.sample(&mut rng_a)).collect())
        .collect();
    let b: Vec<Vec<f64>> = (0..n)
        .map(|_| inputs.iter().map(|d| d.sample(&mut rng_b)).collect())
        .collect();
    let mut fa: Vec<f64> = a.iter().map(|x| f(x)).collect();
    let mut fb: Vec<f64> = b.iter().map(|x| f(x)).collect();
    let m = fa.iter().chain(&fb).sum::<f64>() / (2 * n) as f64;
    fa.iter_mut().chain(fb.iter_mut()).for_each(|y| *y -= m);
    let var = fa.iter().chain(&fb).map(|y| y * y).sum::<f64>() / (2 * n - 1) as f64;
    (0..k)
        .map(|i| {
            if inputs[i].is_fixed() || var == 0.0 {
                return SobolIndex {
                    first: 0.0,
                    first_se: 0.0,
                    total: 0.0,
                    total_se: 0.0,
                };
            }
            let fab: Vec<f64> = (0..n)
                .map(|j| {
                    let mut x = a[j].clone();
                    x[i] = b[j][i];
                    f(&x) - m
                })
                .collect();
            let s1: Vec<f64> = (0..n).map(|j| fb[j] * (fab[j] - fa[j])).collect();
            let st: Vec<f64> = (0..n).map(|j| (fa[j] - fab[j]).powi(2) / 2.0).collect();
            let (s1m, s1se) = mean_se(&s1);
            let (stm, stse) = mean_se(&st);
            SobolIndex {
                first: s1m / var,
                first_se: s1se / var,
                total: stm / var,
                total_se: stse / var,
            }
        })
        .collect()
}
