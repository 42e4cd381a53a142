//! b0(v0) across shots: constant, polynomial (linear is degree 1) or bounded.
//!
//! Points (v0_i, b0_i) are weighted by w_i = 1/se_i^2 from the per-shot fits.
//! Polynomials are solved by QR in the basis u = (v0 - c)/h that maps the data's
//! speed range onto [-1, 1], so m/s and km/s give the same law and the normal
//! equations are never formed. The bounded form 0.5 + d exp(-v0/v_s) is fitted
//! by Brent over ln v_s with d solved linearly at each v_s.
//!
//! Covariance: s^2 (X^T W X)^-1 with s^2 = chi^2/(n - p) (the per-shot
//! uncertainties are trusted up to a common factor, as in lmfit); intervals use
//! Student's t with n - p degrees of freedom.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use nalgebra::{DMatrix, DVector};

use super::error::FitError;
use super::stats::{student_t_quantile, weighted_least_squares};
use crate::b0::{B0Law, Bounded, Constant, Polynomial};
use crate::error::{ParseError, ParseKind};

/// A form of b0(v0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LawForm {
    /// One value.
    Constant,
    /// Polynomial of this degree (1 = linear).
    Polynomial(usize),
    /// 0.5 + d exp(-v0 / v_s).
    Bounded,
}

impl LawForm {
    /// Number of parameters.
    pub fn parameters(self) -> usize {
        match self {
            LawForm::Constant => 1,
            LawForm::Polynomial(d) => d + 1,
            LawForm::Bounded => 2,
        }
    }

    /// Name as printed and parsed: constant, linear, poly2, ..., bounded.
    pub fn label(self) -> String {
        match self {
            LawForm::Constant => "constant".into(),
            LawForm::Polynomial(1) => "linear".into(),
            LawForm::Polynomial(d) => format!("poly{d}"),
            LawForm::Bounded => "bounded".into(),
        }
    }

    /// Parses constant, linear, quadratic, cubic, quartic, polyN (N at most
    /// [`MAX_DEGREE`]), bounded.
    ///
    /// # Errors
    /// [`ParseError`] listing the forms.
    pub fn parse(text: &str) -> Result<LawForm, ParseError> {
        let t = text.trim().to_ascii_lowercase();
        Ok(match t.as_str() {
            "constant" => LawForm::Constant,
            "linear" => LawForm::Polynomial(1),
            "quadratic" => LawForm::Polynomial(2),
            "cubic" => LawForm::Polynomial(3),
            "quartic" => LawForm::Polynomial(4),
            "bounded" => LawForm::Bounded,
            _ => match t.strip_prefix("poly").and_then(|d| d.parse::<usize>().ok()) {
                Some(0) => LawForm::Constant,
                Some(d) if d <= MAX_DEGREE => LawForm::Polynomial(d),
                Some(d) => {
                    return Err(ParseError::new(
                        ParseKind::LawForm,
                        format!(
                            "law form '{text}' has degree {d}; expected a polynomial degree of at most {MAX_DEGREE}"
                        ),
                    ))
                }
                None => {
                    return Err(ParseError::new(
                        ParseKind::LawForm,
                        format!(
                            "law form '{text}' is not constant, linear, quadratic, cubic, quartic, polyN or bounded"
                        ),
                    ))
                }
            },
        })
    }
}

/// The highest polynomial degree a law may have. A b0 law over one target's
/// speeds has at most a few shots per coefficient past the quartic; beyond ten
/// the fit is interpolation, not a law.
pub const MAX_DEGREE: usize = 10;

/// One shot's b0, with its standard error.
#[derive(Debug, Clone, PartialEq)]
pub struct B0Point {
    /// The shot.
    pub shot_id: String,
    /// Impact speed (m/s).
    pub v0: f64,
    /// b0.
    pub b0: f64,
    /// Standard error of b0, if known.
    pub se: Option<f64>,
}

