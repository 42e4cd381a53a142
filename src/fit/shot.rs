//! One shot's b0 (and optionally A0) from its history or its final observations.
//!
//! Model: the closed-form motion with b0 constant during the shot (Shaw 2012),
//! L(t; b0, A0) and v(t; b0, A0), or Lf and tf. Residuals are scaled by each
//! block's noise sigma (stated, or estimated from the fit). Parameters are
//! theta = ln b0 (and ln A0), so both stay positive without bounds.
//!
//! Uncertainty: cov(theta) = s^2 (J^T J)^-1 with J the Jacobian of the scaled
//! residuals (s^2 = 1 when sigma is known, else SSE/(n-p)); intervals
//! exp(theta +- q se) with q the normal (known sigma) or Student-t (estimated)
//! quantile. Where the cost is visibly not quadratic over that interval, the
//! profile-likelihood interval is computed as well.
//!
//! Solver: a coarse grid and argmin's `BrentOpt` in ln b0 on an evenly spaced
//! subsample of at most ~64 rows find the basin cheaply; argmin's Gauss-Newton
//! with an Armijo backtracking line search then converges on all rows, using the
//! closed form's analytic derivatives in ln b0 and ln A0 (no finite differences).
//! Laws without a closed form fall back to central differences of the solver.

use argmin::core::{CostFunction, Executor, Jacobian, Operator, State};
use argmin::solver::brent::{BrentOpt, BrentRoot};
use argmin::solver::gaussnewton::GaussNewtonLS;
use argmin::solver::linesearch::{condition::ArmijoCondition, BacktrackingLineSearch};
use nalgebra::{DMatrix, DVector};

use super::error::FitError;
use super::stats::student_t_quantile;
use crate::b0::{B0Law, Constant, NamedLaw};
use crate::cavity::A0Law;
use crate::data::{Shot, Uncertainty};
use crate::scene::{PreparedScene, Scene};
use crate::solver::{closed_form_state, ClosedFormMotion, Rows, Sensitivity, Stop};
use std::cell::{Cell, RefCell};

/// Which observations to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FitData {
    /// The history if the shot has one, else the final observations.
    #[default]
    Auto,
    /// Depth and, if recorded, velocity against time.
    History,
    /// Depth against time only.
    Depth,
    /// Velocity against time only (the history must record velocity).
    Velocity,
    /// Final depth and stop time.
    Final,
}

/// Options of a per-shot fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShotFitOptions {
    /// A0 law (the starting value when A0 is fitted).
    pub a0: A0Law,
    /// Fit A0 too (only from a history).
    pub fit_a0: bool,
    /// Confidence level of the intervals.
    pub level: f64,
    /// What to fit.
    pub data: FitData,
    /// Compute profile intervals where the problem is visibly nonlinear.
    pub profile: bool,
}

