//! b0(v0) laws calibrated on final depths, with a model-error term.
//!
//! Each shot contributes one observation, its final depth: the measured one
//! with its stated uncertainty, or, for a shot that has only a history, the
//! depth its per-shot b0 implies, with that b0's standard error carried through.
//! The law's coefficients, each source's model error and, optionally, A0 and an
//! offset of each further source's b0 are fitted together by REML
//! ([`super::random_effects`]) on
//! ```text
//! ln Lf_i = ln Lf(v0_i; b0 = f(v0_i; theta) exp(delta_s(i)), A0 exp(phi)) + eta_i + eps_i
//! ```
//! with `eta_i ~ N(0, tau_s(i)^2)` (the model error, [`ModelErrorForm::LnDepth`])
//! or `eta_i ~ N(0, tau^2 (d ln Lf / d ln b0)^2)` ([`ModelErrorForm::LnB0`]: a
//! scatter of b0 itself), and `eps_i` the shot's own measurement or numerical
//! error. `Lf` is the closed form of Shaw (2012), section 3:
//! `Lf = m/(2k) ln(1 + k v0^2 / F0)`, `k = (pi D0^2/4) kB rho_t b0`,
//! `F0 = (pi D0^2/4) kA A0 Y0`, whose logarithmic derivatives are
//! `d ln Lf / d ln k = rho(x) - 1` and `d ln Lf / d ln F0 = -rho(x)` with
//! `x = k v0^2 / F0` and `rho(x) = x / ((1 + x) ln(1 + x))`.

use super::error::FitError;
use super::law::{eval_form, fit_law, form_gradient, B0Point, LawFit, LawForm};
use super::random_effects::{
    fit_random_effects, fit_random_effects_near, tau_interval, Likelihood, MeanModel, Observations, RandomEffectsFit,
};
use super::shot::ShotFit;
use super::stats::student_t_quantile;
use crate::cavity::A0Law;
use crate::data::{Shot, Source};

/// Where the model error enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelErrorForm {
    /// A scatter of ln Lf about the law (the default): shots scatter by a
    /// share of their depth.
    LnDepth,
    /// A scatter of ln b0 about the law, carried to ln Lf by its derivative.
    LnB0,
}

impl ModelErrorForm {
    /// Name as printed and parsed: `ln-depth` or `ln-b0`.
    pub fn label(self) -> &'static str {
        match self {
            ModelErrorForm::LnDepth => "ln-depth",
            ModelErrorForm::LnB0 => "ln-b0",
        }
    }

    /// Parses `ln-depth` (also `depth`) or `ln-b0` (also `b0`).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "ln-depth" | "depth" | "lnlf" => Some(ModelErrorForm::LnDepth),
            "ln-b0" | "b0" => Some(ModelErrorForm::LnB0),
            _ => None,
        }
    }
}

/// One shot's final depth as the law fit sees it (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthObservation {
    /// The shot.
    pub shot_id: String,
    /// Where its data come from.
    pub source: Source,
    /// The nose, as written in files.
    pub nose: String,
    /// The target's name.
    pub target: String,
    /// Impact speed (m/s).
    pub v0: f64,
    /// Projectile mass (kg).
    pub mass: f64,
    /// F0 = (pi D0^2/4) kA A0 Y0 with the A0 law (N).
    pub strength_force: f64,
    /// k / b0 = (pi D0^2/4) kB rho_t (kg/m).
    pub inertia_per_b0: f64,
    /// The final depth (m).
    pub depth: f64,
    /// Its standard deviation (m).
    pub depth_sd: f64,
    /// Whether the depth comes from the shot's history fit, not a measurement.
    pub derived: bool,
}

impl DepthObservation {
    /// The shot's measured final depth, with F0 from `a0`.
    ///
    /// # Errors
    /// [`FitError::Shot`] when the shot has no final depth with a stated
    /// uncertainty, or no strength term.
    pub fn measured(shot: &Shot, a0: A0Law) -> Result<Self, FitError> {
        let fail = |message: &str| FitError::Shot {
            shot: shot.id.clone(),
            message: message.into(),
        };
        let lf = shot.final_depth.ok_or_else(|| fail("has no final depth"))?;
        let sd = lf.uncertainty.standard_deviation().ok_or_else(|| {
            fail("the final depth has no stated uncertainty; give its _sd_<unit> or _resolution_<unit> column")
        })?;
        Self::build(shot, a0, lf.value, sd, false)
    }

