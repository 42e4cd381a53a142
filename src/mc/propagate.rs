//! Monte Carlo bands of Lf and tf over a grid of impact speeds.
//!
//! Each sample draws the eight inputs (v0 scatter, m, D0, rho_t, E, nu, Y0, mu)
//! and, for a fitted law, its coefficients jointly from the artifact's covariance
//! (theta = theta_hat + L z, L the Cholesky factor, z standard normal). The same
//! draws serve every grid speed (common random numbers), so the bands are smooth
//! in v0. Each band edge carries its Monte Carlo standard error from the order
//! statistics: half the distance between the sample quantiles at
//! n p +- sqrt(n p (1 - p)).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};
use rand_distr::{Distribution, StandardNormal};

use super::{chunk_rng, kernel, order, Dist, ModelErrorDraw, CHUNK};
use crate::b0::{B0Law, NamedLaw};
use crate::cavity::A0Law;
use crate::fit::artifact::Artifact;
use crate::fit::LawForm;
use crate::nose::Nose;
use crate::solver::{closed_form_stop, Inertia, Motion, SolverChoice, Stop};

/// Where b0 comes from.
#[derive(Debug, Clone)]
pub enum LawDraw {
    /// A fixed law (no coefficient uncertainty).
    Fixed(NamedLaw),
    /// A fitted law whose coefficients are drawn from its covariance.
    Artifact(Box<Artifact>),
}

/// The inputs of a propagation (SI). Distributions of v0 are the scatter added
/// to each grid speed (Fixed(0) for none).
#[derive(Debug, Clone)]
pub struct McInputs {
    /// Grid of impact speeds (m/s).
    pub speeds: Vec<f64>,
    /// Scatter of v0 about each grid speed.
    pub v0_scatter: Dist,
    /// m (kg).
    pub mass: Dist,
    /// D0 (m).
    pub diameter: Dist,
    /// rho_t (kg/m^3).
    pub density: Dist,
    /// E (Pa).
    pub youngs_modulus: Dist,
    /// nu.
    pub poisson_ratio: Dist,
    /// Y0 (Pa).
    pub yield_stress: Dist,
    /// mu.
    pub friction: Dist,
    /// The nose.
    pub nose: Nose,
    /// The A0 law.
    pub a0: A0Law,
    /// The b0 law.
    pub law: LawDraw,
    /// The model error drawn on top (none for a confidence band).
    pub model_error: ModelErrorDraw,
}

impl McInputs {
    /// Every input fixed at the values of `target` and `projectile` (no v0
    /// scatter); set the fields that should be random afterwards.
    pub fn nominal(
        target: &crate::Target,
        projectile: &crate::Projectile,
        speeds: Vec<f64>,
        a0: A0Law,
        law: LawDraw,
    ) -> Self {
        McInputs {
            speeds,
            v0_scatter: Dist::Fixed(0.0),
            mass: Dist::Fixed(projectile.mass()),
            diameter: Dist::Fixed(projectile.diameter()),
            density: Dist::Fixed(target.density()),
            youngs_modulus: Dist::Fixed(target.youngs_modulus()),
            poisson_ratio: Dist::Fixed(target.poisson_ratio()),
            yield_stress: Dist::Fixed(target.yield_stress()),
            friction: Dist::Fixed(projectile.friction()),
            nose: projectile.nose().clone(),
            a0,
            law,
            model_error: ModelErrorDraw::None,
        }
    }

    /// The eight scalar inputs, in draw order, with their names.
    pub fn dists(&self) -> [(&'static str, Dist); 8] {
        [
            ("v0", self.v0_scatter),
            ("m", self.mass),
            ("D0", self.diameter),
            ("rho_t", self.density),
            ("E", self.youngs_modulus),
            ("nu", self.poisson_ratio),
            ("Y0", self.yield_stress),
            ("mu", self.friction),
        ]
    }
}

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct McOptions {
    /// Samples per grid speed (rounded up to whole chunks of 4096).
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Worker threads (the numbers do not depend on it).
    pub threads: usize,
    /// Percentiles of the bands, in (0, 100).
    pub percentiles: Vec<f64>,
    /// Keep doubling the samples until every Lf band edge's MC standard error is
    /// at most this (m).
    pub precision: Option<f64>,
    /// The most samples `precision` may use.
    pub max_samples: usize,
}

impl Default for McOptions {
    fn default() -> Self {
        McOptions {
            samples: 20_000,
            seed: 20120322,
            threads: crate::threads::available(),
            percentiles: vec![2.5, 50.0, 97.5],
            precision: None,
            max_samples: 5_000_000,
        }
    }
}

/// One band edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandEdge {
    /// Percentile (0-100).
    pub percentile: f64,
    /// Value (SI).
    pub value: f64,
    /// Its Monte Carlo standard error (SI).
    pub mc_se: f64,
}