impl Default for ShotFitOptions {
    fn default() -> Self {
        ShotFitOptions {
            a0: A0Law::Bishop,
            fit_a0: false,
            level: 0.95,
            data: FitData::Auto,
            profile: true,
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Best value.
    pub value: f64,
    /// Standard error (delta method: value * se of its logarithm).
    pub se: f64,
    /// Interval from the Jacobian: exp(theta +- q se_theta).
    pub interval: (f64, f64),
    /// Profile-likelihood interval, where computed.
    pub profile: Option<(f64, f64)>,
}

impl Estimate {
    /// The interval to report: the profile one where it was computed.
    pub fn best_interval(&self) -> (f64, f64) {
        self.profile.unwrap_or(self.interval)
    }
}

/// The result of one shot's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ShotFit {
    /// Shot id.
    pub shot_id: String,
    /// Impact speed (m/s).
    pub v0: f64,
    /// "history" or "final observations".
    pub data: &'static str,
    /// b0.
    pub b0: Estimate,
    /// A0, if fitted.
    pub a0: Option<Estimate>,
    /// Number of observations.
    pub n: usize,
    /// Degrees of freedom n - p.
    pub dof: usize,
    /// RMS of the first block's unscaled residuals (depth, or velocity for a
    /// velocity-only fit), in SI.
    pub residual_rms: f64,
    /// What `residual_rms` measures.
    pub residual_quantity: crate::units::Quantity,
    /// Whether the noise was stated (normal quantiles) or estimated (Student t).
    pub sigma_known: bool,
    /// Condition number of the scaled Jacobian.
    pub condition: f64,
    /// Correlation of ln b0 and ln A0, if both were fitted.
    pub correlation: Option<f64>,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Plain-language cautions.
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Depth,
    Velocity,
    FinalDepth,
    StopTime,
}

#[derive(Debug, Clone)]
struct Block {
    kind: Kind,
    t: Vec<f64>,
    y: Vec<f64>,
    sigma: Option<f64>,
}

#[derive(Debug, Clone)]
struct Model {
    m: f64,
    v0: f64,
    f0_per_a0: f64,
    k_per_b0: f64,
    blocks: Vec<Block>,
    /// Sigma used for each block (stated or estimated).
    scale: Vec<f64>,
    /// ln A0 when A0 is held fixed.
    fixed_ln_a0: f64,
}

impl Model {
    fn n(&self) -> usize {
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

    fn eval(&self, ln_b0: f64, ln_a0: f64) -> Eval {
        let mut e = Eval::default();
        self.eval_into(ln_b0, ln_a0, &mut e);
        e
    }

    fn half_ssq(&self, ln_b0: f64, ln_a0: f64) -> f64 {
        self.eval(ln_b0, ln_a0).half_ssq()
    }
}

/// Scaled residuals and the Jacobian's columns (ln b0, ln A0) at one point.
#[derive(Debug, Clone, Default)]
struct Eval {
    r: Vec<f64>,
    jb: Vec<f64>,
    ja: Vec<f64>,
}

impl Eval {
    fn half_ssq(&self) -> f64 {
        0.5 * self.r.iter().map(|r| r * r).sum::<f64>()
    }

    /// The Jacobian with one column (ln b0) or two (ln b0, ln A0).
    fn jacobian(&self, fit_a0: bool) -> DMatrix<f64> {
        if fit_a0 {
            DMatrix::from_fn(self.r.len(), 2, |i, j| if j == 0 { self.jb[i] } else { self.ja[i] })
        } else {
            DMatrix::from_column_slice(self.r.len(), 1, &self.jb)
        }
    }
}

struct OneParam<'a> {
    model: &'a Model,
    ln_a0: Option<f64>,
    offset: f64,
}

impl CostFunction for OneParam<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, theta: &f64) -> Result<f64, argmin::core::Error> {
        let c = match self.ln_a0 {
            Some(a) => self.model.half_ssq(*theta, a),
            None => best_a0_for(self.model, *theta).1,
        };
        Ok(c - self.offset)
    }
}

/// For a fixed ln b0, the ln A0 that minimises the cost, and that cost.
fn best_a0_for(model: &Model, ln_b0: f64) -> (f64, f64) {
    struct A0Cost<'a>(&'a Model, f64);
    impl CostFunction for A0Cost<'_> {
        type Param = f64;
        type Output = f64;
        fn cost(&self, a: &f64) -> Result<f64, argmin::core::Error> {
            Ok(self.0.half_ssq(self.1, *a))
        }
    }
    let a0 = model.fixed_ln_a0;
    let solver = BrentOpt::new(a0 - 3.0, a0 + 3.0).set_tolerance(1e-8, 1e-9);
    match Executor::new(A0Cost(model, ln_b0), solver)
        .configure(|s| s.max_iters(200))
        .run()
    {
        Ok(r) => (r.state.get_best_param().copied().unwrap_or(a0), r.state.get_best_cost()),
        Err(_) => (a0, model.half_ssq(ln_b0, a0)),
    }
}