    /// The depth that a history fit's b0 implies, with that b0's standard error
    /// carried to the depth.
    ///
    /// # Errors
    /// As [`DepthObservation::measured`].
    pub fn from_history_fit(shot: &Shot, fit: &ShotFit, a0: A0Law) -> Result<Self, FitError> {
        let mut o = Self::build(shot, a0, 1.0, 0.0, true)?;
        let (ln_l, d_ln_b0) = o.ln_depth_and_slope(fit.b0.value, 0.0);
        o.depth = ln_l.exp();
        o.depth_sd = o.depth * d_ln_b0.abs() * fit.b0.se / fit.b0.value;
        Ok(o)
    }

    fn build(shot: &Shot, a0: A0Law, depth: f64, depth_sd: f64, derived: bool) -> Result<Self, FitError> {
        let fail = |message: String| FitError::Shot {
            shot: shot.id.clone(),
            message,
        };
        let strength = a0.strength(&shot.target)?;
        let f = shot.projectile.nose().factors(shot.projectile.friction())?;
        let area = shot.projectile.area();
        let f0 = area * f.ka * strength;
        if !(f0 > 0.0 && f0.is_finite()) {
            return Err(fail(
                "the target has no strength term, so the projectile never stops".into(),
            ));
        }
        if !(depth > 0.0 && depth.is_finite() && depth_sd.is_finite() && depth_sd >= 0.0) {
            return Err(fail(format!(
                "final depth {depth} m +- {depth_sd} m: a depth > 0 with a finite sd is needed"
            )));
        }
        Ok(DepthObservation {
            shot_id: shot.id.clone(),
            source: shot.source,
            nose: shot.projectile.nose().describe(),
            target: shot.target.name().to_string(),
            v0: shot.impact_velocity,
            mass: shot.projectile.mass(),
            strength_force: f0,
            inertia_per_b0: area * f.kb * shot.target.density(),
            depth,
            depth_sd,
            derived,
        })
    }

    /// The deepest the model can reach, with b0 = 0: m v0^2 / (2 F0) (m).
    pub fn strength_only_depth(&self) -> f64 {
        self.mass * self.v0 * self.v0 / (2.0 * self.strength_force)
    }

    /// Whether some b0 >= 0 reproduces the depth.
    pub fn feasible(&self) -> bool {
        self.depth < self.strength_only_depth()
    }

    /// ln Lf at `b0` with A0 scaled by exp(phi), and d ln Lf / d ln b0.
    pub fn ln_depth_and_slope(&self, b0: f64, phi: f64) -> (f64, f64) {
        self.ln_depth_from(self.ln_work_ratio(), b0, phi)
    }

    /// ln(m v0^2 / 2 F0): the depth's scale with A0 unscaled, the part of
    /// [`DepthObservation::ln_depth_and_slope`] that a fit can compute once.
    pub(crate) fn ln_work_ratio(&self) -> f64 {
        (self.mass * self.v0 * self.v0 / (2.0 * self.strength_force)).ln()
    }

    /// [`DepthObservation::ln_depth_and_slope`] given its `ln_work_ratio`.
    pub(crate) fn ln_depth_from(&self, ln_work_ratio: f64, b0: f64, phi: f64) -> (f64, f64) {
        let f0 = if phi == 0.0 {
            self.strength_force
        } else {
            self.strength_force * phi.exp()
        };
        let k = self.inertia_per_b0 * b0;
        let x = k * self.v0 * self.v0 / f0;
        let base = ln_work_ratio - phi;
        let (ratio, rho) = if x < 1e-8 {
            (1.0 - 0.5 * x, 1.0 - 0.5 * x)
        } else {
            let l = x.ln_1p();
            (l / x, x / ((1.0 + x) * l))
        };
        (base + ratio.ln(), rho - 1.0)
    }