/// Bands at one grid speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Grid speed (m/s).
    pub v0: f64,
    /// Lf band edges (m).
    pub depth: Vec<BandEdge>,
    /// tf band edges (s).
    pub time: Vec<BandEdge>,
    /// Mean and sd of Lf (m) over the samples that stop.
    pub depth_mean: f64,
    /// See `depth_mean`.
    pub depth_sd: f64,
    /// Mean and sd of tf (s).
    pub time_mean: f64,
    /// See `time_mean`.
    pub time_sd: f64,
    /// Lf at the nominal inputs (m).
    pub depth_nominal: f64,
    /// First-order (delta-method) sd of Lf (m).
    pub delta_sd: f64,
    /// Whether Monte Carlo and first-order sd agree (within 10% plus MC noise).
    pub delta_agrees: bool,
    /// Samples drawn.
    pub samples: usize,
    /// Draws outside the model's domain (negative mass, b0 < 0, ...), left out.
    pub invalid: usize,
    /// Samples that never stop (no strength), counted as infinitely deep.
    pub never_stop: usize,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct McResult {
    /// One band per grid speed.
    pub bands: Vec<Band>,
    /// The seed used.
    pub seed: u64,
    /// Samples per grid speed.
    pub samples: usize,
    /// Plain-language notes (precision reached or not, disagreements).
    pub notes: Vec<String>,
}

/// b0 from a law's parameters, without allocating.
#[derive(Debug, Clone, Copy)]
enum FastLaw {
    Constant,
    Polynomial { center: f64, scale: f64 },
    Bounded { limit: f64 },
    MasriDurban,
}

struct Prepared {
    law: FastLaw,
    theta: Vec<f64>,
    chol: Option<DMatrix<f64>>,
    covariance: Option<DMatrix<f64>>,
    /// Nose factors when mu is fixed.
    fixed_factors: Option<(f64, f64)>,
}

fn prepare(inputs: &McInputs) -> Result<Prepared, String> {
    let (law, theta, covariance) = match &inputs.law {
        LawDraw::Fixed(named) => match &named.law {
            B0Law::Constant(c) => (FastLaw::Constant, vec![c.value()], None),
            B0Law::Polynomial(p) => (
                FastLaw::Polynomial {
                    center: p.center(),
                    scale: p.scale(),
                },
                p.coefficients().to_vec(),
                None,
            ),
            B0Law::Bounded(b) => (
                FastLaw::Bounded { limit: b.limit() },
                vec![b.amplitude(), b.speed_scale()],
                None,
            ),
            B0Law::MasriDurban(_) => (FastLaw::MasriDurban, vec![], None),
        },
        LawDraw::Artifact(a) => {
            let p = a.parameters.len();
            let cov = DMatrix::from_fn(p, p, |i, j| a.covariance[i][j]);
            let law = match a.law_form()? {
                LawForm::Constant => FastLaw::Constant,
                LawForm::Polynomial(_) => FastLaw::Polynomial {
                    center: a.center_m_s,
                    scale: a.scale_m_s,
                },
                LawForm::Bounded => FastLaw::Bounded { limit: 0.5 },
            };
            (law, a.parameters.clone(), Some(cov))
        }
    };
    let chol = match &covariance {
        Some(c) => Some(
            nalgebra::Cholesky::new(c.clone())
                .ok_or("the artifact's covariance is not positive definite, so its coefficients cannot be drawn")?
                .l(),
        ),
        None => None,
    };
    let fixed_factors = match inputs.friction {
        Dist::Fixed(mu) => {
            let f = inputs.nose.factors(mu).map_err(|e| e.to_string())?;
            Some((f.ka, f.kb))
        }
        _ => None,
    };
    Ok(Prepared {
        law,
        theta,
        chol,
        covariance,
        fixed_factors,
    })
}

