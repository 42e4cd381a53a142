//! The fit's model of one shot: observation blocks (depth or velocity
//! history, final depth, stop time), their noise scales, and the scaled
//! residuals with their Jacobian in ln b0 and ln A0.

use nalgebra::DMatrix;

use super::{FitData, ShotFitOptions};
use crate::b0::{B0Law, Constant, NamedLaw};
use crate::data::{Shot, Uncertainty};
use crate::fit::error::FitError;
use crate::scene::{PreparedScene, Scene};
use crate::solver::{ClosedFormMotion, Rows, Sensitivity, Stop};

/// What a block of observations measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    /// Depth against time.
    Depth,
    /// Velocity against time.
    Velocity,
    /// The final depth.
    FinalDepth,
    /// The stop time.
    StopTime,
}

/// One block of observations with one noise level: times (empty for a final
/// observation), values, and the stated sigma (None: estimated by the fit).
#[derive(Debug, Clone)]
pub(super) struct Block {
    pub(super) kind: Kind,
    pub(super) t: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) sigma: Option<f64>,
}

/// The closed-form motion of one shot and its observation blocks.
#[derive(Debug, Clone)]
pub(super) struct Model {
    /// Projectile mass (kg).
    pub(super) m: f64,
    /// Impact speed (m/s).
    pub(super) v0: f64,
    /// Strength force per unit A0 (N).
    pub(super) f0_per_a0: f64,
    /// Inertial coefficient per unit b0 (kg/m).
    pub(super) k_per_b0: f64,
    pub(super) blocks: Vec<Block>,
    /// Sigma used for each block (stated or estimated).
    pub(super) scale: Vec<f64>,
    /// ln A0 when A0 is held fixed.
    pub(super) fixed_ln_a0: f64,
}

impl Model {
    pub(super) fn n(&self) -> usize {
        self.blocks.iter().map(|b| b.y.len()).sum()
    }

    /// Scaled residuals and the Jacobian columns in ln b0 and ln A0, in one
    /// pass: the closed form's analytic derivatives ([`Sensitivity`]), batched.
    fn eval_into(&self, ln_b0: f64, ln_a0: f64, e: &mut Eval) {
        let n = self.n();
        for v in [&mut e.r, &mut e.jb, &mut e.ja] {
            v.clear();
            v.resize(n, 0.0);
        }
        let (f0, k) = (self.f0_per_a0 * ln_a0.exp(), self.k_per_b0 * ln_b0.exp());
        let Some(sens) = Sensitivity::new(self.m, self.v0, f0, k) else {
            // F0 or k zero, infinite or NaN at an extreme trial point: the general
            // closed form, with derivatives by central differences.
            self.residuals_slow(ln_b0, ln_a0, &mut e.r);
            let h = 1e-6;
            let mut plus = Vec::new();
            let mut minus = Vec::new();
            for (col, (db, da)) in [(&mut e.jb, (h, 0.0)), (&mut e.ja, (0.0, h))] {
                self.residuals_slow(ln_b0 + db, ln_a0 + da, &mut plus);
                self.residuals_slow(ln_b0 - db, ln_a0 - da, &mut minus);
                for ((c, p), m) in col.iter_mut().zip(&plus).zip(&minus) {
                    *c = (p - m) / (2.0 * h);
                }
            }
            return;
        };
        let mut at = 0;
        for (b, &sigma) in self.blocks.iter().zip(&self.scale) {
            let end = at + b.y.len();
            let (r, jb, ja) = (&mut e.r[at..end], &mut e.jb[at..end], &mut e.ja[at..end]);
            match b.kind {
                Kind::Depth | Kind::Velocity => {
                    let rows = Rows {
                        t: &b.t,
                        y: &b.y,
                        inv_sigma: 1.0 / sigma,
                        r,
                        d_ln_k: jb,
                        d_ln_f0: ja,
                    };
                    if b.kind == Kind::Depth {
                        sens.depth_rows(rows);
                    } else {
                        sens.velocity_rows(rows);
                    }
                }
                Kind::FinalDepth | Kind::StopTime => {
                    let (value, d) = if b.kind == Kind::FinalDepth {
                        sens.final_depth()
                    } else {
                        sens.stop_time()
                    };
                    r[0] = (value - b.y[0]) / sigma;
                    jb[0] = d[0] / sigma;
                    ja[0] = d[1] / sigma;
                }
            }
            at = end;
        }
    }