    /// The per-shot b0 that reproduces the depth exactly, or None when no b0 >= 0 does.
    pub fn inverted_b0(&self) -> Option<f64> {
        if !self.feasible() {
            return None;
        }
        let target = self.depth.ln();
        let (lo, hi) = (-30.0f64, 12.0f64);
        if self.ln_depth_and_slope(hi.exp(), 0.0).0 > target {
            return None;
        }
        // ln Lf is decreasing and concave in u = ln b0 (its slope falls from 0
        // towards -1), so Newton's iterates land right of the root and then
        // approach it monotonically from there.
        let mut u = 0.0f64;
        for _ in 0..100 {
            let (ln_l, slope) = self.ln_depth_and_slope(u.exp(), 0.0);
            let h = ln_l - target;
            let next = if slope < 0.0 { (u - h / slope).clamp(lo, hi) } else { hi };
            let done = (next - u).abs() <= 1e-13 * (1.0 + u.abs());
            u = next;
            if done {
                break;
            }
        }
        Some(u.exp())
    }
}

/// How a depth law is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthLawOptions {
    /// Fit a common factor on A0 (the strength term) with the law.
    pub fit_a0: bool,
    /// Give each source after the first an offset of ln b0.
    pub source_offsets: bool,
    /// Where the model error enters.
    pub model_error: ModelErrorForm,
    /// Confidence level of the intervals.
    pub level: f64,
}

impl Default for DepthLawOptions {
    fn default() -> Self {
        DepthLawOptions {
            fit_a0: false,
            source_offsets: false,
            model_error: ModelErrorForm::LnDepth,
            level: 0.95,
        }
    }
}

/// The sources of a set of observations, the reference first: experiments if
/// there are any, else the first source seen.
pub fn sources_of(obs: &[DepthObservation]) -> Vec<Source> {
    let mut s: Vec<Source> = Vec::new();
    if obs.iter().any(|o| o.source == Source::Experiment) {
        s.push(Source::Experiment);
    }
    for o in obs {
        if !s.contains(&o.source) {
            s.push(o.source);
        }
    }
    s
}

/// How the coefficients are laid out (the law's, then the ln A0 factor, then
/// the offsets), and each shot's mean, Jacobian row and model-error scale.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub form: LawForm,
    pub center: f64,
    pub scale: f64,
    pub fit_a0: bool,
    pub error_form: ModelErrorForm,
}

impl Layout {
    fn p_law(&self) -> usize {
        self.form.parameters()
    }

    /// ln Lf of `o` at `theta` with its b0 offset `offset` (an index among the
    /// offsets), its Jacobian in `row` (every coefficient) and the model-error
    /// scale; None when `theta` is outside the model's domain for this shot.
    /// `ln_work_ratio` is `o.ln_work_ratio()`, which a fit computes once.
    fn row(
        &self,
        theta: &[f64],
        o: &DepthObservation,
        ln_work_ratio: f64,
        offset: Option<usize>,
        row: &mut [f64],
    ) -> Option<(f64, f64)> {
        let pl = self.p_law();
        let law = &theta[..pl];
        if self.form == LawForm::Bounded && (law[1].is_nan() || law[1] <= 0.0) {
            return None;
        }
        let phi = if self.fit_a0 { theta[pl] } else { 0.0 };
        let first_offset = pl + usize::from(self.fit_a0);
        let shift = offset.map_or(0.0, |k| theta[first_offset + k]);
        if !(phi.is_finite() && phi.abs() <= 5.0 && shift.is_finite() && shift.abs() <= 5.0) {
            return None;
        }
        let e_shift = if shift == 0.0 { 1.0 } else { shift.exp() };
        let b0 = eval_form(self.form, law, self.center, self.scale, o.v0) * e_shift;
        if !(b0 >= 0.0 && b0.is_finite()) {
            return None;
        }
        let (mu, slope) = o.ln_depth_from(ln_work_ratio, b0, phi);
        // d ln Lf / d b0 = slope / b0, finite as b0 -> 0 (slope ~ -x/2).
        let per_b0 = if b0 > 0.0 {
            slope / b0
        } else {
            -0.5 * o.inertia_per_b0 * o.v0 * o.v0 / (o.strength_force * phi.exp())
        };
        row.fill(0.0);
        form_gradient(self.form, law, self.center, self.scale, o.v0, &mut row[..pl]);
        for g in &mut row[..pl] {
            *g *= per_b0 * e_shift;
        }
        if self.fit_a0 {
            row[pl] = -(slope + 1.0);
        }
        if let Some(k) = offset {
            row[first_offset + k] = slope;
        }
        let scale = match self.error_form {
            ModelErrorForm::LnDepth => 1.0,
            ModelErrorForm::LnB0 => slope.abs().max(1e-6),
        };
        Some((mu, scale))
    }
}

