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
