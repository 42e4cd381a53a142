//! A rigid projectile driven into an axisymmetric SPH target: the seed
//! paper's numerical experiment (Shaw 2012, section 2) at a chosen resolution.
//! The projectile is the solid's [`Punch`]: contact through mirror ghosts
//! across its nose (a flat face, or any nose of the physics core through its
//! [`NoseSurface`]), its deceleration the reaction to their push. Depths are
//! the nose tip's.

use super::eos::Eos;
use super::nose_surface::NoseSurface;
use super::solid::{
    Absorb, AxialForm, Energies, Geometry, Integrator, Material, Particles, Punch, Settings, Simulation,
};
use super::stop_clock::StopClock;
use super::SphError;
use crate::data::{Observation, Shot, ShotHistory, Source, Uncertainty};
use crate::nose::{Flat, Nose};
use crate::{Projectile, Target};

/// The tension cutoff (Pa) of a penetration scene unless one is given: the
/// pressure is floored at -1.5 GPa, a typical spall strength of aluminium
/// alloys and of the order of copper's and steel's. Mie-Gruneisen's expansion
/// branch is unbounded, so without a floor a torn particle's tension can run
/// away (docs/sph.md, Options that are not the default).
pub const DEFAULT_TENSION_CUTOFF: f64 = 1.5e9;

/// The artificial stress's coefficient of a penetration scene unless one is
/// given: half Gray, Monaghan and Swift's (2001) 0.3. It holds a flat punch
/// at rest within a few percent of `A0 Y0`; without it the tensile
/// instability lets the held stress fall by half (docs/sph.md, A punch held
/// at rest).
pub const DEFAULT_ARTIFICIAL_STRESS: f64 = 0.15;

/// A shot's default time integrator: velocity Verlet, one rate evaluation per
/// step ([`Integrator::Verlet`]). [`Integrator::Midpoint`] is the
/// alternative; the two agree on the Table 3 depths within 0.34%
/// (docs/sph.md, Validation against the paper).
pub const DEFAULT_INTEGRATOR: Integrator = Integrator::Verlet;

/// A shot's default Courant number. Depths at 0.3, 0.4 and 0.5 agree within
/// 0.5% in the hardest Table 3 shot, and 0.4 takes a quarter fewer steps than
/// 0.3 (docs/sph.md, The model).
pub const DEFAULT_CFL: f64 = 0.4;

/// The named resolutions of a shot: `coarse` (0.8 mm spacing, for tests) and
/// `paper` (0.25 mm: about 70,000 target particles in the default 40 x 110 mm
/// cylinder, like the paper's 71,000), as (name, spacing in m).
pub const RESOLUTIONS: [(&str, f64); 2] = [("coarse", 0.8e-3), ("paper", 0.25e-3)];

/// The particle spacing (m) of a named resolution.
pub fn resolution_spacing(name: &str) -> Option<f64> {
    RESOLUTIONS
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name.trim()))
        .map(|(_, dx)| *dx)
}

