//! The mean model of a depth-law fit: each shot's ln Lf under the law, its
//! Jacobian row and model-error scale, and the starting coefficients.

use super::{DepthObservation, ModelErrorForm};
use crate::fit::law::{eval_form, fit_law, form_gradient, B0Point, LawForm};
use crate::fit::random_effects::MeanModel;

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
    pub(super) fn p_law(&self) -> usize {
        self.form.parameters()
    }

    /// ln Lf of `o` at `theta` with its b0 offset `offset` (an index among the
    /// offsets), its Jacobian in `row` (every coefficient) and the model-error
    /// scale; None when `theta` is outside the model's domain for this shot.
    /// `ln_work_ratio` is `o.ln_work_ratio()`, which a fit computes once.
    pub(super) fn row(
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

/// The speeds' centre and half-range, the basis of a polynomial law.
pub(super) fn basis(obs: &[DepthObservation], form: LawForm) -> (f64, f64, (f64, f64)) {
    let lo = obs.iter().map(|o| o.v0).fold(f64::INFINITY, f64::min);
    let hi = obs.iter().map(|o| o.v0).fold(f64::NEG_INFINITY, f64::max);
    match form {
        LawForm::Polynomial(_) if hi > lo => (0.5 * (lo + hi), 0.5 * (hi - lo), (lo, hi)),
        _ => (0.0, 1.0, (lo, hi)),
    }
}

/// Starting coefficients: the per-shot b0 of the feasible shots fitted in b0.
pub(super) fn start(obs: &[DepthObservation], form: LawForm, center: f64, scale: f64) -> Vec<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::selection_study::synthetic_observation;

    /// Every column of the Jacobian row (the law's coefficients, the ln A0
    /// factor and the shot's b0 offset) against a central difference of ln Lf.
    #[test]
    fn every_jacobian_column_matches_a_central_difference() {
        let o = synthetic_observation("s".into(), 1300.0, 1.05);
        let ln_work_ratio = o.ln_work_ratio();
        for (form, law) in [
            (LawForm::Polynomial(2), vec![1.1, -0.08, 0.03]),
            (LawForm::Constant, vec![0.9]),
            (LawForm::Bounded, vec![1.2, 900.0]),
        ] {
            let layout = Layout {
                form,
                center: 1500.0,
                scale: 1000.0,
                fit_a0: true,
                error_form: ModelErrorForm::LnDepth,
            };
            let mut theta = law.clone();
            theta.extend([0.12, -0.07]); // ln A0 factor, then one offset
            let mut row = vec![0.0; theta.len()];
            let (mu, scale) = layout.row(&theta, &o, ln_work_ratio, Some(0), &mut row).unwrap();
            assert_eq!(scale, 1.0);
            let mut scratch = vec![0.0; theta.len()];
            for j in 0..theta.len() {
                let h = 1e-6 * theta[j].abs().max(1e-3);
                let at = |d: f64, scratch: &mut Vec<f64>| {
                    let mut t = theta.clone();
                    t[j] += d;
                    layout.row(&t, &o, ln_work_ratio, Some(0), scratch).unwrap().0
                };
                let fd = (at(h, &mut scratch) - at(-h, &mut scratch)) / (2.0 * h);
                assert!(
                    (row[j] - fd).abs() <= 1e-6 * fd.abs().max(1e-3),
                    "{form:?} column {j}: analytic {} against {fd} (ln Lf {mu})",
                    row[j]
                );
            }
        }
    }
}
