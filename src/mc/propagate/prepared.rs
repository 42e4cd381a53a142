//! The law and inputs made ready for sampling: b0 without allocation,
//! the coefficients' Cholesky factor, and one sample's Lf and tf.

use nalgebra::DMatrix;

use super::super::Dist;
use super::*;
use crate::b0::B0Law;
use crate::fit::LawForm;
use crate::solver::{closed_form_stop, Inertia, Motion, SolverChoice, Stop};

/// b0 from a law's parameters, without allocating.
#[derive(Debug, Clone, Copy)]
pub(super) enum FastLaw {
    Constant,
    Polynomial { center: f64, scale: f64 },
    Bounded { limit: f64 },
    MasriDurban,
}

pub(super) struct Prepared {
    pub(super) law: FastLaw,
    pub(super) theta: Vec<f64>,
    pub(super) chol: Option<DMatrix<f64>>,
    pub(super) covariance: Option<DMatrix<f64>>,
    /// Nose factors when mu is fixed.
    pub(super) fixed_factors: Option<(f64, f64)>,
}

pub(super) fn prepare(inputs: &McInputs) -> Result<Prepared, McError> {
    let (law, theta, covariance) = match &inputs.law {
        LawDraw::Fixed(named) => match &named.law {
            B0Law::Constant(c) => (FastLaw::Constant, vec![c.value()], None),
            B0Law::Polynomial(p) => (
                FastLaw::Polynomial {
                    center: p.center(),
                    scale: p.scale(),
                },
                p.coefficients().to_vec(),
                None,
            ),
            B0Law::Bounded(b) => (
                FastLaw::Bounded { limit: b.limit() },
                vec![b.amplitude(), b.speed_scale()],
                None,
            ),
            B0Law::MasriDurban(_) => (FastLaw::MasriDurban, vec![], None),
        },
        LawDraw::Artifact(a) => {
            let p = a.parameters.len();
            let cov = DMatrix::from_fn(p, p, |i, j| a.covariance[i][j]);
            let law = match a.law_form()? {
                LawForm::Constant => FastLaw::Constant,
                LawForm::Polynomial(_) => FastLaw::Polynomial {
                    center: a.center_m_s,
                    scale: a.scale_m_s,
                },
                LawForm::Bounded => FastLaw::Bounded { limit: 0.5 },
            };
            (law, a.parameters.clone(), Some(cov))
        }
    };
    let chol = match &covariance {
        Some(c) => Some(nalgebra::Cholesky::new(c.clone()).ok_or(McError::Covariance)?.l()),
        None => None,
    };
    let fixed_factors = match inputs.friction {
        Dist::Fixed(mu) => {
            let f = inputs.nose.factors(mu)?;
            Some((f.ka, f.kb))
        }
        _ => None,
    };
    Ok(Prepared {
        law,
        theta,
        chol,
        covariance,
        fixed_factors,
    })
}

pub(super) fn law_b0(law: &FastLaw, theta: &[f64], v0: f64) -> f64 {
    match *law {
        FastLaw::Constant => theta[0],
        FastLaw::Polynomial { center, scale } => {
            let u = (v0 - center) / scale;
            theta.iter().rev().fold(0.0, |acc, c| acc * u + c)
        }
        FastLaw::Bounded { limit } => {
            if theta[1] > 0.0 {
                limit + theta[0] * (-v0 / theta[1]).exp()
            } else {
                f64::NAN
            }
        }
        FastLaw::MasriDurban => f64::NAN,
    }
}

/// The model at one set of inputs: Some(stop) or None if outside its domain.
pub(super) fn evaluate(inputs: &McInputs, prep: &Prepared, x: &[f64; 8], theta: &[f64]) -> Option<Stop> {
    evaluate_scaled(inputs, prep, x, theta, 1.0)
}