fn law_b0(law: &FastLaw, theta: &[f64], v0: f64) -> f64 {
    match *law {
        FastLaw::Constant => theta[0],
        FastLaw::Polynomial { center, scale } => {
            let u = (v0 - center) / scale;
            theta.iter().rev().fold(0.0, |acc, c| acc * u + c)
        }
        FastLaw::Bounded { limit } => {
            if theta[1] > 0.0 {
                limit + theta[0] * (-v0 / theta[1]).exp()
            } else {
                f64::NAN
            }
        }
        FastLaw::MasriDurban => f64::NAN,
    }
}

/// The model at one set of inputs: Some(stop) or None if outside its domain.
fn evaluate(inputs: &McInputs, prep: &Prepared, x: &[f64; 8], theta: &[f64]) -> Option<Stop> {
    evaluate_scaled(inputs, prep, x, theta, 1.0)
}

/// As [`evaluate`], with b0 multiplied by `b0_factor` (a model-error draw).
fn evaluate_scaled(inputs: &McInputs, prep: &Prepared, x: &[f64; 8], theta: &[f64], b0_factor: f64) -> Option<Stop> {
    let [v0, m, d, rho, e, nu, y0, mu] = *x;
    let domain =
        v0 >= 0.0 && m > 0.0 && d > 0.0 && rho > 0.0 && e > 0.0 && nu > -1.0 && nu < 0.5 && y0 >= 0.0 && mu >= 0.0;
    if !(domain && x.iter().all(|v| v.is_finite())) {
        return None;
    }
    let (ka, kb) = match prep.fixed_factors {
        Some(f) => f,
        None => {
            let f = inputs.nose.factors(mu).ok()?;
            (f.ka, f.kb)
        }
    };
    let a0 = inputs.a0.a0_from(e, nu, y0).ok()?;
    let strength = a0.map_or(0.0, |a| a * y0);
    let area = std::f64::consts::PI * d * d / 4.0;
    let f0 = area * ka * strength;
    if let FastLaw::MasriDurban = prep.law {
        let c = (e / rho).sqrt();
        let (pc1, pc2) = crate::b0::MasriDurban.pc_from(nu, y0 / e);
        let per = area * kb * rho;
        let motion = Motion::new(
            m,
            v0,
            f0,
            Inertia::Linear {
                k0: per * pc1,
                k1: per * pc2 / c,
            },
        )
        .ok()?;
        return motion.solve(SolverChoice::Auto, 1e-8).ok().map(|r| r.stop);
    }
    let b0 = law_b0(&prep.law, theta, v0) * b0_factor;
    if !(b0.is_finite() && b0 >= 0.0) {
        return None;
    }
    Some(closed_form_stop(m, v0, f0, area * kb * rho * b0))
}

/// The law's coefficients in one chunk: drawn per sample (one column per
/// coefficient) or, when the law is not drawn, the same for every sample.
#[derive(Clone, Copy)]
enum Theta<'a> {
    Columns(&'a [Vec<f64>]),
    Fixed(&'a [f64]),
}

impl Theta<'_> {
    /// The number of coefficients.
    fn len(&self) -> usize {
        match self {
            Theta::Columns(cols) => cols.len(),
            Theta::Fixed(theta) => theta.len(),
        }
    }

    /// The coefficients of sample `s` into `out`.
    fn sample_into(&self, s: usize, out: &mut [f64]) {
        match self {
            Theta::Columns(cols) => {
                for (t, col) in out.iter_mut().zip(cols.iter()) {
                    *t = col[s];
                }
            }
            Theta::Fixed(theta) => out.copy_from_slice(theta),
        }
    }
}

