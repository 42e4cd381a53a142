//! One shot's final depth as a depth-law fit sees it: measured, or implied
//! by its history fit, with the closed form's ln Lf and its slope in ln b0.

use crate::cavity::A0Law;
use crate::data::{Shot, Source};
use crate::fit::error::FitError;
use crate::fit::shot::ShotFit;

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
