//! Monte Carlo bands of Lf and tf over a grid of impact speeds.
//!
//! Each sample draws the eight inputs (v0 scatter, m, D0, rho_t, E, nu, Y0, mu)
//! and, for a fitted law, its coefficients jointly from the artifact's covariance
//! (theta = theta_hat + L z, L the Cholesky factor, z standard normal). The same
//! draws serve every grid speed (common random numbers), so the bands are smooth
//! in v0. Each band edge carries its Monte Carlo standard error from the order
//! statistics: half the distance between the sample quantiles at
//! n p +- sqrt(n p (1 - p)).

mod chunk;
mod prepared;
mod run;
mod sobol;
mod stats;
#[cfg(test)]
mod tests;

use super::McError;
use super::{Dist, ModelErrorDraw};
use crate::b0::NamedLaw;
use crate::cavity::A0Law;
use crate::fit::artifact::Artifact;
use crate::nose::Nose;
use chunk::*;
use prepared::*;
use stats::*;

pub use run::propagate;
pub use sobol::{sobol_depth, sobol_memory};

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

/// Options of a run, each checked as it is set: samples >= 1, percentiles in
/// (0, 100), a precision that is a positive length.
///
/// ```
/// use penfit::mc::McOptions;
/// let o = McOptions::default().with_samples(40_000)?.with_seed(7).with_percentiles(vec![5.0, 50.0, 95.0])?;
/// assert_eq!((o.samples(), o.seed(), o.percentiles()), (40_000, 7, &[5.0, 50.0, 95.0][..]));
/// assert!(McOptions::default().with_percentiles(vec![0.0, 50.0]).is_err());
/// # Ok::<(), penfit::mc::McError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct McOptions {
    samples: usize,
    seed: u64,
    threads: usize,
    percentiles: Vec<f64>,
    precision: Option<f64>,
    max_samples: usize,
}

impl Default for McOptions {
    /// 20,000 samples per speed, seed 20120322, every core, the 2.5, 50 and
    /// 97.5 percentiles, no precision target (at most 5,000,000 samples).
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

impl McOptions {
    /// Samples per grid speed (rounded up to whole chunks of 4096).
    ///
    /// # Errors
    /// [`McError::Request`] for 0.
    pub fn with_samples(mut self, samples: usize) -> Result<Self, McError> {
        if samples == 0 {
            return Err(McError::Request("expected at least 1 sample per speed".into()));
        }
        self.samples = samples;
        Ok(self)
    }

    /// The seed: the same seed gives the same draws, whatever the threads.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Worker threads (the numbers do not depend on it), within
    /// 1..=[`crate::threads::MAX_THREADS`].
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.threads = crate::threads::clamp(threads);
        self
    }

    /// The percentiles of the bands.
    ///
    /// # Errors
    /// [`McError::Request`] for an empty list or a percentile outside (0, 100).
    pub fn with_percentiles(mut self, percentiles: Vec<f64>) -> Result<Self, McError> {
        if percentiles.is_empty() {
            return Err(McError::Request("expected at least one percentile".into()));
        }
        if let Some(p) = percentiles.iter().find(|p| !(**p > 0.0 && **p < 100.0)) {
            return Err(McError::Request(format!("percentile {p} must be between 0 and 100")));
        }
        self.percentiles = percentiles;
        Ok(self)
    }

    /// Keep doubling the samples until every Lf band edge's Monte Carlo
    /// standard error is at most `precision` (m), using at most
    /// `max_samples`.
    ///
    /// # Errors
    /// [`McError::Request`] for a precision that is not a positive length.
    pub fn with_precision(mut self, precision: f64, max_samples: usize) -> Result<Self, McError> {
        if !(precision.is_finite() && precision > 0.0) {
            return Err(McError::Request(format!(
                "the precision must be a positive length (m), got {precision}"
            )));
        }
        self.precision = Some(precision);
        self.max_samples = max_samples;
        Ok(self)
    }

    /// Samples per grid speed.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The percentiles of the bands.
    pub fn percentiles(&self) -> &[f64] {
        &self.percentiles
    }

    /// The precision asked for (m), if any.
    pub fn precision(&self) -> Option<f64> {
        self.precision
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