/// The mean model over a set of shots.
pub(crate) struct DepthModel<'a> {
    pub obs: &'a [DepthObservation],
    pub layout: Layout,
    /// Offset index (into the offsets) of each observation, if any.
    pub offset_of: Vec<Option<usize>>,
    pub offsets: usize,
    /// Each observation's ln(m v0^2 / 2 F0).
    pub ln_work_ratio: Vec<f64>,
}

impl MeanModel for DepthModel<'_> {
    fn n(&self) -> usize {
        self.obs.len()
    }

    fn p(&self) -> usize {
        self.layout.p_law() + usize::from(self.layout.fit_a0) + self.offsets
    }

    fn eval(&self, theta: &[f64], mu: &mut [f64], jac: &mut [f64], scale: &mut [f64]) -> bool {
        let p = self.p();
        for (i, o) in self.obs.iter().enumerate() {
            match self.layout.row(
                theta,
                o,
                self.ln_work_ratio[i],
                self.offset_of[i],
                &mut jac[i * p..(i + 1) * p],
            ) {
                Some((m, s)) => {
                    mu[i] = m;
                    scale[i] = s;
                }
                None => return false,
            }
        }
        true
    }
}

/// One source's model error.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The source.
    pub source: Source,
    /// Shots from it.
    pub shots: usize,
    /// Between-shot standard deviation (in ln Lf, or ln b0 for that form).
    pub tau: f64,
    /// Its profile-likelihood interval at the fit's level.
    pub interval: (f64, f64),
}

/// A fitted estimate with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficient {
    /// The value.
    pub value: f64,
    /// Its standard error.
    pub se: f64,
}

/// A law calibrated on final depths.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthLawFit {
    /// The law, in the form the rest of penfit uses: its coefficients and
    /// their covariance (the law's block), Student-t intervals with n - p
    /// degrees of freedom, and `chi2` = sum r^2 / v.
    pub law: LawFit,
    /// The random-effects fit behind it (REML).
    pub fit: RandomEffectsFit,
    /// The sources, the reference first (its b0 is the law's).
    pub sources: Vec<Source>,
    /// Each source's model error.
    pub model_error: Vec<ModelError>,
    /// Where the model error enters.
    pub error_form: ModelErrorForm,
    /// The fitted factor exp(phi) on A0, if A0 was fitted.
    pub a0_factor: Option<Coefficient>,
    /// ln b0 offsets of the sources after the first, if fitted.
    pub offsets: Vec<(Source, Coefficient)>,
    /// The observations fitted, in order.
    pub observations: Vec<DepthObservation>,
    /// Shots left out because no b0 >= 0 reproduces their depth.
    pub unreachable: Vec<DepthObservation>,
    /// Maximised ML log-likelihood (for AICc and BIC).
    pub log_likelihood_ml: f64,
    /// Free parameters: coefficients and model-error terms.
    pub k: usize,
    /// Options used.
    pub options: DepthLawOptions,
}