/// One penetration scene (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Penetration {
    /// Target material.
    pub material: Material,
    /// Projectile mass (kg).
    pub mass: f64,
    /// Projectile diameter (m).
    pub diameter: f64,
    /// Its nose (flat unless set).
    pub nose: Nose,
    /// Impact speed (m/s).
    pub speed: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Target radius (m).
    pub target_radius: f64,
    /// Target thickness (m).
    pub target_depth: f64,
    /// Stop after this time (s) if the projectile is still moving.
    pub max_time: f64,
    /// Courant number of the step ([`DEFAULT_CFL`], 0.4, by default).
    pub cfl: f64,
    /// Monaghan artificial viscosity's linear and quadratic coefficients
    /// (alpha, beta); (1, 2) by default.
    pub viscosity: (f64, f64),
    /// Shaw and Reid's acceleration correction of the viscosity, a fraction in
    /// [0, 1] ([`Settings::acceleration_correction`]); 0 (none) by default.
    pub acceleration_correction: f64,
    /// The artificial stress's coefficient, the tensile instability's control
    /// ([`Settings::artificial_stress`]); [`DEFAULT_ARTIFICIAL_STRESS`] (0.15)
    /// by default. The
    /// held flat punch's stress depends on it strongly (docs/sph.md, A punch held at rest).
    pub artificial_stress: f64,
    /// Density diffusion's delta, in [0, 1] ([`Settings::density_diffusion`]);
    /// 0 (none) by default.
    pub density_diffusion: f64,
    /// The axisymmetric momentum equation's axial row ([`AxialForm`]);
    /// [`AxialForm::HoopSource`] by default.
    pub axial_form: AxialForm,
    /// The time integrator ([`Integrator`]); [`DEFAULT_INTEGRATOR`]
    /// ([`Integrator::Verlet`]) by default.
    pub integrator: Integrator,
    /// The target's outer side and bottom absorb outgoing waves (viscous
    /// dashpots, [`Absorb`]), standing in for a semi-infinite target; if false
    /// the side is free and the bottom rests on a rigid support, which
    /// reflects. True by default.
    pub absorbing: bool,
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since impact (s).
    pub time: f64,
    /// Depth of the nose tip (a flat nose's face) below the original surface (m).
    pub depth: f64,
    /// Projectile speed (m/s), positive into the target.
    pub velocity: f64,
    /// Deceleration (m/s^2).
    pub deceleration: f64,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The history, one sample every few steps and the last.
    pub history: Vec<Sample>,
    /// Whether the projectile came to rest (else `max_time` ended the run).
    pub stopped: bool,
    /// Steps taken.
    pub steps: usize,
    /// Rate evaluations (the pair sums) taken: what a step costs depends on
    /// the [`Integrator`].
    pub evaluations: usize,
    /// Particles in the target.
    pub particles: usize,
    /// The target's energies at the end (J).
    pub energies: Energies,
    /// The projectile's kinetic energy at impact and at the end (J).
    pub projectile_kinetic: (f64, f64),
    /// Particles reflected back across the face.
    pub reflections: usize,
    /// The share of the impact momentum those corrections took from the
    /// projectile (the rest came from the contact's pressure).
    pub correction_share: f64,
    /// The target's final state.
    pub target: Particles,
}

impl Outcome {
    /// The relative energy error: (final total - initial)/initial, target and
    /// projectile together, with what left through the absorbing walls and
    /// what the contact corrections took counted in the total.
    pub fn energy_error(&self) -> f64 {
        let e = &self.energies;
        let total = e.kinetic + e.internal + e.absorbed + e.contact + self.projectile_kinetic.1;
        total / self.projectile_kinetic.0 - 1.0
    }
}

impl Penetration {
    /// The scene for a rigid flat-nosed projectile of mass m (kg) and diameter D
    /// (m) at speed v0 (m/s) into `target`, whose elastic constants and yield
    /// stress come from the target and whose equation of state is the given
    /// Mie-Gruneisen (c0 m/s, s, Gamma0) at the target's density. The target
    /// cylinder and the time limit are set from the spacing and the scene.
    ///
    /// # Errors
    /// As [`Penetration::validate`].
    #[allow(clippy::too_many_arguments)]
    pub fn flat(
        target: &Target,
        (c0, s, gamma0): (f64, f64, f64),
        mass: f64,
        diameter: f64,
        speed: f64,
        spacing: f64,
        target_radius: f64,
        target_depth: f64,
    ) -> Result<Self, SphError> {
        let p = Penetration {
            material: Material {
                eos: Eos::MieGruneisen {
                    rho0: target.density(),
                    c0,
                    s,
                    gamma0,
                },
                shear_modulus: target.youngs_modulus() / (2.0 * (1.0 + target.poisson_ratio())),
                yield_stress: target.yield_stress(),
                tension_cutoff: DEFAULT_TENSION_CUTOFF,
            },
            mass,
            diameter,
            nose: Nose::Flat(Flat),
            speed,
            spacing,
            target_radius,
            target_depth,
            // Ten times the time to cross the target at the impact speed.
            max_time: 10.0 * target_depth / speed.max(1e-9),
            cfl: DEFAULT_CFL,
            viscosity: (Settings::default().alpha, Settings::default().beta),
            acceleration_correction: 0.0,
            artificial_stress: DEFAULT_ARTIFICIAL_STRESS,
            density_diffusion: Settings::default().density_diffusion,
            axial_form: AxialForm::default(),
            integrator: DEFAULT_INTEGRATOR,
            absorbing: true,
        };
        p.validate()?;
        Ok(p)
    }