/// A fitted law.
#[derive(Debug, Clone, PartialEq)]
pub struct LawFit {
    /// The form.
    pub form: LawForm,
    /// Parameter names (c0, c1, ... in the scaled basis; d, v_s_m_s; b0).
    pub names: Vec<String>,
    /// Parameter values (SI for v_s).
    pub parameters: Vec<f64>,
    /// Their covariance.
    pub covariance: DMatrix<f64>,
    /// Student-t intervals of each parameter at `level`.
    pub intervals: Vec<(f64, f64)>,
    /// Confidence level of the intervals.
    pub level: f64,
    /// Polynomial basis centre (m/s).
    pub center: f64,
    /// Polynomial basis half-range (m/s).
    pub scale: f64,
    /// Speeds fitted (m/s).
    pub range: (f64, f64),
    /// Points.
    pub n: usize,
    /// n - p.
    pub dof: usize,
    /// Weighted residual sum of squares.
    pub chi2: f64,
    /// Condition number of the weighted design matrix (or Jacobian).
    pub condition: f64,
    /// Whether the points had standard errors (else unweighted).
    pub weighted: bool,
    /// Log-likelihood (Gaussian, common scale estimated).
    pub log_likelihood: f64,
    /// Leave-one-out CV: mean weighted squared prediction error.
    pub loo: f64,
    /// Plain-language cautions.
    pub warnings: Vec<String>,
}

impl LawFit {
    /// b0 at v0 (m/s).
    pub fn eval(&self, v0: f64) -> f64 {
        eval_form(self.form, &self.parameters, self.center, self.scale, v0)
    }

    /// d b0 / d parameters at v0.
    fn gradient(&self, v0: f64) -> Vec<f64> {
        match self.form {
            LawForm::Constant => vec![1.0],
            LawForm::Polynomial(d) => {
                let u = (v0 - self.center) / self.scale;
                (0..=d).map(|j| u.powi(j as i32)).collect()
            }
            LawForm::Bounded => {
                let (a, vs) = (self.parameters[0], self.parameters[1]);
                let e = (-v0 / vs).exp();
                vec![e, a * v0 / (vs * vs) * e]
            }
        }
    }

    /// Standard error of the fitted b0 at v0 (delta method).
    pub fn se(&self, v0: f64) -> f64 {
        let g = DVector::from_vec(self.gradient(v0));
        (g.transpose() * &self.covariance * &g)[(0, 0)].max(0.0).sqrt()
    }

    /// The confidence band of the fitted b0 at v0 (Student t, n - p dof).
    pub fn band(&self, v0: f64) -> (f64, f64) {
        let q = student_t_quantile(self.level, self.dof as f64);
        let (b, s) = (self.eval(v0), self.se(v0));
        (b - q * s, b + q * s)
    }

    /// Whether v0 lies outside the fitted speeds.
    pub fn extrapolates(&self, v0: f64) -> bool {
        v0 < self.range.0 || v0 > self.range.1
    }

    /// Number of parameters.
    pub fn p(&self) -> usize {
        self.parameters.len()
    }

    /// AIC = -2 ln L + 2k, k = p + 1 (the common scale).
    pub fn aic(&self) -> f64 {
        -2.0 * self.log_likelihood + 2.0 * (self.p() + 1) as f64
    }

    /// AICc = AIC + 2k(k+1)/(n-k-1); infinite when n <= k + 1.
    pub fn aicc(&self) -> f64 {
        let k = (self.p() + 1) as f64;
        let n = self.n as f64;
        if n - k - 1.0 <= 0.0 {
            f64::INFINITY
        } else {
            self.aic() + 2.0 * k * (k + 1.0) / (n - k - 1.0)
        }
    }

    /// BIC = -2 ln L + k ln n.
    pub fn bic(&self) -> f64 {
        -2.0 * self.log_likelihood + (self.p() + 1) as f64 * (self.n as f64).ln()
    }