/// A predictive distribution of ln Lf: normal (Student t) in ln Lf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthPrediction {
    /// The median depth, exp(mu) (m).
    pub median: f64,
    /// ln-depth mean.
    pub mu: f64,
    /// sd of the mean law in ln Lf (coefficients only).
    pub sd_confidence: f64,
    /// sd of the next shot in ln Lf (coefficients, model error and the
    /// shot's own measurement error).
    pub sd_prediction: f64,
    /// Degrees of freedom of the Student-t quantiles.
    pub dof: f64,
}

impl DepthPrediction {
    /// The central band at `level`, confidence (`prediction = false`) or
    /// prediction, in m.
    pub fn band(&self, level: f64, prediction: bool) -> (f64, f64) {
        let q = student_t_quantile(level, self.dof);
        let s = if prediction {
            self.sd_prediction
        } else {
            self.sd_confidence
        };
        ((self.mu - q * s).exp(), (self.mu + q * s).exp())
    }

    /// The predictive CDF at depth `d` (m): the PIT value of an observed depth.
    pub fn cdf(&self, d: f64) -> f64 {
        super::stats::student_t_cdf((d.ln() - self.mu) / self.sd_prediction, self.dof)
    }
}

/// The speeds' centre and half-range, the basis of a polynomial law.
fn basis(obs: &[DepthObservation], form: LawForm) -> (f64, f64, (f64, f64)) {
    let lo = obs.iter().map(|o| o.v0).fold(f64::INFINITY, f64::min);
    let hi = obs.iter().map(|o| o.v0).fold(f64::NEG_INFINITY, f64::max);
    match form {
        LawForm::Polynomial(_) if hi > lo => (0.5 * (lo + hi), 0.5 * (hi - lo), (lo, hi)),
        _ => (0.0, 1.0, (lo, hi)),
    }
}

/// Starting coefficients: the per-shot b0 of the feasible shots fitted in b0.
fn start(obs: &[DepthObservation], form: LawForm, center: f64, scale: f64) -> Vec<f64> {
    let points: Vec<B0Point> = obs
        .iter()
        .filter_map(|o| {
            let b0 = o.inverted_b0()?;
            let (_, slope) = o.ln_depth_and_slope(b0, 0.0);
            let rel = (o.depth_sd / o.depth).max(1e-3);
            Some(B0Point {
                shot_id: o.shot_id.clone(),
                v0: o.v0,
                b0,
                se: Some((rel / slope.abs().max(1e-3)) * b0),
            })
        })
        .collect();
    let mean = if points.is_empty() {
        1.0
    } else {
        points.iter().map(|p| p.b0).sum::<f64>() / points.len() as f64
    };
    if let Ok(f) = fit_law(&points, form, 0.95) {
        // fit_law's basis is the points' own speed range; re-express it in ours.
        return match form {
            LawForm::Polynomial(d) => {
                let grid: Vec<f64> = (0..=d)
                    .map(|j| center + scale * (-1.0 + 2.0 * j as f64 / d.max(1) as f64))
                    .collect();
                refit_polynomial(
                    &grid,
                    &grid.iter().map(|&v| f.eval(v)).collect::<Vec<_>>(),
                    center,
                    scale,
                )
            }
            _ => f.parameters,
        };
    }
    match form {
        LawForm::Constant => vec![mean],
        LawForm::Polynomial(d) => {
            let mut c = vec![0.0; d + 1];
            c[0] = mean;
            c
        }
        LawForm::Bounded => vec![(mean - 0.5).max(0.1), center.max(1.0) + 1000.0],
    }
}

/// The polynomial through (v, b) in the basis (v - center)/scale (square system).
fn refit_polynomial(v: &[f64], b: &[f64], center: f64, scale: f64) -> Vec<f64> {
    let n = v.len();
    let x = nalgebra::DMatrix::from_fn(n, n, |i, j| ((v[i] - center) / scale).powi(j as i32));
    let y = nalgebra::DVector::from_column_slice(b);
    x.lu()
        .solve(&y)
        .map_or_else(|| vec![0.0; n], |c| c.iter().copied().collect())
}

