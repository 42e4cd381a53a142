//! Which band a propagation gives, and the model error it draws.
//!
//! - A *confidence* band is for the mean law: only the law's coefficients are
//!   drawn (from their covariance); every input sits at its distribution's mean
//!   and no model error is added.
//! - A *prediction* band is for the next shot: the coefficients, the inputs'
//!   scatter and the law's model error together. The model error is a factor
//!   `exp(tau z)`, `z` standard normal, on Lf (the ln-depth form) or on b0 (the
//!   ln-b0 form); Lf's band then holds it, and tf's holds it in the ln-b0 form
//!   only.

use rand_distr::{Distribution, StandardNormal};

use super::{chunk_rng, Dist, LawDraw, McInputs};

/// The band a propagation gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BandKind {
    /// The mean law: coefficients only.
    Confidence,
    /// The next shot: coefficients, input scatter and model error.
    Prediction,
}

impl BandKind {
    /// Name as printed and parsed.
    pub fn label(self) -> &'static str {
        match self {
            BandKind::Confidence => "confidence",
            BandKind::Prediction => "prediction",
        }
    }

    /// Parses `confidence` or `prediction`.
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "confidence" => Some(BandKind::Confidence),
            "prediction" => Some(BandKind::Prediction),
            _ => None,
        }
    }
}

/// The model error a propagation draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelErrorDraw {
    /// None.
    None,
    /// ln Lf scatters with this standard deviation.
    LnDepth(f64),
    /// ln b0 scatters with this standard deviation.
    LnB0(f64),
}

/// The stream of the model-error draws (the inputs and coefficients use 0).
const MODEL_ERROR_STREAM: u64 = 1;

impl ModelErrorDraw {
    /// Fills `out` with `count` factors exp(tau z) for chunk `chunk` and
    /// returns the draw, or None (and leaves `out` alone) when there is none.
    pub(crate) fn draw_factors(self, seed: u64, chunk: u64, count: usize, out: &mut Vec<f64>) -> Option<Self> {
        let tau = match self {
            ModelErrorDraw::None => return None,
            ModelErrorDraw::LnDepth(t) | ModelErrorDraw::LnB0(t) => t,
        };
        if tau == 0.0 {
            return None;
        }
        let mut rng = chunk_rng(seed, MODEL_ERROR_STREAM, chunk);
        out.clear();
        out.extend((0..count).map(|_| (tau * Distribution::<f64>::sample(&StandardNormal, &mut rng)).exp()));
        Some(self)
    }

    /// The standard deviation drawn (0 for none).
    pub fn tau(self) -> f64 {
        match self {
            ModelErrorDraw::None => 0.0,
            ModelErrorDraw::LnDepth(t) | ModelErrorDraw::LnB0(t) => t,
        }
    }
}

impl McInputs {
    /// These inputs as `kind` asks: for a confidence band every input is fixed
    /// at its mean and the model error dropped; for a prediction band the
    /// model error of the saved fit is drawn (none for a published law).
    ///
    /// # Errors
    /// [`crate::fit::ArtifactError`] if the saved fit's model error is not
    /// one penfit draws.
    pub fn for_band(mut self, kind: BandKind) -> Result<Self, crate::fit::ArtifactError> {
        match kind {
            BandKind::Confidence => {
                for d in [
                    &mut self.v0_scatter,
                    &mut self.mass,
                    &mut self.diameter,
                    &mut self.density,
                    &mut self.youngs_modulus,
                    &mut self.poisson_ratio,
                    &mut self.yield_stress,
                    &mut self.friction,
                ] {
                    *d = Dist::Fixed(d.mean());
                }
                self.model_error = ModelErrorDraw::None;
            }
            BandKind::Prediction => {
                self.model_error = match &self.law {
                    LawDraw::Artifact(a) => a.model_error_draw()?,
                    LawDraw::Fixed(_) => ModelErrorDraw::None,
                };
            }
        }
        Ok(self)
    }
}
