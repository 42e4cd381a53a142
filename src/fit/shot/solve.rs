//! The optimisers of a shot's fit: a coarse scan and argmin's `BrentOpt` in
//! ln b0 on a subsample, argmin's Gauss-Newton with a backtracking line search
//! on every row, and `BrentRoot` for the edges of a profile interval.

use argmin::core::{CostFunction, Executor, Jacobian, Operator, State};
use argmin::solver::brent::{BrentOpt, BrentRoot};
use argmin::solver::gaussnewton::GaussNewtonLS;
use argmin::solver::linesearch::{condition::ArmijoCondition, BacktrackingLineSearch};
use nalgebra::{DMatrix, DVector};
use std::cell::{Cell, RefCell};

use super::model::{Block, Eval, Model};
use crate::fit::error::FitError;

/// The cost in ln b0 alone (A0 fixed at `ln_a0`, or profiled out where it is
/// None), less `offset`: what Brent minimises, or finds the root of.
pub(super) struct OneParam<'a> {
    pub(super) model: &'a Model,
    pub(super) ln_a0: Option<f64>,
    pub(super) offset: f64,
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
pub(super) fn gauss_newton(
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
pub(super) const LN_B0_RANGE: (f64, f64) = (-6.907_755_278_982_137, 3.912_023_005_428_146);

fn fit_b0(model: &Model, ln_a0: f64, tol: f64, evaluations: &mut usize) -> Result<f64, FitError> {
    let start = brent_b0(model, ln_a0, evaluations)?;
    Ok(gauss_newton(model, false, (start, ln_a0), tol, evaluations)?.0 .0)
}

/// Minimises over ln b0 at fixed ln A0 on a subsample: a coarse scan (12 points
/// over b0 in [1e-3, 50]), then Brent to 1e-4; the Gauss-Newton polish on every
/// row supplies the precision.
pub(super) fn brent_b0(model: &Model, ln_a0: f64, evaluations: &mut usize) -> Result<f64, FitError> {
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
pub(super) fn profile_edge(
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

/// Several blocks of unknown noise (or one beside blocks of stated noise):
/// estimates each such block's sigma from a fit of that block alone, so the
/// joint fit weighs the blocks by their own scatter. Returns whether the
/// joint fit's noise is then known (normal quantiles) rather than estimated
/// from its residuals (Student t).
pub(super) fn estimate_block_sigmas(model: &mut Model, p: usize, evaluations: &mut usize) -> Result<bool, FitError> {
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
            let th = fit_b0(&alone, alone.fixed_ln_a0, 1e-4, evaluations)?;
            let dof = alone.n().saturating_sub(p).max(1);
            model.scale[i] = (2.0 * alone.half_ssq(th, alone.fixed_ln_a0) / dof as f64)
                .sqrt()
                .max(f64::MIN_POSITIVE);
        }
    }
    Ok(unknown_blocks == 0 || model.blocks.len() > 1)
}
