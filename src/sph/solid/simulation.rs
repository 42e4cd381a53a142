//! The simulation: construction, the smoothing length, the stable step and
//! the energies.

use super::*;
use super::{contact::*, particles::*, settings::*, step::*};
use crate::sph::kernel::CubicSpline;
use crate::sph::nose_surface::NoseSurface;
use crate::sph::SphError;

/// A plane-strain SPH simulation of one material.
pub struct Simulation {
    /// The particles now.
    pub particles: Particles,
    /// Their material.
    pub material: Material,
    /// Numerical settings.
    pub settings: Settings,
    pub(super) kernel: CubicSpline,
    pub(super) w_dx: f64,
    pub(super) dx: f64,
    /// Time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// A rigid punch in contact with the particles, if any.
    pub punch: Option<Punch>,
    /// The punch's curved nose (its shank radius the punch's), or None for a
    /// flat face.
    pub nose: Option<NoseSurface>,
    /// Particles reflected back across the punch's face (a sign of too coarse
    /// a step or spacing if it grows).
    pub reflections: usize,
    /// The momentum (kg m/s) those corrections took out of the punch's motion,
    /// positive when they slowed it (a free punch only).
    pub correction_impulse: f64,
    /// Rate evaluations (the pair sums) so far: two per step with
    /// [`Integrator::Midpoint`], one per step (and one to start) with
    /// [`Integrator::Verlet`].
    pub evaluations: usize,
    /// The rates the last Verlet step evaluated at its end, for the next.
    pub(super) carried: Option<Carried>,
    pub(super) viscous: f64,
    pub(super) plastic: f64,
    pub(super) absorbed: f64,
    pub(super) contact: f64,
}

impl Simulation {
    /// For particles of spacing dx (m) with smoothing length h = 1.3 dx.
    ///
    /// # Errors
    /// [`SphError::Parameter`] for a bad material or spacing, [`SphError::Setting`] for a bad setting, or
    /// particles whose arrays differ in length or hold non-finite values.
    pub fn new(particles: Particles, dx: f64, material: Material, settings: Settings) -> Result<Self, SphError> {
        material.validate()?;
        let kernel = CubicSpline::new(1.3 * dx)?;
        settings.validate()?;
        let p = &particles;
        let n = p.len();
        let lens = [
            p.y.len(),
            p.vx.len(),
            p.vy.len(),
            p.mass.len(),
            p.rho.len(),
            p.e.len(),
            p.s.len(),
            p.plastic_strain.len(),
            p.fix_vy.len(),
            p.fix_vx.len(),
            p.absorb.len(),
        ];
        if settings.geometry == Geometry::Axisymmetric {
            if let Some(i) = (0..n).find(|&i| p.x[i].is_nan() || p.x[i] <= 0.0) {
                return Err(SphError::Parameter(format!(
                    "particle {i} at r = {} m: an axisymmetric particle needs r > 0 (rings sit off the axis)",
                    p.x[i]
                )));
            }
        }
        if lens.iter().any(|&l| l != n) {
            return Err(SphError::Parameter("particle arrays of different lengths".into()));
        }
        if let Some(i) =
            (0..n).find(|&i| !(p.mass[i] > 0.0 && p.rho[i] > 0.0 && p.x[i].is_finite() && p.y[i].is_finite()))
        {
            return Err(SphError::Parameter(format!(
                "particle {i}: expected finite position and positive mass and density"
            )));
        }
        Ok(Simulation {
            w_dx: kernel.w(dx),
            dx,
            kernel,
            particles,
            material,
            settings,
            time: 0.0,
            steps: 0,
            punch: None,
            nose: None,
            reflections: 0,
            correction_impulse: 0.0,
            evaluations: 0,
            carried: None,
            viscous: 0.0,
            plastic: 0.0,
            absorbed: 0.0,
            contact: 0.0,
        })
    }

    /// The smoothing length (m).
    pub fn h(&self) -> f64 {
        self.kernel.h()
    }

    /// The stable step: cfl h / max(c + |v|) (s).
    pub fn stable_step(&self) -> f64 {
        // In fixed pieces on the workers; the maximum is the same in any order.
        const PIECES: usize = 16;
        let p = &self.particles;
        let per = p.len().div_ceil(PIECES).max(1);
        let threads = crate::threads::clamp(self.settings.threads);
        let fastest = crate::threads::map(PIECES, threads.min(PIECES), |k| {
            (k * per..((k + 1) * per).min(p.len()))
                .map(|i| self.material.wave_speed(p.rho[i], p.e[i]) + p.vx[i].hypot(p.vy[i]))
                .fold(0.0, f64::max)
        })
        .into_iter()
        .fold(0.0, f64::max);
        self.settings.cfl * self.kernel.h() / fastest
    }

    /// Energies now.
    pub fn energies(&self) -> Energies {
        let p = &self.particles;
        Energies {
            kinetic: (0..p.len())
                .map(|i| 0.5 * p.mass[i] * (p.vx[i].powi(2) + p.vy[i].powi(2)))
                .sum(),
            internal: (0..p.len()).map(|i| p.mass[i] * p.e[i]).sum(),
            viscous: self.viscous,
            plastic: self.plastic,
            absorbed: self.absorbed,
            contact: self.contact,
        }
    }
}