    /// Scaled residuals (model - data)/sigma at ln b0, ln A0, one state at a
    /// time: the fallback of [`Model::eval_into`].
    fn residuals_slow(&self, ln_b0: f64, ln_a0: f64, out: &mut Vec<f64>) {
        out.clear();
        let (f0, k) = (self.f0_per_a0 * ln_a0.exp(), self.k_per_b0 * ln_b0.exp());
        let motion = ClosedFormMotion::new(self.m, self.v0, f0, k);
        for (b, &s) in self.blocks.iter().zip(&self.scale) {
            match b.kind {
                Kind::Depth => out.extend(b.t.iter().zip(&b.y).map(|(&t, &y)| (motion.state(t).0 - y) / s)),
                Kind::Velocity => out.extend(b.t.iter().zip(&b.y).map(|(&t, &y)| (motion.state(t).1 - y) / s)),
                Kind::FinalDepth | Kind::StopTime => {
                    let v = match (motion.stop(), b.kind) {
                        (Stop::At { depth, .. }, Kind::FinalDepth) => depth,
                        (Stop::At { time, .. }, _) => time,
                        (Stop::Never, _) => f64::MAX.sqrt(),
                    };
                    out.push((v - b.y[0]) / s);
                }
            }
        }
    }

    pub(super) fn eval(&self, ln_b0: f64, ln_a0: f64) -> Eval {
        let mut e = Eval::default();
        self.eval_into(ln_b0, ln_a0, &mut e);
        e
    }

    pub(super) fn half_ssq(&self, ln_b0: f64, ln_a0: f64) -> f64 {
        self.eval(ln_b0, ln_a0).half_ssq()
    }

    /// RMS of the first block's unscaled residuals, from the scaled ones `r`.
    pub(super) fn first_block_rms(&self, r: &[f64]) -> f64 {
        let k = self.blocks[0].y.len();
        (r[..k].iter().map(|x| (x * self.scale[0]).powi(2)).sum::<f64>() / k as f64).sqrt()
    }
}

/// Scaled residuals and the Jacobian's columns (ln b0, ln A0) at one point.
#[derive(Debug, Clone, Default)]
pub(super) struct Eval {
    pub(super) r: Vec<f64>,
    pub(super) jb: Vec<f64>,
    pub(super) ja: Vec<f64>,
}

impl Eval {
    pub(super) fn half_ssq(&self) -> f64 {
        0.5 * self.r.iter().map(|r| r * r).sum::<f64>()
    }

    /// The Jacobian with one column (ln b0) or two (ln b0, ln A0).
    pub(super) fn jacobian(&self, fit_a0: bool) -> DMatrix<f64> {
        if fit_a0 {
            DMatrix::from_fn(self.r.len(), 2, |i, j| if j == 0 { self.jb[i] } else { self.ja[i] })
        } else {
            DMatrix::from_column_slice(self.r.len(), 1, &self.jb)
        }
    }
}
/// What a fit of `shot` with `options` uses: the observation blocks and the
/// name of the data ("history" or "final observations").
pub(super) fn build_model(shot: &Shot, options: &ShotFitOptions) -> Result<(Model, &'static str), FitError> {
    let fail = |message: String| FitError::Shot {
        shot: shot.id.clone(),
        message,
    };
    let law = NamedLaw {
        name: "fit".into(),
        source: String::new(),
        target: None,
        law: B0Law::Constant(Constant::new(1.0).map_err(|e| fail(e.to_string()))?),
    };
    let scene = PreparedScene::new(Scene::new(
        shot.target.clone(),
        shot.projectile.clone(),
        vec![shot.impact_velocity],
        law,
        options.a0,
    ))?;
    let a0 = scene
        .a0()
        .ok_or_else(|| fail("the target has no strength (Y0 = 0), so A0 cannot be used or fitted".into()))?;
    if a0 <= 0.0 {
        return Err(fail(
            "A0 is 0: the projectile never stops and b0 cannot be fitted from its stop".into(),
        ));
    }
    let use_history = match options.data {
        FitData::History | FitData::Depth | FitData::Velocity => true,
        FitData::Final => false,
        FitData::Auto => shot.history.is_some(),
    };
    let (blocks, data) = if use_history {
        (history_blocks(shot, options.data)?, "history")
    } else {
        if options.fit_a0 {
            return Err(fail(
                "A0 and b0 together need a history; final observations fix only one combination".into(),
            ));
        }
        (final_blocks(shot, &scene)?, "final observations")
    };
    check_enough(shot, &blocks, if options.fit_a0 { 2 } else { 1 }, use_history)?;
    let scale = blocks.iter().map(|b| b.sigma.unwrap_or(1.0)).collect();
    let model = Model {
        m: shot.projectile.mass(),
        v0: shot.impact_velocity,
        f0_per_a0: scene.strength_force() / a0,
        k_per_b0: scene.inertia_per_b0(),
        blocks,
        scale,
        fixed_ln_a0: a0.ln(),
    };
    Ok((model, data))
}