/// The least-squares problem for argmin's Gauss-Newton: ln b0 alone (A0 held
/// at `ln_a0`) or ln b0 and ln A0. Residuals and Jacobian come from one pass;
/// the last point is cached because argmin asks for them separately.
struct LeastSquares<'a> {
    model: &'a Model,
    fit_a0: bool,
    ln_a0: f64,
    cache: RefCell<Option<(Vec<f64>, Eval)>>,
    passes: Cell<usize>,
    /// Half the sum of squares at the first point asked for (the start).
    start_cost: Cell<Option<f64>>,
}

impl<'a> LeastSquares<'a> {
    fn new(model: &'a Model, fit_a0: bool, ln_a0: f64) -> Self {
        LeastSquares {
            model,
            fit_a0,
            ln_a0,
            cache: RefCell::new(None),
            passes: Cell::new(0),
            start_cost: Cell::new(None),
        }
    }

    fn point(&self, p: &DVector<f64>) -> (f64, f64) {
        (p[0], if self.fit_a0 { p[1] } else { self.ln_a0 })
    }

    fn with<T>(&self, p: &DVector<f64>, f: impl FnOnce(&Eval) -> T) -> T {
        let mut cache = self.cache.borrow_mut();
        if !matches!(&*cache, Some((q, _)) if q.as_slice() == p.as_slice()) {
            let (b, a) = self.point(p);
            self.passes.set(self.passes.get() + 1);
            let e = self.model.eval(b, a);
            if self.start_cost.get().is_none() {
                self.start_cost.set(Some(e.half_ssq()));
            }
            *cache = Some((p.as_slice().to_vec(), e));
        }
        f(&cache.as_ref().expect("filled just above").1)
    }
}

impl Operator for LeastSquares<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &DVector<f64>) -> Result<DVector<f64>, argmin::core::Error> {
        Ok(self.with(p, |e| DVector::from_column_slice(&e.r)))
    }
}

impl Jacobian for LeastSquares<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &DVector<f64>) -> Result<DMatrix<f64>, argmin::core::Error> {
        Ok(self.with(p, |e| e.jacobian(self.fit_a0)))
    }
}

/// Polishes (ln b0, ln A0) on every row with argmin's Gauss-Newton and a
/// backtracking line search; A0 moves only if `fit_a0`. `tol` bounds the
/// change of the residual norm that ends it. Returns the start if Gauss-Newton
/// does not improve on it, with the evaluation there (usually the last one
/// Gauss-Newton made, so it costs no extra pass).
fn gauss_newton(
    model: &Model,
    fit_a0: bool,
    start: (f64, f64),
    tol: f64,
    evaluations: &mut usize,
) -> Result<((f64, f64), Eval), FitError> {
    let solver = GaussNewtonLS::new(BacktrackingLineSearch::new(
        ArmijoCondition::new(1e-4).map_err(|e| FitError::Optimiser(e.to_string()))?,
    ))
    .with_tolerance(tol)
    .map_err(|e| FitError::Optimiser(e.to_string()))?;
    let init = if fit_a0 {
        DVector::from_vec(vec![start.0, start.1])
    } else {
        DVector::from_vec(vec![start.0])
    };
    // One iteration first: from Brent's start it usually lands so close that
    // the next Gauss-Newton step, computed from the Jacobian already in hand,
    // is below a thousandth of a standard error; then the fit is done in two
    // passes over the rows instead of the three that a cost-change test needs.
    let mut start_cost = f64::INFINITY;
    let mut from = init;
    let mut last = None;
    for max_iters in [1, 100] {
        let problem = LeastSquares::new(model, fit_a0, start.1);
        let result = Executor::new(problem, solver.clone())
            .configure(|s| s.param(from.clone()).max_iters(max_iters))
            .run()
            .map_err(|e| {
                // A singular normal matrix: the residuals do not change with the
                // parameters over these samples.
                let e = e.to_string();
                if e.contains("Non-invertible") {
                    FitError::Degenerate(format!(
                        "the data do not constrain b0{}: over these samples the model's depth hardly changes with it (too few or too early samples)",
                        if fit_a0 { " and A0" } else { "" }
                    ))
                } else {
                    FitError::Optimiser(e)
                }
            })?;
        let problem = result
            .problem
            .problem
            .as_ref()
            .ok_or_else(|| FitError::Optimiser("Gauss-Newton lost its problem".into()))?;
        *evaluations += problem.passes.get();
        if start_cost.is_infinite() {
            start_cost = problem.start_cost.get().unwrap_or(f64::INFINITY);
        }
        let best = result
            .state
            .get_best_param()
            .ok_or_else(|| FitError::Optimiser("Gauss-Newton returned no parameter".into()))?
            .clone();
        let end = problem.point(&best);
        let cached = problem.cache.borrow_mut().take();
        let at_end = match cached {
            Some((q, e)) if q.as_slice() == best.as_slice() => e,
            _ => {
                *evaluations += 1;
                model.eval(end.0, end.1)
            }
        };
        let converged = max_iters > 1 || step_is_negligible(&at_end, fit_a0);
        last = Some((end, at_end));
        if converged {
            break;
        }
        from = best;
    }
    let (end, at_end) = last.ok_or_else(|| FitError::Optimiser("Gauss-Newton did not run".into()))?;
    let finite = end.0.is_finite() && end.1.is_finite();
    Ok(if finite && at_end.half_ssq() <= start_cost {
        (end, at_end)
    } else {
        *evaluations += 1;
        (start, model.eval(start.0, start.1))
    })
}

