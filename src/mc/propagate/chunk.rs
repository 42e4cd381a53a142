//! One chunk of samples: the inputs drawn column by column, then Lf and tf
//! from the vectorised kernel, written straight into the output columns.

use rand_distr::{Distribution, StandardNormal};

use super::super::{chunk_rng, kernel, Dist, ModelErrorDraw};
use super::*;
use crate::solver::Stop;

/// One chunk's share of the output columns: for each grid speed, its slots of
/// Lf (m) and tf (s). A draw outside the model's domain leaves NaN in both.
pub(super) struct ChunkOut<'a> {
    pub(super) depth: Vec<&'a mut [f64]>,
    pub(super) time: Vec<&'a mut [f64]>,
}

/// What one chunk counted, per grid speed.
pub(super) struct ChunkCounts {
    /// Draws outside the model's domain (their slots hold NaN).
    pub(super) invalid: Vec<usize>,
    /// Samples that never stop (their slots hold infinity).
    pub(super) never: Vec<usize>,
    /// Samples the column kernel computed (the rest took the checked path).
    pub(super) kernel: Vec<usize>,
}

/// One worker's buffers, reused from chunk to chunk.
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) cols: [Vec<f64>; 8],
    pub(super) theta: Vec<Vec<f64>>,
    pub(super) ka: Vec<f64>,
    pub(super) kb: Vec<f64>,
    pub(super) forces: kernel::Forces,
    /// ln(Y0/median) per sample when the draws give it (a lognormal Y0).
    pub(super) ln_yield: Vec<f64>,
    pub(super) v0: Vec<f64>,
    pub(super) b0: Vec<f64>,
    /// exp(tau z) per sample: the model error's factor on Lf or b0.
    pub(super) error: Vec<f64>,
}

