//! Uncertainty propagation: Monte Carlo bands on Lf and tf, first-order
//! (delta-method) propagation beside it, and Sobol sensitivity indices.
//!
//! Sampling uses rand 0.9's traits with the xoshiro256++ generator
//! (rand_xoshiro); normal and lognormal columns come from rand_distr 0.5's
//! ziggurat, the other distributions from rand_distr and their quantile
//! functions; statrs supplies only CDFs and quantiles.
//! Every run is seeded. Samples are drawn in fixed-size chunks, each chunk from
//! its own generator seeded by (seed, chunk), so the numbers do not depend on
//! the number of threads.
//!
//! Layout: `band` (confidence or prediction, and the model error), `distribution` (the input laws and their draws), `kernel` (the
//! column loops: the lognormal's exponential, F0 and k, Lf and tf), `order`
//! (exact order statistics of large samples), `propagate` (chunks, bands,
//! delta method), `sobol` (indices).

mod band;
mod distribution;
mod error;
mod kernel;
mod order;
mod propagate;
mod sobol;

pub use band::{BandKind, ModelErrorDraw};
pub use distribution::Dist;
pub use error::McError;
pub use propagate::{propagate, sobol_depth, sobol_memory, Band, BandEdge, LawDraw, McInputs, McOptions, McResult};
pub use sobol::{sobol, SobolIndex};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The Monte Carlo generator: xoshiro256++ (Blackman and Vigna 2018), a fast
/// generator of good statistical quality, fixed by name so a seed means the
/// same stream in every build.
pub type McRng = Xoshiro256PlusPlus;

/// Samples per chunk: the unit of work and of seeding.
pub const CHUNK: usize = 4096;

/// The generator for chunk `chunk` of stream `stream` under `seed` (SplitMix64
/// mixing, so neighbouring chunks get unrelated streams).
pub fn chunk_rng(seed: u64, stream: u64, chunk: u64) -> McRng {
    let mut z = seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ chunk.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    McRng::seed_from_u64(z ^ (z >> 31))
}