/// Whether the Gauss-Newton step from this evaluation is below 1e-3 of each
/// parameter's standard error (so taking it would not change any reported
/// digit that matters); false if the normal matrix is singular.
fn step_is_negligible(e: &Eval, fit_a0: bool) -> bool {
    let j = e.jacobian(fit_a0);
    let r = DVector::from_column_slice(&e.r);
    let Some(inv) = (j.transpose() * &j).try_inverse() else {
        return false;
    };
    let step = &inv * (j.transpose() * r);
    let dof = (e.r.len() as f64 - j.ncols() as f64).max(1.0);
    let s2 = (2.0 * e.half_ssq() / dof).max(f64::MIN_POSITIVE);
    step.iter()
        .enumerate()
        .all(|(i, d)| d.is_finite() && d.abs() <= 1e-3 * (s2 * inv[(i, i)]).sqrt())
}

/// Search range of ln b0: b0 in [1e-3, 50].
const LN_B0_RANGE: (f64, f64) = (-6.907_755_278_982_137, 3.912_023_005_428_146);

fn build_model(shot: &Shot, options: &ShotFitOptions) -> Result<(Model, &'static str), FitError> {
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
    let (use_depth, use_velocity) = match options.data {
        FitData::Depth => (true, false),
        FitData::Velocity => (false, true),
        _ => (true, true),
    };
    let mut blocks = Vec::new();
    let data = if use_history {
        let h = shot
            .history
            .as_ref()
            .ok_or_else(|| fail("has no history to fit".into()))?;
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
                return Err(fail(
                    "has no velocity history to fit (no velocity_<unit> column)".into(),
                ))
            }
            _ => {}
        }
        "history"
    } else {
        if options.fit_a0 {
            return Err(fail(
                "A0 and b0 together need a history; final observations fix only one combination".into(),
            ));
        }
        let sd = |u: Uncertainty, what: &str| {
            u.standard_deviation().ok_or_else(|| {
                fail(format!(
                    "the {what} has no stated uncertainty; give its _sd_<unit> or _resolution_<unit> column"
                ))
            })
        };
        let lf = shot
            .final_depth
            .ok_or_else(|| fail("has neither a history nor a final depth".into()))?;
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
        blocks.push(Block {
            kind: Kind::FinalDepth,
            t: vec![],
            y: vec![lf.value],
            sigma: Some(sd(lf.uncertainty, "final depth")?),
        });
        if let Some(tf) = shot.stop_time {
            blocks.push(Block {
                kind: Kind::StopTime,
                t: vec![],
                y: vec![tf.value],
                sigma: Some(sd(tf.uncertainty, "stop time")?),
            });
        }
        "final observations"
    };
    let p = if options.fit_a0 { 2 } else { 1 };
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