/// Fits `form` to the observations.
///
/// # Errors
/// [`FitError::TooLittleData`] with too few shots or distinct speeds for the
/// form and the model-error terms; [`FitError::Degenerate`] when the
/// coefficients are not determined.
pub fn fit_depth_law(
    obs: &[DepthObservation],
    form: LawForm,
    options: &DepthLawOptions,
) -> Result<DepthLawFit, FitError> {
    fit_core(obs, form, options, None, true)
}

/// The fit, from `warm` coefficients if given. `full` adds the ML likelihood
/// and the model errors' profile intervals (leave-one-out refits skip them).
pub(crate) fn fit_core(
    all: &[DepthObservation],
    form: LawForm,
    options: &DepthLawOptions,
    warm: Option<&[f64]>,
    full: bool,
) -> Result<DepthLawFit, FitError> {
    // A depth that no b0 >= 0 reaches lies outside what the model can
    // represent (its strength term alone stops the projectile sooner): it is
    // reported, not fitted. Validation still predicts and scores such shots.
    let (kept, unreachable): (Vec<DepthObservation>, Vec<DepthObservation>) =
        all.iter().cloned().partition(|o| o.feasible());
    let obs = kept.as_slice();
    let mut speeds: Vec<f64> = obs.iter().map(|o| o.v0).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1.0));
    let pl = form.parameters();
    if speeds.len() < pl {
        return Err(FitError::TooLittleData {
            what: format!("a {} law has {pl} parameter(s): distinct impact speeds", form.label()),
            needed: pl,
            got: speeds.len(),
        });
    }
    let sources = sources_of(obs);
    let (center, scale, range) = basis(obs, form);
    let offsets = if options.source_offsets { sources.len() - 1 } else { 0 };
    let offset_of: Vec<Option<usize>> = obs
        .iter()
        .map(|o| {
            let s = sources.iter().position(|s| *s == o.source).unwrap_or(0);
            (offsets > 0 && s > 0).then(|| s - 1)
        })
        .collect();
    let model = DepthModel {
        obs,
        layout: Layout {
            form,
            center,
            scale,
            fit_a0: options.fit_a0,
            error_form: options.model_error,
        },
        offset_of,
        offsets,
        ln_work_ratio: obs.iter().map(DepthObservation::ln_work_ratio).collect(),
    };
    let data = Observations {
        y: obs.iter().map(|o| o.depth.ln()).collect(),
        known_variance: obs.iter().map(|o| (o.depth_sd / o.depth).powi(2)).collect(),
        group: obs
            .iter()
            .map(|o| sources.iter().position(|s| *s == o.source).unwrap_or(0))
            .collect(),
        groups: sources.len(),
    };
    let theta0: Vec<f64> = match warm {
        Some(t) => t.to_vec(),
        None => {
            let mut t = start(obs, form, center, scale);
            t.resize(model.p(), 0.0);
            t
        }
    };
    let fit = fit_random_effects(&model, &data, &theta0, Likelihood::Reml)?;
    let log_likelihood_ml = if full {
        fit_random_effects_near(&model, &data, &fit.theta, Likelihood::Ml, Some(&fit.tau))?.log_likelihood_ml
    } else {
        f64::NAN
    };
    let n = obs.len();
    let p = model.p();
    let dof = n - p;
    let q = student_t_quantile(options.level, dof.max(1) as f64);
    let law_cov = fit.covariance.view((0, 0), (pl, pl)).into_owned();
    let parameters: Vec<f64> = fit.theta[..pl].to_vec();
    if form == LawForm::Bounded && parameters[0] < 0.0 {
        return Err(FitError::Degenerate(
            "the bounded form needs b0 above its limit 0.5; these shots fall below it".into(),
        ));
    }
    let intervals = (0..pl)
        .map(|j| {
            let se = law_cov[(j, j)].max(0.0).sqrt();
            (parameters[j] - q * se, parameters[j] + q * se)
        })
        .collect();
    let names = match form {
        LawForm::Constant => vec!["b0".to_string()],
        LawForm::Polynomial(d) => (0..=d).map(|j| format!("c{j}")).collect(),
        LawForm::Bounded => vec!["d".into(), "v_s_m_s".into()],
    };
    let mut model_error = Vec::new();
    for (g, s) in sources.iter().enumerate() {
        let interval = if full {
            tau_interval(&model, &data, &fit, g, options.level)?
        } else {
            (f64::NAN, f64::NAN)
        };
        model_error.push(ModelError {
            source: *s,
            shots: data.group.iter().filter(|&&x| x == g).count(),
            tau: fit.tau[g],
            interval,
        });
    }
    let coefficient = |j: usize| Coefficient {
        value: fit.theta[j],
        se: fit.covariance[(j, j)].max(0.0).sqrt(),
    };
    let a0_factor = options.fit_a0.then(|| {
        let c = coefficient(pl);
        Coefficient {
            value: c.value.exp(),
            se: c.se * c.value.exp(),
        }
    });
    let first_offset = pl + usize::from(options.fit_a0);
    let offsets: Vec<(Source, Coefficient)> = (0..offsets)
        .map(|k| (sources[k + 1], coefficient(first_offset + k)))
        .collect();
    let mut warnings = Vec::new();
    for o in &unreachable {
        warnings.push(format!(
            "shot '{}' is not fitted: its {:.1} mm is deeper than the strength term alone allows ({:.1} mm with b0 = 0 at {:.0} m/s), so no b0 >= 0 reproduces it",
            o.shot_id,
            o.depth * 1e3,
            o.strength_only_depth() * 1e3,
            o.v0
        ));
    }
    let chi2 = fit.chi2();
    let k = p + model_error.len();
    let law = LawFit {
        form,
        names,
        parameters,
        covariance: law_cov,
        intervals,
        level: options.level,
        center,
        scale,
        range,
        n,
        dof,
        chi2,
        condition: fit.condition,
        weighted: true,
        log_likelihood: log_likelihood_ml,
        loo: f64::NAN,
        warnings,
    };
    Ok(DepthLawFit {
        law,
        fit,
        sources,
        model_error,
        error_form: options.model_error,
        a0_factor,
        offsets,
        observations: kept,
        unreachable,
        log_likelihood_ml,
        k,
        options: *options,
    })
}