/// As [`evaluate`], with b0 multiplied by `b0_factor` (a model-error draw).
pub(super) fn evaluate_scaled(
    inputs: &McInputs,
    prep: &Prepared,
    x: &[f64; 8],
    theta: &[f64],
    b0_factor: f64,
) -> Option<Stop> {
    let [v0, m, d, rho, e, nu, y0, mu] = *x;
    let domain =
        v0 >= 0.0 && m > 0.0 && d > 0.0 && rho > 0.0 && e > 0.0 && nu > -1.0 && nu < 0.5 && y0 >= 0.0 && mu >= 0.0;
    if !(domain && x.iter().all(|v| v.is_finite())) {
        return None;
    }
    let (ka, kb) = match prep.fixed_factors {
        Some(f) => f,
        None => {
            let f = inputs.nose.factors(mu).ok()?;
            (f.ka, f.kb)
        }
    };
    let a0 = inputs.a0.a0_from(e, nu, y0).ok()?;
    let strength = a0.map_or(0.0, |a| a * y0);
    let area = std::f64::consts::PI * d * d / 4.0;
    let f0 = area * ka * strength;
    if let FastLaw::MasriDurban = prep.law {
        let c = (e / rho).sqrt();
        let (pc1, pc2) = crate::b0::MasriDurban.pc_from(nu, y0 / e);
        let per = area * kb * rho;
        let motion = Motion::new(
            m,
            v0,
            f0,
            Inertia::Linear {
                k0: per * pc1,
                k1: per * pc2 / c,
            },
        )
        .ok()?;
        return motion.solve(SolverChoice::Auto, 1e-8).ok().map(|r| r.stop);
    }
    let b0 = law_b0(&prep.law, theta, v0) * b0_factor;
    if !(b0.is_finite() && b0 >= 0.0) {
        return None;
    }
    Some(closed_form_stop(m, v0, f0, area * kb * rho * b0))
}

/// The law's coefficients in one chunk: drawn per sample (one column per
/// coefficient) or, when the law is not drawn, the same for every sample.
#[derive(Clone, Copy)]
pub(super) enum Theta<'a> {
    Columns(&'a [Vec<f64>]),
    Fixed(&'a [f64]),
}

impl Theta<'_> {
    /// The number of coefficients.
    pub(super) fn len(&self) -> usize {
        match self {
            Theta::Columns(cols) => cols.len(),
            Theta::Fixed(theta) => theta.len(),
        }
    }

    /// The coefficients of sample `s` into `out`.
    pub(super) fn sample_into(&self, s: usize, out: &mut [f64]) {
        match self {
            Theta::Columns(cols) => {
                for (t, col) in out.iter_mut().zip(cols.iter()) {
                    *t = col[s];
                }
            }
            Theta::Fixed(theta) => out.copy_from_slice(theta),
        }
    }
}

/// b0 per sample at speeds `v0`, from the law's coefficients; NaN where the
/// law is undefined (the checked path then rejects the sample). With fixed
/// coefficients the arithmetic is the same, operation for operation, so the
/// numbers do not depend on which form the chunk holds.
pub(super) fn law_b0_column(law: &FastLaw, theta: Theta, v0: &[f64], out: &mut Vec<f64>) {
    out.clear();
    match (*law, theta) {
        (FastLaw::Constant, Theta::Columns(t)) => out.extend_from_slice(&t[0]),
        (FastLaw::Constant, Theta::Fixed(t)) => out.resize(v0.len(), t[0]),
        (FastLaw::Polynomial { center, scale }, theta) => {
            // Horner's rule a pass per coefficient over the (L1-resident)
            // column, so each pass vectorises across samples.
            let inv = 1.0 / scale;
            out.extend(v0.iter().map(|&v| (v - center) * inv));
            let u: Vec<f64> = std::mem::take(out);
            let top = theta.len() - 1;
            match theta {
                Theta::Columns(t) => out.extend_from_slice(&t[top]),
                Theta::Fixed(t) => out.resize(u.len(), t[top]),
            }
            for j in (0..top).rev() {
                match theta {
                    Theta::Columns(t) => {
                        for ((o, &ui), &ci) in out.iter_mut().zip(&u).zip(&t[j]) {
                            *o = *o * ui + ci;
                        }
                    }
                    Theta::Fixed(t) => {
                        let c = t[j];
                        for (o, &ui) in out.iter_mut().zip(&u) {
                            *o = *o * ui + c;
                        }
                    }
                }
            }
        }
        (FastLaw::Bounded { limit }, theta) => {
            let mut t = [0.0; 2];
            out.extend(v0.iter().enumerate().map(|(s, &v)| {
                theta.sample_into(s, &mut t);
                let [a, scale] = t;
                if scale > 0.0 {
                    limit + a * (-v / scale).exp()
                } else {
                    f64::NAN
                }
            }))
        }
        (FastLaw::MasriDurban, _) => out.resize(v0.len(), f64::NAN),
    }
}