/// Minimises over ln b0 at fixed ln A0: a coarse scan and Brent on a
/// subsample of about 64 rows per block, then Gauss-Newton on every row from
/// there (two or three passes, where Brent alone needs a dozen). `tol` bounds
/// the change of the residual norm that ends the polish.
fn fit_b0(model: &Model, ln_a0: f64, tol: f64, evaluations: &mut usize) -> Result<f64, FitError> {
    let start = brent_b0(model, ln_a0, evaluations)?;
    Ok(gauss_newton(model, false, (start, ln_a0), tol, evaluations)?.0 .0)
}

/// Minimises over ln b0 at fixed ln A0 on a subsample: a coarse scan (12 points
/// over b0 in [1e-3, 50]), then Brent to 1e-4; the Gauss-Newton polish on every
/// row supplies the precision.
fn brent_b0(model: &Model, ln_a0: f64, evaluations: &mut usize) -> Result<f64, FitError> {
    let n = model.n();
    let stride = (n / 64).max(1);
    let coarse = Model {
        blocks: model
            .blocks
            .iter()
            .map(|b| {
                if b.t.is_empty() {
                    b.clone()
                } else {
                    Block {
                        t: b.t.iter().step_by(stride).copied().collect(),
                        y: b.y.iter().step_by(stride).copied().collect(),
                        ..b.clone()
                    }
                }
            })
            .collect(),
        ..model.clone()
    };
    let steps = 11;
    let (lo, hi) = LN_B0_RANGE;
    let grid: Vec<f64> = (0..=steps).map(|i| lo + (hi - lo) * i as f64 / steps as f64).collect();
    let costs: Vec<f64> = grid.iter().map(|&g| coarse.half_ssq(g, ln_a0)).collect();
    *evaluations += steps + 1;
    let best = costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i);
    let step = (hi - lo) / steps as f64;
    let solver = BrentOpt::new(grid[best] - step, grid[best] + step).set_tolerance(1e-4, 1e-5);
    let result = Executor::new(
        OneParam {
            model: &coarse,
            ln_a0: Some(ln_a0),
            offset: 0.0,
        },
        solver,
    )
    .configure(|s| s.max_iters(200))
    .run()
    .map_err(|e| FitError::Optimiser(e.to_string()))?;
    *evaluations += result.state.get_iter() as usize + 1;
    result
        .state
        .get_best_param()
        .copied()
        .ok_or_else(|| FitError::Optimiser("Brent returned no parameter".into()))
}

/// Where cost(theta) - cost_min reaches `delta`, on one side of the minimum.
fn profile_edge(
    model: &Model,
    ln_a0: Option<f64>,
    theta: f64,
    cmin: f64,
    delta: f64,
    step: f64,
    evaluations: &mut usize,
) -> Option<f64> {
    let f = OneParam {
        model,
        ln_a0,
        offset: cmin + delta,
    };
    let mut far = theta + step;
    for _ in 0..40 {
        *evaluations += 1;
        if f.cost(&far).ok()? > 0.0 {
            let (a, b) = if far > theta { (theta, far) } else { (far, theta) };
            let r = Executor::new(
                OneParam {
                    model,
                    ln_a0,
                    offset: cmin + delta,
                },
                BrentRoot::new(a, b, 1e-10),
            )
            .configure(|s| s.max_iters(200))
            .run()
            .ok()?;
            *evaluations += r.state.get_iter() as usize;
            return r.state.get_best_param().copied();
        }
        far = theta + (far - theta) * 2.0;
        if !(LN_B0_RANGE.0 - 5.0..=LN_B0_RANGE.1 + 5.0).contains(&far) {
            return None;
        }
    }
    None
}