/// The shot to predict: its speed, mass and forces, and its source.
impl DepthLawFit {
    /// AICc from the ML likelihood; infinite when n <= k + 1.
    pub fn aicc(&self) -> f64 {
        let (n, k) = (self.law.n as f64, self.k as f64);
        let aic = -2.0 * self.log_likelihood_ml + 2.0 * k;
        if n - k - 1.0 <= 0.0 {
            f64::INFINITY
        } else {
            aic + 2.0 * k * (k + 1.0) / (n - k - 1.0)
        }
    }

    /// BIC from the ML likelihood.
    pub fn bic(&self) -> f64 {
        -2.0 * self.log_likelihood_ml + self.k as f64 * (self.law.n as f64).ln()
    }

    /// The model error of `source`, or of the reference source when the data
    /// held no shot from it.
    pub fn tau_for(&self, source: Source) -> f64 {
        self.model_error
            .iter()
            .find(|m| m.source == source)
            .or(self.model_error.first())
            .map_or(0.0, |m| m.tau)
    }

    /// The predictive distribution of a shot like `o` (its depth is not used).
    pub fn predict(&self, o: &DepthObservation) -> Option<DepthPrediction> {
        let layout = Layout {
            form: self.law.form,
            center: self.law.center,
            scale: self.law.scale,
            fit_a0: self.options.fit_a0,
            error_form: self.error_form,
        };
        let offset = self.offsets.iter().position(|(s, _)| *s == o.source);
        let mut g = nalgebra::DVector::zeros(self.fit.theta.len());
        let (mu, scale) = layout.row(&self.fit.theta, o, o.ln_work_ratio(), offset, g.as_mut_slice())?;
        let var_conf = (g.transpose() * &self.fit.covariance * &g)[(0, 0)].max(0.0);
        let tau = self.tau_for(o.source) * scale;
        let own = (o.depth_sd / o.depth).powi(2);
        let own = if own.is_finite() { own } else { 0.0 };
        Some(DepthPrediction {
            median: mu.exp(),
            mu,
            sd_confidence: var_conf.sqrt(),
            sd_prediction: (var_conf + tau * tau + own).sqrt(),
            dof: (self.law.n - self.fit.theta.len()).max(1) as f64,
        })
    }