    /// The fitted law as a b0 law the solvers use.
    ///
    /// # Errors
    /// [`FitError::Degenerate`] if the fitted parameters are not a valid law
    /// (e.g. a negative bounded amplitude).
    pub fn to_law(&self) -> Result<B0Law, FitError> {
        let bad = |e: crate::ParamError| FitError::Degenerate(e.to_string());
        Ok(match self.form {
            LawForm::Constant => B0Law::Constant(Constant::new(self.parameters[0]).map_err(bad)?),
            LawForm::Polynomial(_) => B0Law::Polynomial(
                Polynomial::centered(self.parameters.clone(), self.center, self.scale, Some(self.range))
                    .map_err(bad)?,
            ),
            LawForm::Bounded => B0Law::Bounded(Bounded::new(0.5, self.parameters[0], self.parameters[1]).map_err(bad)?),
        })
    }
}

/// d b0 / d parameters of `form` at v0 into `out` (one slot per parameter).
pub(crate) fn form_gradient(form: LawForm, p: &[f64], center: f64, scale: f64, v0: f64, out: &mut [f64]) {
    match form {
        LawForm::Constant => out[0] = 1.0,
        LawForm::Polynomial(_) => {
            let u = (v0 - center) / scale;
            let mut x = 1.0;
            for o in out.iter_mut() {
                *o = x;
                x *= u;
            }
        }
        LawForm::Bounded => {
            let e = (-v0 / p[1]).exp();
            out[0] = e;
            out[1] = p[0] * v0 / (p[1] * p[1]) * e;
        }
    }
}

/// b0 of `form` with parameters `p` at v0 (m/s).
pub(crate) fn eval_form(form: LawForm, p: &[f64], center: f64, scale: f64, v0: f64) -> f64 {
    match form {
        LawForm::Constant => p[0],
        LawForm::Polynomial(_) => {
            let u = (v0 - center) / scale;
            p.iter().rev().fold(0.0, |acc, c| acc * u + c)
        }
        LawForm::Bounded => 0.5 + p[0] * (-v0 / p[1]).exp(),
    }
}

