//! Sobol indices of Lf for each input, and the memory they need.

use super::*;
use crate::solver::Stop;
use std::sync::atomic::Ordering;

/// Whether Sobol indices from `n` base samples fit in memory: two base
/// matrices of eight inputs (as boxed rows) and ten output columns.
///
/// # Errors
/// [`MemoryError`](crate::error::MemoryError) with the estimate.
pub fn sobol_memory(n: usize) -> Result<(), crate::error::MemoryError> {
    crate::error::check_memory(
        || format!("Sobol indices from {n} base samples"),
        n as f64 * (2.0 * (8.0 * 8.0 + 24.0) + 8.0 * 10.0),
    )
}

/// Sobol indices of Lf at grid speed `v` for each of the eight inputs (the law's
/// coefficients held at their fitted values), from `n` base samples.
///
/// # Errors
/// A message if `n` is below 2 (an index and its error need two samples),
/// the law cannot be prepared or a draw falls outside the model's domain
/// (the indices would then be meaningless).
pub fn sobol_depth(
    inputs: &McInputs,
    v: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<(&'static str, crate::mc::SobolIndex)>, McError> {
    if n < 2 {
        return Err(McError::Request(format!(
            "Sobol indices from {n} base sample(s): at least 2 are needed for an index and its error (a few thousand for two digits)"
        )));
    }
    sobol_memory(n)?;
    let prep = prepare(inputs)?;
    let dists = inputs.dists();
    let bad = std::sync::atomic::AtomicBool::new(false);
    let f = |x: &[f64]| {
        let mut y = [0.0; 8];
        y.copy_from_slice(x);
        y[0] += v;
        match evaluate(inputs, &prep, &y, &prep.theta) {
            Some(Stop::At { depth, .. }) => depth,
            _ => {
                bad.store(true, Ordering::Relaxed);
                0.0
            }
        }
    };
    let idx = crate::mc::sobol(f, &dists.map(|(_, d)| d), n, seed);
    if bad.load(Ordering::Relaxed) {
        return Err(McError::Domain { speed: v });
    }
    Ok(dists.iter().map(|(name, _)| *name).zip(idx).collect())
}