    /// The run as a shot in the loader's form: its history (t, depth, velocity,
    /// deceleration) and its final depth and stop time, stated to half a
    /// particle spacing.
    ///
    /// # Errors
    /// [`SphError::Parameter`] if the projectile cannot be built.
    pub fn to_shot(&self, outcome: &Outcome, target: &Target, id: &str, file: &str) -> Result<Shot, SphError> {
        let projectile = Projectile::new(self.mass, self.diameter, self.nose.clone(), 0.0)
            .map_err(|e| SphError::Parameter(e.to_string()))?;
        let h = &outcome.history;
        let last = h.last().copied().unwrap_or(Sample {
            time: 0.0,
            depth: 0.0,
            velocity: self.speed,
            deceleration: 0.0,
        });
        Ok(Shot {
            id: id.to_string(),
            source: Source::Sph,
            target: target.clone(),
            projectile,
            impact_velocity: self.speed,
            history: Some(ShotHistory {
                time: h.iter().map(|s| s.time).collect(),
                depth: h.iter().map(|s| s.depth).collect(),
                velocity: Some(h.iter().map(|s| s.velocity.max(0.0)).collect()),
                deceleration: Some(h.iter().map(|s| s.deceleration).collect()),
            }),
            final_depth: outcome.stopped.then_some(Observation {
                value: last.depth,
                uncertainty: Uncertainty::StandardDeviation(0.5 * self.spacing),
            }),
            stop_time: outcome.stopped.then_some(Observation {
                value: last.time,
                uncertainty: Uncertainty::Unknown,
            }),
            depth_noise: None,
            file: file.to_string(),
        })
    }

    /// The target cylinder (rings on a rigid support, original surface at z = 0)
    /// and the projectile as a punch whose face touches it.
    pub(super) fn simulation(&self, threads: usize) -> Result<Simulation, SphError> {
        let dx = self.spacing;
        let nr = (self.target_radius / dx).round() as usize;
        let nz = (self.target_depth / dx).round() as usize;
        // Layers from z = -(nz - 1/2) dx up to the surface layer at z = -dx/2.
        let rho0 = self.material.eos.rho0();
        let mut target = Particles::rings(nr, nz, dx, -(nz as f64 - 0.5) * dx, rho0);
        for i in 0..target.len() {
            let bottom = target.y[i] < -(nz as f64 - 1.0) * dx;
            let side = target.x[i] > (nr as f64 - 1.0) * dx;
            if self.absorbing {
                // The outermost ring and the lowest layer absorb (the corner
                // ring takes the bottom's normal).
                if bottom {
                    target.absorb[i] = Absorb::NormalY;
                } else if side {
                    target.absorb[i] = Absorb::NormalX;
                }
            } else if bottom {
                // The bottom layer rests on a rigid support.
                target.fix_vy[i] = true;
            }
        }
        let mut sim = Simulation::new(target, dx, self.material, self.settings(threads))?;
        if !matches!(self.nose, Nose::Flat(_)) {
            sim.nose = Some(NoseSurface::new(&self.nose, 0.5 * self.diameter)?);
        }
        sim.punch = Some(Punch {
            mass: self.mass,
            radius: 0.5 * self.diameter,
            face: 0.0,
            velocity: -self.speed,
            deceleration: 0.0,
            force: 0.0,
        });
        Ok(sim)
    }