/// Fits a law to points at confidence `level`.
///
/// # Errors
/// [`FitError::TooLittleData`] when there are fewer distinct speeds than
/// parameters, or no degree of freedom is left for an interval;
/// [`FitError::Degenerate`] when the points are fitted exactly (for example two
/// identical shots) or the bounded form does not fit (b0 below 0.5).
pub fn fit_law(points: &[B0Point], form: LawForm, level: f64) -> Result<LawFit, FitError> {
    let p = form.parameters();
    let n = points.len();
    if let Some(bad) = points
        .iter()
        .find(|x| !(x.v0.is_finite() && x.b0.is_finite() && x.se.is_none_or(|s| s.is_finite() && s > 0.0)))
    {
        return Err(FitError::Degenerate(format!(
            "shot '{}': b0 point is not finite or its standard error is not > 0",
            bad.shot_id
        )));
    }
    let mut speeds: Vec<f64> = points.iter().map(|x| x.v0).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1.0));
    if speeds.len() < p {
        return Err(FitError::TooLittleData {
            what: format!("a {} law has {p} parameter(s): distinct impact speeds", form.label()),
            needed: p,
            got: speeds.len(),
        });
    }
    if n < p + 1 {
        return Err(FitError::TooLittleData {
            what: format!(
                "a {} law with an interval: shots ({p} parameter(s) + 1 degree of freedom)",
                form.label()
            ),
            needed: p + 1,
            got: n,
        });
    }
    let weighted = points.iter().all(|x| x.se.is_some());
    let w = DVector::from_iterator(
        n,
        points.iter().map(|x| {
            if weighted {
                1.0 / x.se.unwrap_or(1.0).powi(2)
            } else {
                1.0
            }
        }),
    );
    let y = DVector::from_iterator(n, points.iter().map(|x| x.b0));
    let v: Vec<f64> = points.iter().map(|x| x.v0).collect();
    let range = (speeds[0], speeds[speeds.len() - 1]);
    let (center, scale) = match form {
        LawForm::Polynomial(_) if range.1 > range.0 => (0.5 * (range.0 + range.1), 0.5 * (range.1 - range.0)),
        _ => (0.0, 1.0),
    };
    let mut warnings = Vec::new();
    if !weighted {
        warnings.push("some points have no standard error: the fit is unweighted".into());
    }
    let (params, inv, chi2, condition) = match form {
        LawForm::Constant | LawForm::Polynomial(_) => {
            let x = DMatrix::from_fn(n, p, |i, j| ((v[i] - center) / scale).powi(j as i32));
            let (c, inv, chi2, cond) = weighted_least_squares(&x, &y, &w).ok_or_else(|| {
                FitError::Degenerate(format!("the {} design is singular for these speeds", form.label()))
            })?;
            (c.iter().copied().collect::<Vec<_>>(), inv, chi2, cond)
        }
        LawForm::Bounded => fit_bounded(&v, &y, &w)?,
    };
    let dof = n - p;
    if chi2.is_nan() || chi2 <= 1e-28 * y.norm_squared().max(f64::MIN_POSITIVE) {
        return Err(FitError::Degenerate(format!(
            "the {} law fits the {n} points exactly (identical or too few shots), so no honest interval exists",
            form.label()
        )));
    }
    let s2 = chi2 / dof as f64;
    let covariance = inv * s2;
    let q = student_t_quantile(level, dof as f64);
    let intervals: Vec<(f64, f64)> = (0..p)
        .map(|j| {
            let se = covariance[(j, j)].max(0.0).sqrt();
            (params[j] - q * se, params[j] + q * se)
        })
        .collect();
    let sum_ln_w: f64 = w.iter().map(|x| x.ln()).sum();
    let nf = n as f64;
    let log_likelihood = -0.5 * nf * ((2.0 * std::f64::consts::PI * chi2 / nf).ln() + 1.0) + 0.5 * sum_ln_w;
    let loo = leave_one_out(points, form, &v, &y, &w, center, scale, &params)?;
    let names = match form {
        LawForm::Constant => vec!["b0".to_string()],
        LawForm::Polynomial(d) => (0..=d).map(|j| format!("c{j}")).collect(),
        LawForm::Bounded => vec!["d".into(), "v_s_m_s".into()],
    };
    if form == LawForm::Bounded && params[0] < 0.0 {
        return Err(FitError::Degenerate(
            "the bounded form needs b0 above its limit 0.5; these points fall below it".into(),
        ));
    }
    Ok(LawFit {
        form,
        names,
        parameters: params,
        covariance,
        intervals,
        level,
        center,
        scale,
        range,
        n,
        dof,
        chi2,
        condition,
        weighted,
        log_likelihood,
        loo,
        warnings,
    })
}