/// One chunk: the inputs are drawn column by column (v0 scatter, m, D0, rho_t,
/// E, nu, Y0, mu, then the law's coefficients sample by sample), then Lf and tf
/// come from the vectorised kernel, with the checked scalar path for the samples
/// it leaves out. The results go straight into the chunk's slots of the output
/// columns (`out`, `count` slots per speed), so nothing is copied afterwards.
pub(super) fn run_chunk(
    inputs: &McInputs,
    prep: &Prepared,
    seed: u64,
    chunk: usize,
    count: usize,
    w: &mut Scratch,
    out: &mut ChunkOut,
) -> ChunkCounts {
    let g = inputs.speeds.len();
    assert!(
        out.depth.len() == g && out.time.len() == g,
        "one output column per grid speed"
    );
    let mut counts = ChunkCounts {
        invalid: vec![0; g],
        never: vec![0; g],
        kernel: vec![0; g],
    };
    let mut rng = chunk_rng(seed, 0, chunk as u64);
    // With E and nu fixed, A0 needs only ln Y0, which a lognormal Y0 gives
    // for free (index 6 is Y0 in `McInputs::dists`).
    let elastic = match (inputs.a0, inputs.youngs_modulus, inputs.poisson_ratio) {
        (A0Law::Bishop | A0Law::Tate, Dist::Fixed(e), Dist::Fixed(nu)) => Some((e, nu)),
        _ => None,
    };
    let mut median = None;
    for (i, (col, (_, d))) in w.cols.iter_mut().zip(inputs.dists()).enumerate() {
        col.resize(count, 0.0);
        if i == 6 && elastic.is_some() {
            median = d.fill_keeping_log(&mut rng, col, &mut w.ln_yield);
        } else {
            d.fill(&mut rng, col);
        }
    }
    let p = prep.theta.len();
    if let Some(l) = &prep.chol {
        w.theta.resize(p, Vec::new());
        for (col, &t) in w.theta.iter_mut().zip(&prep.theta) {
            col.clear();
            col.resize(count, t);
        }
        let mut z = vec![0.0; p];
        for s in 0..count {
            for zj in z.iter_mut() {
                *zj = Distribution::<f64>::sample(&StandardNormal, &mut rng);
            }
            for (i, col) in w.theta.iter_mut().enumerate() {
                col[s] += (0..=i).map(|j| l[(i, j)] * z[j]).sum::<f64>();
            }
        }
    }
    // The model error has a stream of its own, so a run without it draws the
    // same inputs as a run with it.
    let model_error = inputs.model_error.draw_factors(seed, chunk as u64, count, &mut w.error);
    let [scatter, mass, diameter, density, youngs, poisson, yield_stress, friction] = &w.cols;
    w.ka.clear();
    w.kb.clear();
    match prep.fixed_factors {
        Some((a, b)) => {
            w.ka.resize(count, a);
            w.kb.resize(count, b);
        }
        None => {
            for &mu in friction {
                let (a, b) = match inputs.nose.factors(mu) {
                    Ok(f) if mu >= 0.0 => (f.ka, f.kb),
                    _ => (f64::NAN, f64::NAN),
                };
                w.ka.push(a);
                w.kb.push(b);
            }
        }
    }
    kernel::forces(
        inputs.a0,
        &kernel::Columns {
            mass,
            diameter,
            density,
            youngs_modulus: youngs,
            poisson_ratio: poisson,
            yield_stress,
            ka: &w.ka,
            kb: &w.kb,
            ln_yield: match (elastic, median) {
                (Some((e, nu)), Some(median)) => Some((&w.ln_yield, e, nu, median)),
                _ => None,
            },
        },
        &mut w.forces,
    );
    let mut x = [0.0; 8];
    let mut th = vec![0.0; p];
    let theta = if prep.chol.is_some() {
        Theta::Columns(&w.theta)
    } else {
        Theta::Fixed(&prep.theta)
    };
    for (k, &v) in inputs.speeds.iter().enumerate() {
        w.v0.clear();
        w.v0.extend(scatter.iter().map(|s| v + s));
        law_b0_column(&prep.law, theta, &w.v0, &mut w.b0);
        if let Some(ModelErrorDraw::LnB0(_)) = model_error {
            for (b, f) in w.b0.iter_mut().zip(&w.error) {
                *b *= f;
            }
        }
        let (depth, time) = (&mut *out.depth[k], &mut *out.time[k]);
        kernel::stops(mass, &w.forces, &w.b0, &w.v0, depth, time);
        // A count without an early exit vectorises; most chunks have nothing
        // left for the checked path, and then the loop below is skipped.
        let left = depth.iter().map(|d| usize::from(d.is_nan())).sum::<usize>();
        counts.kernel[k] += count - left;
        if left > 0 {
            for s in 0..count {
                if !depth[s].is_nan() {
                    continue;
                }
                for (xi, col) in x.iter_mut().zip(&w.cols) {
                    *xi = col[s];
                }
                x[0] = w.v0[s];
                theta.sample_into(s, &mut th);
                (depth[s], time[s]) = match evaluate_scaled(inputs, prep, &x, &th, b0_factor(model_error, &w.error, s))
                {
                    // The physics never answers NaN; were it to, the sample would
                    // count as invalid rather than poison the band.
                    Some(Stop::At { depth, time }) if !(depth.is_nan() || time.is_nan()) => (depth, time),
                    Some(Stop::Never) => {
                        counts.never[k] += 1;
                        (f64::INFINITY, f64::INFINITY)
                    }
                    _ => {
                        counts.invalid[k] += 1;
                        (f64::NAN, f64::NAN)
                    }
                };
            }
        }
        if let Some(ModelErrorDraw::LnDepth(_)) = model_error {
            for (d, f) in depth.iter_mut().zip(&w.error) {
                *d *= f;
            }
        }
    }
    counts
}

/// The factor on b0 of sample `s`: its model-error draw in the ln-b0 form, else 1.
pub(super) fn b0_factor(model_error: Option<ModelErrorDraw>, factors: &[f64], s: usize) -> f64 {
    match model_error {
        Some(ModelErrorDraw::LnB0(_)) => factors[s],
        _ => 1.0,
    }
}