/// b0 per sample at speeds `v0`, from the law's coefficients; NaN where the
/// law is undefined (the checked path then rejects the sample). With fixed
/// coefficients the arithmetic is the same, operation for operation, so the
/// numbers do not depend on which form the chunk holds.
fn law_b0_column(law: &FastLaw, theta: Theta, v0: &[f64], out: &mut Vec<f64>) {
    out.clear();
    match (*law, theta) {
        (FastLaw::Constant, Theta::Columns(t)) => out.extend_from_slice(&t[0]),
        (FastLaw::Constant, Theta::Fixed(t)) => out.resize(v0.len(), t[0]),
        (FastLaw::Polynomial { center, scale }, theta) => {
            // Horner's rule a pass per coefficient over the (L1-resident)
            // column, so each pass vectorises across samples.
            let inv = 1.0 / scale;
            out.extend(v0.iter().map(|&v| (v - center) * inv));
            let u: Vec<f64> = std::mem::take(out);
            let top = theta.len() - 1;
            match theta {
                Theta::Columns(t) => out.extend_from_slice(&t[top]),
                Theta::Fixed(t) => out.resize(u.len(), t[top]),
            }
            for j in (0..top).rev() {
                match theta {
                    Theta::Columns(t) => {
                        for ((o, &ui), &ci) in out.iter_mut().zip(&u).zip(&t[j]) {
                            *o = *o * ui + ci;
                        }
                    }
                    Theta::Fixed(t) => {
                        let c = t[j];
                        for (o, &ui) in out.iter_mut().zip(&u) {
                            *o = *o * ui + c;
                        }
                    }
                }
            }
        }
        (FastLaw::Bounded { limit }, theta) => {
            let mut t = [0.0; 2];
            out.extend(v0.iter().enumerate().map(|(s, &v)| {
                theta.sample_into(s, &mut t);
                let [a, scale] = t;
                if scale > 0.0 {
                    limit + a * (-v / scale).exp()
                } else {
                    f64::NAN
                }
            }))
        }
        (FastLaw::MasriDurban, _) => out.resize(v0.len(), f64::NAN),
    }
}

/// One chunk's share of the output columns: for each grid speed, its slots of
/// Lf (m) and tf (s). A draw outside the model's domain leaves NaN in both.
struct ChunkOut<'a> {
    depth: Vec<&'a mut [f64]>,
    time: Vec<&'a mut [f64]>,
}

/// What one chunk counted, per grid speed.
struct ChunkCounts {
    /// Draws outside the model's domain (their slots hold NaN).
    invalid: Vec<usize>,
    /// Samples that never stop (their slots hold infinity).
    never: Vec<usize>,
    /// Samples the column kernel computed (the rest took the checked path).
    kernel: Vec<usize>,
}

/// One worker's buffers, reused from chunk to chunk.
#[derive(Default)]
struct Scratch {
    cols: [Vec<f64>; 8],
    theta: Vec<Vec<f64>>,
    ka: Vec<f64>,
    kb: Vec<f64>,
    forces: kernel::Forces,
    /// ln(Y0/median) per sample when the draws give it (a lognormal Y0).
    ln_yield: Vec<f64>,
    v0: Vec<f64>,
    b0: Vec<f64>,
    /// exp(tau z) per sample: the model error's factor on Lf or b0.
    error: Vec<f64>,
}

