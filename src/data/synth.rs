//! Synthetic depth-time histories from a known b0(v0) law, with stated Gaussian
//! noise and a seed, so fits can be checked against a truth. `penfit data synth`
//! writes them with `truth.toml` beside them.
//!
//! Each shot: a flat-nosed (or given) projectile at one impact speed, `samples`
//! equally spaced times from impact to the stop, depth = model + N(0, sigma^2),
//! the final depth observed with the same sigma and the stop time rounded to
//! `time_resolution`.

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use super::shot::{Dataset, Observation, Shot, ShotHistory, Source, Uncertainty};
use crate::b0::NamedLaw;
use crate::cavity::A0Law;
use crate::error::PhysicsError;
use crate::projectile::Projectile;
use crate::scene::{PreparedScene, Scene};
use crate::target::Target;

/// What to generate.
#[derive(Debug, Clone)]
pub struct SynthSpec {
    /// Each target with the b0 law that is the truth for it.
    pub targets: Vec<(Target, NamedLaw)>,
    /// The projectile.
    pub projectile: Projectile,
    /// Impact speeds (m/s).
    pub speeds: Vec<f64>,
    /// Standard deviation of the depth noise (m).
    pub depth_noise: f64,
    /// Stop times are rounded to this step (s).
    pub time_resolution: f64,
    /// Samples per history.
    pub samples: usize,
    /// Seed of the noise.
    pub seed: u64,
}

/// The truth a synthetic set was made from, as written to truth.toml.
#[derive(Debug, Clone, Serialize)]
pub struct Truth {
    /// penfit's version.
    pub penfit_version: String,
    /// The seed.
    pub seed: u64,
    /// Depth noise sigma (mm).
    pub depth_noise_mm: f64,
    /// Stop-time rounding (us).
    pub time_resolution_us: f64,
    /// Samples per history.
    pub samples: usize,
    /// The A0 law used.
    pub a0: String,
    /// Per target: its b0 law and each shot's true b0, Lf and tf.
    pub target: Vec<TruthTarget>,
}

/// The truth for one target.
#[derive(Debug, Clone, Serialize)]
pub struct TruthTarget {
    /// Target name.
    pub name: String,
    /// Name of the b0 law.
    pub b0_law: String,
    /// Its source.
    pub b0_source: String,
    /// Shots: id, v0 (m/s), b0, Lf (mm), tf (us).
    pub shots: Vec<TruthShot>,
}

/// The truth for one shot.
#[derive(Debug, Clone, Serialize)]
pub struct TruthShot {
    /// Shot id.
    pub id: String,
    /// Impact velocity (m/s).
    pub impact_velocity_m_s: f64,
    /// True b0.
    pub b0: f64,
    /// True final depth (mm).
    pub final_depth_mm: f64,
    /// True stop time (us).
    pub stop_time_us: f64,
}

/// Generates the data set and its truth.
///
/// # Errors
/// [`PhysicsError`] if a scene is invalid (e.g. the law gives a negative b0).
pub fn generate(spec: &SynthSpec) -> Result<(Dataset, Truth), PhysicsError> {
    crate::error::positive("synthetic depth noise sigma (m)", spec.depth_noise)?;
    crate::error::positive("synthetic stop-time resolution (s)", spec.time_resolution)?;
    let mut rng = StdRng::seed_from_u64(spec.seed);
    let depth_noise = Normal::new(0.0, spec.depth_noise)
        .map_err(|_| crate::ParamError::new("depth noise (m)", spec.depth_noise, "> 0"))?;
    let mut shots = Vec::new();
    let mut truth = Truth {
        penfit_version: env!("CARGO_PKG_VERSION").into(),
        seed: spec.seed,
        depth_noise_mm: spec.depth_noise * 1e3,
        time_resolution_us: (spec.time_resolution * 1e6 * 1e9).round() / 1e9,
        samples: spec.samples,
        a0: A0Law::Bishop.label(),
        target: Vec::new(),
    };
    for (target, law) in &spec.targets {
        let scene = PreparedScene::new(Scene::new(
            target.clone(),
            spec.projectile.clone(),
            spec.speeds.clone(),
            law.clone(),
            A0Law::Bishop,
        ))?;
        let mut tt = TruthTarget {
            name: target.name().into(),
            b0_law: law.name.clone(),
            b0_source: law.source.clone(),
            shots: Vec::new(),
        };
        for &v0 in &spec.speeds {
            let p = scene.predict(v0)?;
            let (Some(lf), Some(tf)) = (p.result.stop.depth(), p.result.stop.time()) else {
                return Err(PhysicsError::NeedsEndTime);
            };
            let h = scene.history(v0, spec.samples, None)?;
            let depth = h.depth.iter().map(|d| d + depth_noise.sample(&mut rng)).collect();
            let id = format!("syn-{}-v{:04.0}", target.name(), v0);
            // 12 significant digits, like the tables: the truth is not changed by
            // last-bit differences in how the physics is evaluated.
            let tidy = |x: f64| format!("{x:.11e}").parse::<f64>().unwrap_or(x);
            tt.shots.push(TruthShot {
                id: id.clone(),
                impact_velocity_m_s: v0,
                b0: tidy(p.b0.at(v0)),
                final_depth_mm: tidy(lf * 1e3),
                stop_time_us: tidy(tf * 1e6),
            });
            shots.push(Shot {
                id,
                source: Source::Synthetic,
                target: target.clone(),
                projectile: spec.projectile.clone(),
                impact_velocity: v0,
                history: Some(ShotHistory {
                    time: h.time,
                    depth,
                    velocity: None,
                    deceleration: None,
                }),
                final_depth: Some(Observation {
                    value: lf + depth_noise.sample(&mut rng),
                    uncertainty: Uncertainty::StandardDeviation(spec.depth_noise),
                }),
                stop_time: Some(Observation {
                    value: (tf / spec.time_resolution).round() * spec.time_resolution,
                    uncertainty: Uncertainty::Resolution(spec.time_resolution),
                }),
                depth_noise: Some(spec.depth_noise),
                file: String::new(),
            });
        }
        truth.target.push(tt);
    }
    Ok((
        Dataset {
            shots,
            files: Vec::new(),
        },
        truth,
    ))
}