    /// An error if any particle's state stopped being finite.
    pub(super) fn check_finite(&self, sim: &Simulation) -> Result<(), SphError> {
        let p = &sim.particles;
        match (0..p.len())
            .find(|&i| !(p.vx[i].is_finite() && p.vy[i].is_finite() && p.rho[i] > 0.0 && p.e[i].is_finite()))
        {
            Some(i) => Err(SphError::Unstable(format!(
                "particle {i} lost a finite state at step {}, t = {:.3} us (at r = {:.3} mm, z = {:.3} mm, with \
                 velocity ({:.4e}, {:.4e}) m/s, density {:.4e} kg/m^3, specific internal energy {:.4e} J/kg; the \
                 punch face at z = {:.3} mm); refine the spacing or lower the CFL number",
                sim.steps,
                sim.time * 1e6,
                p.x[i] * 1e3,
                p.y[i] * 1e3,
                p.vx[i],
                p.vy[i],
                p.rho[i],
                p.e[i],
                sim.punch.map_or(f64::NAN, |q| q.face * 1e3)
            ))),
            None => Ok(()),
        }
    }

    /// Checks the scene.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the bad quantity and its unit.
    pub fn validate(&self) -> Result<(), SphError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SphError::Parameter(format!(
                    "{what} = {v}: expected a positive, finite value"
                )))
            }
        };
        positive("projectile mass (kg)", self.mass)?;
        positive("projectile diameter (m)", self.diameter)?;
        positive("impact speed (m/s)", self.speed)?;
        positive("particle spacing (m)", self.spacing)?;
        positive("target radius (m)", self.target_radius)?;
        positive("target depth (m)", self.target_depth)?;
        positive("maximum time (s)", self.max_time)?;
        if self.spacing > 0.25 * self.diameter {
            return Err(SphError::Parameter(format!(
                "particle spacing {} m: expected at most a quarter of the projectile diameter ({} m), so two rings lie under the nose",
                self.spacing,
                0.25 * self.diameter
            )));
        }
        if self.target_radius < self.diameter {
            return Err(SphError::Parameter(format!(
                "target radius {} m: expected at least the projectile diameter {} m",
                self.target_radius, self.diameter
            )));
        }
        // The numerical settings are checked here too, before any run's time
        // is spent, by the same rules the simulation applies.
        self.settings(1).validate()?;
        self.material.validate()
    }

    /// The simulation's numerical settings for this scene on `threads` workers.
    fn settings(&self, threads: usize) -> Settings {
        Settings {
            geometry: Geometry::Axisymmetric,
            threads,
            cfl: self.cfl,
            alpha: self.viscosity.0,
            beta: self.viscosity.1,
            acceleration_correction: self.acceleration_correction,
            artificial_stress: self.artificial_stress,
            density_diffusion: self.density_diffusion,
            axial_form: self.axial_form,
            integrator: self.integrator,
            ..Default::default()
        }
    }

    /// The quasi-static deceleration kA A0 Y0 pi R^2 / m (m/s^2) the rigid
    /// model gives this projectile in this target: Bishop's A0 from the
    /// solid's elastic constants (E and nu from its shear modulus and the
    /// equation of state's bulk modulus), kA for the nose without friction.
    /// 0 if the target has no strength or the factors cannot be had. It sets
    /// the run's [`StopClock`], the progress bar's estimate of the stop.
    pub fn quasi_static_deceleration(&self) -> f64 {
        let (g, k) = (self.material.shear_modulus, self.material.eos.bulk_modulus());
        let e = 9.0 * k * g / (3.0 * k + g);
        let nu = (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g));
        let y = self.material.yield_stress;
        let a0 = crate::cavity::A0Law::Bishop
            .a0_from(e, nu, y)
            .ok()
            .flatten()
            .unwrap_or(0.0);
        let ka = self.nose.factors(0.0).map_or(0.0, |f| f.ka);
        let radius = 0.5 * self.diameter;
        let alpha = ka * a0 * y * std::f64::consts::PI * radius * radius / self.mass;
        if alpha.is_finite() {
            alpha.max(0.0)
        } else {
            0.0
        }
    }

    /// Runs the scene. `progress(time, estimated stop time)` is called every
    /// few steps (the estimate is the rigid model's, [`StopClock`]) and once
    /// at the end with the two equal, so a bar reaches 100%.
    ///
    /// # Errors
    /// As [`Penetration::validate`], and [`SphError::Unstable`] if a particle's
    /// state stops being finite (the run is then meaningless).
    pub fn run(&self, threads: usize, progress: &dyn Fn(f64, f64)) -> Result<Outcome, SphError> {
        self.validate()?;
        let dx = self.spacing;
        let mut sim = self.simulation(threads)?;
        let mut history = vec![Sample {
            time: 0.0,
            depth: 0.0,
            velocity: self.speed,
            deceleration: 0.0,
        }];
        let every = 10;
        let mut stopped = false;
        let mut clock = StopClock::new(self.quasi_static_deceleration(), self.max_time);
        while sim.time < self.max_time {
            let punch = sim.punch.unwrap_or_else(|| unreachable!("the punch was set above"));
            // The projectile crosses at most a tenth of a spacing per step.
            let dt = sim.stable_step().min(0.1 * dx / punch.velocity.abs().max(1e-9));
            sim.step(dt);
            let punch = sim.punch.unwrap_or_else(|| unreachable!("the punch was set above"));
            self.check_finite(&sim)?;
            let done = punch.velocity >= 0.0;
            if sim.steps % every == 0 || done {
                // On the step where the speed crosses zero the face may already
                // have moved back by a hair; the depth reached is the deepest one
                // so far, and the history stays monotone as the loader demands.
                let deepest = history.last().map_or(0.0, |s| s.depth);
                history.push(Sample {
                    time: sim.time,
                    depth: (-punch.face).max(deepest),
                    velocity: -punch.velocity,
                    deceleration: punch.deceleration,
                });
                if !done {
                    progress(sim.time, clock.update(sim.time, -punch.velocity, punch.deceleration));
                }
            }
            if done {
                stopped = true;
                break;
            }
        }
        progress(sim.time, sim.time);
        let punch = sim.punch.unwrap_or_else(|| unreachable!("the punch was set above"));
        Ok(Outcome {
            history,
            stopped,
            steps: sim.steps,
            evaluations: sim.evaluations,
            particles: sim.particles.len(),
            energies: sim.energies(),
            projectile_kinetic: (
                0.5 * self.mass * self.speed * self.speed,
                0.5 * self.mass * punch.velocity * punch.velocity,
            ),
            reflections: sim.reflections,
            correction_share: sim.correction_impulse / (self.mass * self.speed),
            target: sim.particles,
        })
    }
}

/// Aluminium of Shaw (2012) Table 1 (E 68.9 GPa, nu 0.33, rho 2710 kg/m^3,
/// Y0 0.4 GPa for aluminium-1 and 0.8 GPa for aluminium-2) with the
/// Mie-Gruneisen constants of 6061 aluminium (Meyers 1994, Table 5.2: c0 5350
/// m/s, s 1.34, Gamma0 2.0).
pub fn aluminium(yield_stress: f64) -> Material {
    let (e, nu) = (68.9e9, 0.33);
    Material {
        eos: Eos::MieGruneisen {
            rho0: 2710.0,
            c0: 5350.0,
            s: 1.34,
            gamma0: 2.0,
        },
        shear_modulus: e / (2.0 * (1.0 + nu)),
        yield_stress,
        tension_cutoff: f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_named_resolutions_are_the_documented_spacings() {
        assert_eq!(resolution_spacing("coarse"), Some(0.8e-3));
        assert_eq!(resolution_spacing(" Paper "), Some(0.25e-3));
        assert_eq!(resolution_spacing("fine"), None);
    }
}