/// One chunk: the inputs are drawn column by column (v0 scatter, m, D0, rho_t,
/// E, nu, Y0, mu, then the law's coefficients sample by sample), then Lf and tf
/// come from the vectorised kernel, with the checked scalar path for the samples
/// it leaves out. The results go straight into the chunk's slots of the output
/// columns (`out`, `count` slots per speed), so nothing is copied afterwards.
fn run_chunk(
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
    // same numbers as before it existed.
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
fn b0_factor(model_error: Option<ModelErrorDraw>, factors: &[f64], s: usize) -> f64 {
    match model_error {
        Some(ModelErrorDraw::LnB0(_)) => factors[s],
        _ => 1.0,
    }
}

/// The positions (h = (n - 1) p, R type 7) a band edge and its MC error need.
fn positions(n: usize, percentiles: &[f64]) -> Vec<(f64, f64, f64)> {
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
fn edges(data: &mut [f64], percentiles: &[f64]) -> Vec<BandEdge> {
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
fn mean_sd(x: &[f64]) -> (f64, f64) {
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
fn delta(inputs: &McInputs, prep: &Prepared, v: f64) -> (f64, f64) {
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

/// Runs the propagation. `progress(done, total)` is called as chunks finish.
///
/// # Errors
/// A message if an input distribution is invalid, the law cannot be prepared,
/// or no speed or percentile is given.
pub fn propagate(
    inputs: &McInputs,
    options: &McOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<McResult, String> {
    if inputs.speeds.is_empty() {
        return Err("no impact speeds to propagate at".into());
    }
    if let Some(p) = options.percentiles.iter().find(|p| !(**p > 0.0 && **p < 100.0)) {
        return Err(format!("percentile {p} must be between 0 and 100"));
    }
    for (name, d) in inputs.dists() {
        d.validate().map_err(|e| format!("{name}: {e}"))?;
    }
    if let Some(p) = options.precision {
        if !(p.is_finite() && p > 0.0) {
            return Err(format!("the precision must be a positive length (m), got {p}"));
        }
    }
    let g = inputs.speeds.len();
    // Lf and tf columns at every speed, and the copies the statistics sort.
    let memory = |n: usize| {
        crate::error::check_memory(
            || format!("{n} samples at each of {g} speeds"),
            (2.0 * g as f64 + 2.0) * n as f64 * 8.0,
        )
    };
    let mut samples = options.samples.max(CHUNK);
    memory(samples.div_ceil(CHUNK) * CHUNK).map_err(|e| e.to_string())?;
    let prep = prepare(inputs)?;
    let mut notes = Vec::new();
    // The output columns, one per grid speed, chunk after chunk (NaN where a
    // draw fell outside the domain). A chunk's draws depend only on the seed and
    // the chunk's index, so when `--precision` doubles the count the chunks
    // already run are kept and only the new ones are sampled.
    let mut depth_raw: Vec<Vec<f64>> = vec![Vec::new(); g];
    let mut time_raw: Vec<Vec<f64>> = vec![Vec::new(); g];
    let mut counts: Vec<ChunkCounts> = Vec::new();
    loop {
        let chunks = samples.div_ceil(CHUNK);
        samples = chunks * CHUNK;
        let first = counts.len();
        for col in depth_raw.iter_mut().chain(time_raw.iter_mut()) {
            if col.is_empty() {
                // Zeroed pages from the allocator: the workers touch them first,
                // so the page faults are shared between the threads.
                *col = vec![0.0; samples];
            } else {
                col.resize(samples, 0.0);
            }
        }
        let mut shares: Vec<ChunkOut> = (first..chunks)
            .map(|_| ChunkOut {
                depth: Vec::with_capacity(g),
                time: Vec::with_capacity(g),
            })
            .collect();
        for (d, t) in depth_raw.iter_mut().zip(time_raw.iter_mut()) {
            let new_slots = d[first * CHUNK..]
                .chunks_mut(CHUNK)
                .zip(t[first * CHUNK..].chunks_mut(CHUNK));
            for (share, (ds, ts)) in shares.iter_mut().zip(new_slots) {
                share.depth.push(ds);
                share.time.push(ts);
            }
        }
        let shares: Vec<Mutex<Option<ChunkOut>>> = shares.into_iter().map(|s| Mutex::new(Some(s))).collect();
        let results: Vec<Mutex<Option<ChunkCounts>>> = (first..chunks).map(|_| Mutex::new(None)).collect();
        let next = AtomicUsize::new(first);
        let done = AtomicUsize::new(first);
        std::thread::scope(|s| {
            for _ in 0..crate::threads::clamp(options.threads).min(chunks - first) {
                s.spawn(|| {
                    let mut scratch = Scratch::default();
                    loop {
                        let c = next.fetch_add(1, Ordering::Relaxed);
                        if c >= chunks {
                            break;
                        }
                        let share = shares[c - first].lock().ok().and_then(|mut s| s.take());
                        if let Some(mut share) = share {
                            let r = run_chunk(inputs, &prep, options.seed, c, CHUNK, &mut scratch, &mut share);
                            if let Ok(mut slot) = results[c - first].lock() {
                                *slot = Some(r);
                            }
                        }
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1, chunks);
                    }
                });
            }
        });
        drop(shares);
        for r in results {
            counts.push(
                r.into_inner()
                    .ok()
                    .flatten()
                    .ok_or("a Monte Carlo worker stopped before its chunk was done")?,
            );
        }
        let mut bands = Vec::with_capacity(g);
        for k in 0..g {
            let invalid: usize = counts.iter().map(|c| c.invalid[k]).sum();
            let never: usize = counts.iter().map(|c| c.never[k]).sum();
            // The statistics reorder their data: with `--precision` the columns
            // may grow again, so they work on a copy; otherwise on the column.
            let column = |raw: &mut Vec<f64>| {
                let mut v = if options.precision.is_some() {
                    raw.clone()
                } else {
                    std::mem::take(raw)
                };
                if invalid > 0 {
                    v.retain(|x| !x.is_nan());
                }
                v
            };
            let (mut depth, mut time) = (column(&mut depth_raw[k]), column(&mut time_raw[k]));
            // Depth and time statistics side by side: after sampling, this is the
            // largest cost, and it would otherwise leave a core idle.
            let ((dm, dsd, depth_edges), (tm, tsd, time_edges)) = std::thread::scope(|s| {
                let d = s.spawn(|| {
                    let (m, sd) = mean_sd(&depth);
                    (m, sd, edges(&mut depth, &options.percentiles))
                });
                let (m, sd) = mean_sd(&time);
                let t = (m, sd, edges(&mut time, &options.percentiles));
                (d.join().unwrap_or((f64::NAN, f64::NAN, Vec::new())), t)
            });

            let (nominal, delta_sd) = delta(inputs, &prep, inputs.speeds[k]);
            let n = (samples - invalid).max(1) as f64;
            let agrees = if delta_sd == 0.0 {
                dsd < 1e-12 * dm.abs().max(1e-300)
            } else {
                (dsd / delta_sd - 1.0).abs() <= 0.1 + 3.0 / (2.0 * n).sqrt()
            };
            bands.push(Band {
                v0: inputs.speeds[k],
                depth: depth_edges,
                time: time_edges,
                depth_mean: dm,
                depth_sd: dsd,
                time_mean: tm,
                time_sd: tsd,
                depth_nominal: nominal,
                delta_sd,
                delta_agrees: agrees,
                samples,
                invalid,
                never_stop: never,
            });
        }
        let worst = bands
            .iter()
            .flat_map(|b| b.depth.iter().map(|e| e.mc_se))
            .fold(0.0, f64::max);
        match options.precision {
            Some(p) if worst > p && samples * 2 <= options.max_samples && memory(samples * 2).is_ok() => {
                samples *= 2;
                continue;
            }
            Some(p) if worst > p => notes.push(format!(
                "the requested precision {:.4} mm was not reached within {} samples, the most the sample and memory limits allow (worst band-edge MC error {:.4} mm)",
                p * 1e3,
                samples,
                worst * 1e3
            )),
            Some(p) => notes.push(format!("every Lf band edge is known to {:.4} mm or better (asked {:.4} mm) with {samples} samples", worst * 1e3, p * 1e3)),
            None => {}
        }
        for b in &bands {
            if !b.delta_agrees {
                notes.push(format!(
                    "at v0 = {:.3} km/s first-order propagation gives sd {:.3} mm against Monte Carlo {:.3} mm: the model is too nonlinear over the input spread for the delta method",
                    b.v0 / 1e3,
                    b.delta_sd * 1e3,
                    b.depth_sd * 1e3
                ));
            }
            if b.invalid > 0 {
                notes.push(format!(
                    "at v0 = {:.3} km/s, {} draws fell outside the model's domain and were left out",
                    b.v0 / 1e3,
                    b.invalid
                ));
            }
            if b.never_stop > 0 {
                notes.push(format!(
                    "at v0 = {:.3} km/s, {} samples never stop (no strength); they count as infinitely deep",
                    b.v0 / 1e3,
                    b.never_stop
                ));
            }
        }
        return Ok(McResult {
            bands,
            seed: options.seed,
            samples,
            notes,
        });
    }
}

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
/// A message if the law cannot be prepared or a draw falls outside the model's
/// domain (the indices would then be meaningless).
pub fn sobol_depth(
    inputs: &McInputs,
    v: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<(&'static str, super::SobolIndex)>, String> {
    sobol_memory(n).map_err(|e| e.to_string())?;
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
    let idx = super::sobol(f, &dists.map(|(_, d)| d), n, seed);
    if bad.load(Ordering::Relaxed) {
        return Err(format!("at v0 = {v} m/s some draws fall outside the model's domain (or never stop); narrow the input distributions"));
    }
    Ok(dists.iter().map(|(name, _)| *name).zip(idx).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::b0::LawLibrary;
    use crate::nose::Ogive;

    /// Lf and tf columns per grid speed, and the counts.
    type Columns = (Vec<Vec<f64>>, Vec<Vec<f64>>, ChunkCounts);

    /// One chunk run into fresh columns.
    fn chunk_columns(inputs: &McInputs, prep: &Prepared, seed: u64, chunk: usize, w: &mut Scratch) -> Columns {
        let g = inputs.speeds.len();
        let (mut depth, mut time) = (vec![vec![0.0; CHUNK]; g], vec![vec![0.0; CHUNK]; g]);
        let counts = run_chunk(
            inputs,
            prep,
            seed,
            chunk,
            CHUNK,
            w,
            &mut ChunkOut {
                depth: depth.iter_mut().map(Vec::as_mut_slice).collect(),
                time: time.iter_mut().map(Vec::as_mut_slice).collect(),
            },
        );
        (depth, time, counts)
    }

    /// Every sample of a chunk, taken one by one on the checked scalar path.
    fn scalar_chunk(inputs: &McInputs, prep: &Prepared, w: &Scratch, count: usize) -> Columns {
        let g = inputs.speeds.len();
        let (mut depth, mut time) = (vec![vec![f64::NAN; count]; g], vec![vec![f64::NAN; count]; g]);
        let mut counts = ChunkCounts {
            invalid: vec![0; g],
            never: vec![0; g],
            kernel: vec![0; g],
        };
        for (k, &v) in inputs.speeds.iter().enumerate() {
            for s in 0..count {
                let mut x: [f64; 8] = std::array::from_fn(|i| w.cols[i][s]);
                x[0] += v;
                let th: Vec<f64> = match prep.chol {
                    Some(_) => w.theta.iter().map(|c| c[s]).collect(),
                    None => prep.theta.clone(),
                };
                match evaluate(inputs, prep, &x, &th) {
                    Some(Stop::At { depth: d, time: t }) => (depth[k][s], time[k][s]) = (d, t),
                    Some(Stop::Never) => {
                        counts.never[k] += 1;
                        (depth[k][s], time[k][s]) = (f64::INFINITY, f64::INFINITY);
                    }
                    None => counts.invalid[k] += 1,
                }
            }
        }
        (depth, time, counts)
    }

    fn assert_same(inputs: &McInputs) {
        let prep = prepare(inputs).unwrap();
        let mut w = Scratch::default();
        let (fast_depth, fast_time, fast) = chunk_columns(inputs, &prep, 11, 3, &mut w);
        let (slow_depth, slow_time, slow) = scalar_chunk(inputs, &prep, &w, CHUNK);
        let kernel_path = fast.kernel[inputs.speeds.len() - 1];
        let strength = !matches!(inputs.yield_stress, Dist::Fixed(0.0));
        let inertia =
            !matches!(&inputs.law, LawDraw::Fixed(NamedLaw { law: B0Law::Constant(c), .. }) if c.value() == 0.0);
        assert_eq!(
            kernel_path > CHUNK / 2,
            strength && inertia,
            "{kernel_path} samples took the column kernel at the top speed"
        );
        assert_eq!(fast.invalid, slow.invalid);
        assert_eq!(fast.never, slow.never);
        for (what, fast, slow) in [("Lf", &fast_depth, &slow_depth), ("tf", &fast_time, &slow_time)] {
            for (a, b) in fast.iter().flatten().zip(slow.iter().flatten()) {
                assert!(
                    a == b || (a.is_nan() && b.is_nan()) || ((a - b) / b).abs() < 1e-14,
                    "{what} {a:e} vs {b:e}"
                );
            }
        }
    }

    fn base(law: &str) -> McInputs {
        McInputs {
            speeds: vec![1e-3, 300.0, 1500.0, 3000.0],
            v0_scatter: Dist::Normal { mean: 0.0, sd: 5.0 },
            mass: Dist::Normal { mean: 3.6e-3, sd: 2e-3 },
            diameter: Dist::Fixed(6.4e-3),
            density: Dist::Fixed(2710.0),
            youngs_modulus: Dist::Fixed(68.9e9),
            poisson_ratio: Dist::Uniform { low: 0.2, high: 0.45 },
            yield_stress: Dist::Uniform { low: 0.0, high: 0.6e9 },
            friction: Dist::Uniform { low: -0.02, high: 0.2 },
            nose: Nose::Ogive(Ogive::new(3.0).unwrap()),
            a0: A0Law::Bishop,
            law: LawDraw::Fixed(LawLibrary::shipped().resolve(law, Some("aluminium-1")).unwrap()),
            model_error: super::ModelErrorDraw::None,
        }
    }

    #[test]
    fn the_column_kernel_equals_the_checked_scalar_path_sample_by_sample() {
        // Wide spreads on purpose: negative masses and friction (outside the
        // domain), v0 near and below 0, a quartic that goes negative at low speed,
        // per-sample nose factors, and then no strength at all (never stops),
        // no inertia (b0 = 0) and a Tate A0.
        let mut cases = vec![base("quartic"), base("linear")];
        let mut none = base("quartic");
        none.yield_stress = Dist::Fixed(0.0);
        cases.push(none);
        let mut zero_b0 = base("quartic");
        zero_b0.law = LawDraw::Fixed(NamedLaw {
            name: "zero".into(),
            source: String::new(),
            target: None,
            law: B0Law::Constant(crate::b0::Constant::new(0.0).unwrap()),
        });
        zero_b0.a0 = A0Law::Tate;
        cases.push(zero_b0);
        for inputs in &cases {
            assert_same(inputs);
        }
        // E and nu fixed and a lognormal Y0: A0's logarithm comes from the
        // draws (ln Y0 = ln median + sigma z), for Bishop and Tate. (A spread
        // that reaches A0 near 0 would test only A0's own conditioning there:
        // d A0/A0 = -(2/3) (dY0/Y0)/A0.)
        for a0 in [A0Law::Bishop, A0Law::Tate] {
            let mut logs = base("quartic");
            logs.a0 = a0;
            logs.poisson_ratio = Dist::Fixed(0.33);
            logs.yield_stress = Dist::LogNormal {
                median: 0.4e9,
                sigma: 1.0,
            };
            assert_same(&logs);
            let mut w = Scratch::default();
            let (_, _, chunk) = chunk_columns(&logs, &prepare(&logs).unwrap(), 1, 0, &mut w);
            assert_eq!(w.ln_yield.len(), CHUNK, "the kernel took ln Y0 from the draws");
            assert!(chunk.invalid.iter().all(|&n| n > 0));
        }
        let prep = prepare(&cases[2]).unwrap();
        let (_, _, chunk) = chunk_columns(&cases[2], &prep, 1, 0, &mut Scratch::default());
        assert!(chunk.never.iter().all(|&n| n > 0), "no strength: samples never stop");
        let prep = prepare(&cases[0]).unwrap();
        let (depth, time, chunk) = chunk_columns(&cases[0], &prep, 1, 0, &mut Scratch::default());
        assert!(
            chunk.invalid.iter().all(|&n| n > 0),
            "negative masses are outside the domain"
        );
        for k in 0..cases[0].speeds.len() {
            let marked = depth[k]
                .iter()
                .zip(&time[k])
                .filter(|(d, t)| d.is_nan() && t.is_nan())
                .count();
            assert_eq!(
                marked, chunk.invalid[k],
                "each invalid draw leaves NaN in its slots, and only it"
            );
        }
    }
}