    /// Standardised residual of each observation, r / sqrt(v).
    pub fn standardised_residuals(&self) -> Vec<f64> {
        self.fit
            .residuals
            .iter()
            .zip(&self.fit.total_variance)
            .map(|(r, v)| r / v.sqrt())
            .collect()
    }
}

/// The observations of a set of shots: each shot's measured final depth, or,
/// for a shot with only a history, the depth its history fit implies. Shots
/// that give neither come back with the reason.
pub fn observations(
    shots: &[&Shot],
    history_fits: &[ShotFit],
    a0: A0Law,
) -> (Vec<DepthObservation>, Vec<(String, String)>) {
    let mut obs = Vec::new();
    let mut skipped = Vec::new();
    for shot in shots {
        let r = if shot.final_depth.is_some() {
            DepthObservation::measured(shot, a0)
        } else {
            match history_fits.iter().find(|f| f.shot_id == shot.id) {
                Some(f) => DepthObservation::from_history_fit(shot, f, a0),
                None => Err(FitError::Shot {
                    shot: shot.id.clone(),
                    message: "has no final depth and no history fit".into(),
                }),
            }
        };
        match r {
            Ok(o) => obs.push(o),
            Err(e) => skipped.push((shot.id.clone(), e.to_string())),
        }
    }
    (obs, skipped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::closed_form_depth;

    fn obs(v0: f64, depth: f64) -> DepthObservation {
        DepthObservation {
            shot_id: format!("s{v0}"),
            source: Source::Experiment,
            nose: "flat".into(),
            target: "t".into(),
            v0,
            mass: 0.0036,
            strength_force: 46.77e3,
            inertia_per_b0: std::f64::consts::PI * 0.0064f64.powi(2) / 4.0 * 2710.0,
            depth,
            depth_sd: 1e-4,
            derived: false,
        }
    }

    #[test]
    fn slope_matches_finite_difference_and_the_series() {
        let o = obs(1000.0, 0.02);
        for &b0 in &[1e-12, 1e-6, 0.3, 1.0, 5.0] {
            let (_, s) = o.ln_depth_and_slope(b0, 0.0);
            let h = 1e-6 * b0;
            let fd = (o.ln_depth_and_slope(b0 + h, 0.0).0 - o.ln_depth_and_slope(b0 - h, 0.0).0) / (2.0 * h) * b0;
            assert!((s - fd).abs() < 1e-6, "b0 {b0}: {s} vs {fd}");
        }
        // The closed form itself.
        let (l, _) = o.ln_depth_and_slope(1.0, 0.0);
        let k = o.inertia_per_b0;
        let direct = closed_form_depth(o.mass, o.v0, o.strength_force, k).unwrap();
        assert!((l.exp() / direct - 1.0).abs() < 1e-13);
    }

    #[test]
    fn inversion_reproduces_the_depth_and_refuses_the_unreachable() {
        let mut o = obs(1000.0, 0.0);
        o.depth = closed_form_depth(o.mass, o.v0, o.strength_force, o.inertia_per_b0 * 1.1).unwrap();
        assert!((o.inverted_b0().unwrap() / 1.1 - 1.0).abs() < 1e-9);
        // From a nearly strength-only depth to a nearly pure-inertia one.
        for b0 in [1e-7, 1e-3, 0.05, 3.0, 40.0, 1e4] {
            o.depth = closed_form_depth(o.mass, o.v0, o.strength_force, o.inertia_per_b0 * b0).unwrap();
            let got = o.inverted_b0().unwrap();
            let tol = if b0 < 1e-6 { 1e-4 } else { 1e-9 };
            assert!((got / b0 - 1.0).abs() < tol, "b0 {b0}: inverted {got}");
        }
        o.depth = o.strength_only_depth() * 1.01;
        assert!(!o.feasible());
        assert_eq!(o.inverted_b0(), None);
    }
}