/// The bounded form: Brent over ln v_s, d linear at each v_s.
fn fit_bounded(v: &[f64], y: &DVector<f64>, w: &DVector<f64>) -> Result<(Vec<f64>, DMatrix<f64>, f64, f64), FitError> {
    struct Chi2<'a>(&'a [f64], &'a DVector<f64>, &'a DVector<f64>);
    fn amplitude(v: &[f64], y: &DVector<f64>, w: &DVector<f64>, vs: f64) -> (f64, f64) {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..v.len() {
            let e = (-v[i] / vs).exp();
            num += w[i] * e * (y[i] - 0.5);
            den += w[i] * e * e;
        }
        let d = if den > 0.0 { num / den } else { 0.0 };
        let chi2 = (0..v.len())
            .map(|i| w[i] * (y[i] - 0.5 - d * (-v[i] / vs).exp()).powi(2))
            .sum();
        (d, chi2)
    }
    impl CostFunction for Chi2<'_> {
        type Param = f64;
        type Output = f64;
        fn cost(&self, ln_vs: &f64) -> Result<f64, argmin::core::Error> {
            Ok(amplitude(self.0, self.1, self.2, ln_vs.exp()).1)
        }
    }
    let vmax = v.iter().copied().fold(0.0, f64::max).max(1.0);
    let (lo, hi) = ((vmax / 100.0).ln(), (vmax * 100.0).ln());
    // Coarse scan for a bracket, then Brent.
    let grid: Vec<f64> = (0..=40).map(|i| lo + (hi - lo) * i as f64 / 40.0).collect();
    let best = grid
        .iter()
        .map(|g| amplitude(v, y, w, g.exp()).1)
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(20, |(i, _)| i);
    let step = (hi - lo) / 40.0;
    let r = Executor::new(
        Chi2(v, y, w),
        BrentOpt::new(grid[best] - step, grid[best] + step).set_tolerance(1e-10, 1e-12),
    )
    .configure(|s| s.max_iters(200))
    .run()
    .map_err(|e| FitError::Optimiser(e.to_string()))?;
    let vs = r.state.get_best_param().copied().unwrap_or(grid[best]).exp();
    let (d, chi2) = amplitude(v, y, w, vs);
    if best == 0 || best == 40 {
        return Err(FitError::Degenerate(
            "the bounded form's speed scale is not constrained by these points (it runs to the edge of its range)"
                .into(),
        ));
    }
    // Jacobian in (d, v_s) for the covariance.
    let n = v.len();
    let j = DMatrix::from_fn(n, 2, |i, k| {
        let e = (-v[i] / vs).exp();
        let g = if k == 0 { e } else { d * v[i] / (vs * vs) * e };
        g * w[i].sqrt()
    });
    let svd = j.clone().svd(false, false);
    let cond = svd.singular_values.max() / svd.singular_values.min();
    let inv = (j.transpose() * &j)
        .try_inverse()
        .ok_or_else(|| FitError::Degenerate("the bounded form's parameters are not separately determined".into()))?;
    Ok((vec![d, vs], inv, chi2, cond))
}

#[allow(clippy::too_many_arguments)]
fn leave_one_out(
    points: &[B0Point],
    form: LawForm,
    v: &[f64],
    y: &DVector<f64>,
    w: &DVector<f64>,
    center: f64,
    scale: f64,
    params: &[f64],
) -> Result<f64, FitError> {
    let n = points.len();
    match form {
        LawForm::Constant | LawForm::Polynomial(_) => {
            // Exact for linear least squares: e_i = r_i / (1 - h_ii).
            let p = form.parameters();
            let sw = w.map(f64::sqrt);
            let x = DMatrix::from_fn(n, p, |i, j| ((v[i] - center) / scale).powi(j as i32) * sw[i]);
            let qr = x.qr();
            let q = qr.q();
            let mut total = 0.0;
            for i in 0..n {
                let h = q.row(i).norm_squared();
                let r = y[i] - eval_form(form, params, center, scale, v[i]);
                total += w[i] * (r / (1.0 - h).max(1e-12)).powi(2);
            }
            Ok(total / n as f64)
        }
        LawForm::Bounded => {
            let mut total = 0.0;
            for i in 0..n {
                let others: Vec<f64> = (0..n).filter(|&k| k != i).map(|k| v[k]).collect();
                let yo = DVector::from_iterator(n - 1, (0..n).filter(|&k| k != i).map(|k| y[k]));
                let wo = DVector::from_iterator(n - 1, (0..n).filter(|&k| k != i).map(|k| w[k]));
                let pred = match fit_bounded(&others, &yo, &wo) {
                    Ok((p, _, _, _)) => eval_form(form, &p, 0.0, 1.0, v[i]),
                    Err(_) => return Ok(f64::INFINITY),
                };
                total += w[i] * (y[i] - pred).powi(2);
            }
            Ok(total / n as f64)
        }
    }
}