fn shot_error(shot: &Shot, message: impl Into<String>) -> FitError {
    FitError::Shot {
        shot: shot.id.clone(),
        message: message.into(),
    }
}

/// The depth block (with the stated depth noise, if any) and the velocity
/// block (noise to be estimated) of a history, as `data` selects them.
fn history_blocks(shot: &Shot, data: FitData) -> Result<Vec<Block>, FitError> {
    let (use_depth, use_velocity) = match data {
        FitData::Depth => (true, false),
        FitData::Velocity => (false, true),
        _ => (true, true),
    };
    let h = shot
        .history
        .as_ref()
        .ok_or_else(|| shot_error(shot, "has no history to fit"))?;
    let mut blocks = Vec::new();
    if use_depth {
        blocks.push(Block {
            kind: Kind::Depth,
            t: h.time.clone(),
            y: h.depth.clone(),
            sigma: shot.depth_noise,
        });
    }
    match (&h.velocity, use_velocity) {
        (Some(v), true) => blocks.push(Block {
            kind: Kind::Velocity,
            t: h.time.clone(),
            y: v.clone(),
            sigma: None,
        }),
        (None, true) if !use_depth => {
            return Err(shot_error(
                shot,
                "has no velocity history to fit (no velocity_<unit> column)",
            ))
        }
        _ => {}
    }
    Ok(blocks)
}

/// The final depth and, if recorded, the stop time, each with its stated
/// uncertainty. A depth beyond the strength-only reach (b0 = 0) is refused.
fn final_blocks(shot: &Shot, scene: &PreparedScene) -> Result<Vec<Block>, FitError> {
    let sd = |u: Uncertainty, what: &str| {
        u.standard_deviation().ok_or_else(|| {
            shot_error(
                shot,
                format!("the {what} has no stated uncertainty; give its _sd_<unit> or _resolution_<unit> column"),
            )
        })
    };
    let lf = shot
        .final_depth
        .ok_or_else(|| shot_error(shot, "has neither a history nor a final depth"))?;
    // b0 = 0 is the deepest the model reaches: the strength term alone.
    let reach = shot.projectile.mass() * shot.impact_velocity.powi(2) / (2.0 * scene.strength_force());
    if lf.value >= reach {
        return Err(FitError::Unreachable {
            shot: shot.id.clone(),
            depth_mm: lf.value * 1e3,
            strength_only_mm: reach * 1e3,
            v0: shot.impact_velocity,
        });
    }
    let mut blocks = vec![Block {
        kind: Kind::FinalDepth,
        t: vec![],
        y: vec![lf.value],
        sigma: Some(sd(lf.uncertainty, "final depth")?),
    }];
    if let Some(tf) = shot.stop_time {
        blocks.push(Block {
            kind: Kind::StopTime,
            t: vec![],
            y: vec![tf.value],
            sigma: Some(sd(tf.uncertainty, "stop time")?),
        });
    }
    Ok(blocks)
}

/// Refuses blocks with fewer informative observations than the `p`
/// parameters (plus one where a noise level must be estimated).
fn check_enough(shot: &Shot, blocks: &[Block], p: usize, use_history: bool) -> Result<(), FitError> {
    // A sample at the impact (t = 0, depth 0) is the same for every b0, so it
    // tells the fit nothing.
    let n: usize = blocks
        .iter()
        .map(|b| match b.kind {
            Kind::Depth | Kind::Velocity => b.t.iter().filter(|t| **t > 0.0).count(),
            _ => b.y.len(),
        })
        .sum();
    let what = if use_history {
        "history samples after the impact (t > 0)"
    } else {
        "observations"
    };
    if n < p {
        return Err(FitError::TooLittleData {
            what: format!("shot '{}': {what} for {p} parameter(s)", shot.id),
            needed: p,
            got: n,
        });
    }
    let unknown = blocks.iter().any(|b| b.sigma.is_none());
    if unknown && n <= p {
        return Err(FitError::TooLittleData {
            what: format!(
                "shot '{}': {what} to estimate the noise as well as {p} parameter(s)",
                shot.id
            ),
            needed: p + 1,
            got: n,
        });
    }
    Ok(())
}