/// Fits one shot.
///
/// # Errors
/// [`FitError`] when the shot lacks the data (no history, no stated
/// uncertainty on a final observation), there are too few observations for the
/// parameters and the noise, the fit is degenerate, or the optimiser fails.
pub fn fit_shot(shot: &Shot, options: &ShotFitOptions) -> Result<ShotFit, FitError> {
    let (mut model, data) = build_model(shot, options)?;
    let p = if options.fit_a0 { 2 } else { 1 };
    let n = model.n();
    let mut evaluations = 0usize;
    let mut warnings = Vec::new();
    // Several blocks of unknown noise: estimate each block's sigma from a fit of
    // that block alone, then fit jointly with those sigmas.
    let unknown_blocks = model.blocks.iter().filter(|b| b.sigma.is_none()).count();
    if unknown_blocks > 1 || (unknown_blocks == 1 && model.blocks.len() > 1) {
        for i in 0..model.blocks.len() {
            if model.blocks[i].sigma.is_some() {
                continue;
            }
            let alone = Model {
                blocks: vec![model.blocks[i].clone()],
                scale: vec![1.0],
                ..model.clone()
            };
            // sigma to about 1e-6 relative: far below its own sampling error.
            let th = fit_b0(&alone, alone.fixed_ln_a0, 1e-4, &mut evaluations)?;
            let dof = alone.n().saturating_sub(p).max(1);
            model.scale[i] = (2.0 * alone.half_ssq(th, alone.fixed_ln_a0) / dof as f64)
                .sqrt()
                .max(f64::MIN_POSITIVE);
        }
    }
    let sigma_known = unknown_blocks == 0 || model.blocks.len() > 1;
    let ln_a0_fixed = model.fixed_ln_a0;
    // Brent on a subsample, then Gauss-Newton on every row (ln b0, or ln b0 and
    // ln A0). A change of 1e-8 in ||r|| (about sqrt(n)) moves the parameters by
    // under 1e-3 of their standard errors; a tighter stop costs passes and buys nothing.
    let start = brent_b0(&model, ln_a0_fixed, &mut evaluations)?;
    let ((theta_b, theta_a), at_best) =
        gauss_newton(&model, options.fit_a0, (start, ln_a0_fixed), 1e-8, &mut evaluations)?;
    // The pass at the optimum serves the cost, the residual RMS and the Jacobian.
    let r_best = &at_best.r;
    let cost = at_best.half_ssq();
    let dof = n - p;
    let s2 = if sigma_known {
        1.0
    } else {
        if dof == 0 {
            return Err(FitError::TooLittleData {
                what: format!("shot '{}': degrees of freedom to estimate the noise", shot.id),
                needed: p + 1,
                got: n,
            });
        }
        2.0 * cost / dof as f64
    };
    if s2.is_nan() || s2 <= 0.0 {
        return Err(FitError::Degenerate(format!(
            "shot '{}': the model fits the data exactly, so no honest interval exists",
            shot.id
        )));
    }
    let j = at_best.jacobian(options.fit_a0);
    let jtj = j.transpose() * &j;
    // One column has one singular value, so its condition number is 1 exactly.
    let condition = if j.ncols() == 1 {
        1.0
    } else {
        let svd = j.clone().svd(false, false);
        svd.singular_values.max() / svd.singular_values.min()
    };
    let cov = jtj
        .try_inverse()
        .filter(|c| c.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            FitError::Degenerate(format!(
                "shot '{}': the data do not constrain b0{} (singular Jacobian)",
                shot.id,
                if options.fit_a0 { " and A0" } else { "" }
            ))
        })?
        * s2;
    let q = student_t_quantile(options.level, if sigma_known { f64::INFINITY } else { dof as f64 });
    let se_b = cov[(0, 0)].max(0.0).sqrt();
    // Visible nonlinearity: the cost at theta +- q se differs from the quadratic prediction.
    let delta = if sigma_known {
        0.5 * q * q
    } else {
        cost * q * q / dof as f64
    };
    let nonlinear = |model: &Model, ln_a0: Option<f64>, theta: f64, se: f64, evaluations: &mut usize| -> bool {
        let f = OneParam {
            model,
            ln_a0,
            offset: cost,
        };
        *evaluations += 2;
        [theta - q * se, theta + q * se]
            .iter()
            .any(|t| f.cost(t).map_or(true, |c| ((c / delta) - 1.0).abs() > 0.1))
    };
    let ln_a0_for_profile = if options.fit_a0 { None } else { Some(theta_a) };
    let profile_b = if options.profile && nonlinear(&model, ln_a0_for_profile, theta_b, se_b, &mut evaluations) {
        let lo = profile_edge(
            &model,
            ln_a0_for_profile,
            theta_b,
            cost,
            delta,
            -q * se_b,
            &mut evaluations,
        );
        let hi = profile_edge(
            &model,
            ln_a0_for_profile,
            theta_b,
            cost,
            delta,
            q * se_b,
            &mut evaluations,
        );
        let interval = (lo.map_or(0.0, f64::exp), hi.map_or(f64::INFINITY, f64::exp));
        warnings.push(format!(
            "the fit is visibly nonlinear in b0: the profile-likelihood interval [{:.4}, {:.4}] is reported{}",
            interval.0,
            interval.1,
            if lo.is_none() || hi.is_none() {
                " (open: the data do not bound b0 on one side)"
            } else {
                ""
            }
        ));
        Some(interval)
    } else {
        None
    };
    let b0 = Estimate {
        value: theta_b.exp(),
        se: theta_b.exp() * se_b,
        interval: ((theta_b - q * se_b).exp(), (theta_b + q * se_b).exp()),
        profile: profile_b,
    };
    if theta_b <= LN_B0_RANGE.0 + 0.05 || theta_b >= LN_B0_RANGE.1 - 0.05 {
        warnings.push(format!(
            "b0 = {:.4} is at the edge of the search range [0.001, 50]: the data do not constrain it",
            b0.value
        ));
    }
    let (a0, correlation) = if options.fit_a0 {
        let se_a = cov[(1, 1)].max(0.0).sqrt();
        let corr = cov[(0, 1)] / (se_a * se_b);
        if corr.abs() > 0.995 {
            warnings.push(format!(
                "ln b0 and ln A0 are almost perfectly correlated (r = {corr:.4}): this history cannot separate them"
            ));
        }
        // The history must reach the slow part, where the strength term dominates.
        if let Some(t_last) = model
            .blocks
            .iter()
            .filter(|b| !b.t.is_empty())
            .filter_map(|b| b.t.last().copied())
            .reduce(f64::max)
        {
            let (_, v_last) = closed_form_state(
                model.m,
                model.v0,
                model.f0_per_a0 * theta_a.exp(),
                model.k_per_b0 * theta_b.exp(),
                t_last,
            );
            if v_last > 0.5 * model.v0 {
                warnings.push(format!(
                    "A0 is not identifiable from this history: it ends before the projectile slows down (v = {:.0}% of v0 at the last sample)",
                    100.0 * v_last / model.v0
                ));
            }
        }
        (
            Some(Estimate {
                value: theta_a.exp(),
                se: theta_a.exp() * se_a,
                interval: ((theta_a - q * se_a).exp(), (theta_a + q * se_a).exp()),
                profile: None,
            }),
            Some(corr),
        )
    } else {
        (None, None)
    };
    let k = model.blocks[0].y.len();
    let residual_rms = (r_best[..k].iter().map(|x| (x * model.scale[0]).powi(2)).sum::<f64>() / k as f64).sqrt();
    Ok(ShotFit {
        shot_id: shot.id.clone(),
        v0: shot.impact_velocity,
        data,
        b0,
        a0,
        n,
        dof,
        residual_rms,
        residual_quantity: if model.blocks[0].kind == Kind::Velocity {
            crate::units::Quantity::Velocity
        } else {
            crate::units::Quantity::Length
        },
        sigma_known,
        condition,
        correlation,
        evaluations,
        warnings,
    })
}
