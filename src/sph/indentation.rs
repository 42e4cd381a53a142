//! A driven flat punch: the at-rest interface stress study (Shaw 2012, Table
//! 2, has 1.45-1.48 GPa for aluminium-1 when the nose comes to rest; Bishop's
//! A0 Y0 is 1.4535 GPa).
//!
//! The projectile of a [`Penetration`] scene is driven as if of infinite mass
//! by a programme, [`Drive`]: at the scene's speed to a depth, slowed linearly
//! to rest, then held still. The force on it while moving is the resistance
//! at that speed; the force while held is the stress at rest, with the
//! artificial viscosity's share (which needs motion) gone.

use super::penetration::Penetration;
use super::solid::{Particles, Punch, Simulation};
use super::SphError;

/// A driven punch's programme (SI): at the scene's speed to `depth` (m), then
/// slowed linearly to rest over `ramp` (s), then held still for `hold` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Depth of the face at the end of the constant-speed part (m).
    pub depth: f64,
    /// Time over which the speed then falls linearly to zero (s, >= 0); the
    /// face moves on by speed * ramp / 2.
    pub ramp: f64,
    /// Time held at rest after the ramp (s, >= 0).
    pub hold: f64,
    /// Mass-proportional damping of the target's velocities during the hold
    /// (1/s, >= 0; 0 for none): each step multiplies every particle's velocity
    /// by exp(-damping dt), booked as [`IndentSample::damped`]. This is dynamic
    /// relaxation, the explicit codes' way to a static state: the force is
    /// zero at rest, so the static solution is unchanged, but the target's
    /// elastic ringing, which the artificial viscosity hardly damps, dies out.
    /// Measured (docs/sph.md, A punch held at rest): at 1e5/s it took only a third of the
    /// held target's kinetic energy (0.004-0.011 J left against 0.007-0.015
    /// J) and left the held stress's creep as it was: that energy is
    /// particle-scale motion, made again faster than the damping takes it.
    pub damping: f64,
}

impl Drive {
    /// Constant speed to `depth` (m), no ramp and no hold.
    pub fn to_depth(depth: f64) -> Self {
        Drive {
            depth,
            ramp: 0.0,
            hold: 0.0,
            damping: 0.0,
        }
    }

    /// Checks the programme.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the bad part and its unit.
    pub fn validate(&self) -> Result<(), SphError> {
        if !(self.depth.is_finite() && self.depth > 0.0) {
            return Err(SphError::Parameter(format!(
                "indentation depth {} m: expected a positive, finite value",
                self.depth
            )));
        }
        for (what, v) in [("ramp", self.ramp), ("hold", self.hold)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SphError::Parameter(format!(
                    "indentation {what} time {v} s: expected a finite time >= 0"
                )));
            }
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(SphError::Parameter(format!(
                "hold damping {} 1/s: expected a finite rate >= 0",
                self.damping
            )));
        }
        Ok(())
    }

    /// The punch's speed (m/s, into the target) at time t (s) for `speed`.
    pub fn speed_at(&self, speed: f64, t: f64) -> f64 {
        let t_drive = self.depth / speed;
        if t < t_drive {
            speed
        } else if t < t_drive + self.ramp {
            speed * (1.0 - (t - t_drive) / self.ramp)
        } else {
            0.0
        }
    }

    /// When the programme ends (s) for `speed` (m/s).
    pub fn duration(&self, speed: f64) -> f64 {
        self.depth / speed + self.ramp + self.hold
    }
}

/// One recorded instant of a driven punch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndentSample {
    /// Time since contact (s).
    pub time: f64,
    /// Depth of the face below the original surface (m).
    pub depth: f64,
    /// The punch's speed over the step just taken (m/s, into the target).
    pub speed: f64,
    /// The interface stress F/(pi D^2/4) (Pa), F the particles' push on the
    /// punch over that step.
    pub stress: f64,
    /// The punch's work on the target so far, the sum of F v dt (J).
    pub work: f64,
    /// The target's kinetic energy (J).
    pub kinetic: f64,
    /// The target's internal energy, strain energy and heat (J).
    pub internal: f64,
    /// Plastic work so far (J).
    pub plastic: f64,
    /// The artificial viscosity's work so far (J).
    pub viscous: f64,
    /// Kinetic energy taken by the hold's damping so far (J).
    pub damped: f64,
    /// Contact corrections so far: particles a step carried into the punch
    /// and the contact put back out (its face or its shank's side).
    pub reflections: usize,
    /// The power of the artificial stress's forces on the target's motion at
    /// this sample (W), taken from the internal energy
    /// ([`crate::sph::solid::Simulation::artificial_parts`]; sampled,
    /// so the held study can ask whether it feeds the particle-scale motion).
    pub artificial_power: f64,
    /// The artificial viscosity's part of `stress` at this sample (Pa): what
    /// the stress would lose without it, in this state.
    pub viscous_stress: f64,
    /// The artificial stress's part of `stress` at this sample (Pa).
    pub artificial_stress: f64,
}

impl Penetration {
    /// The projectile driven by `drive` (as if of infinite mass; `mass` and
    /// `max_time` are not used): the interface stress every ten steps and at
    /// the end.
    ///
    /// Measured (docs/sph.md): while the punch moves, the stress
    /// grows with the speed (the artificial viscosity's share); held at rest
    /// on a rigid support it creeps down, in a 40 x 80 mm target through
    /// A0 Y0 (1.396 GPa over 100-200 us of the hold, 1.28 GPa at 225-300
    /// us), and the creep's plastic work grows with the artificial stress's
    /// coefficient: at 0.15 instead of the shots' 0.3 the held stress stays
    /// within 5% of A0 Y0 over 150-300 us of the hold (absorbing walls carry
    /// a static load only by letting the target drift away, so a held study
    /// wants `absorbing: false`). The
    /// samples carry the punch's work and the target's energies, which close
    /// with what the hold's damping took (test).
    ///
    /// # Errors
    /// As [`Penetration::run`], and [`Drive::validate`]'s.
    pub fn indent(&self, drive: &Drive, threads: usize) -> Result<Vec<IndentSample>, SphError> {
        Ok(self.indent_states(drive, threads)?.samples)
    }

    /// As [`Penetration::indent`], with the target's state when the hold
    /// began and at the end, to map where it moved and flowed while held.
    ///
    /// # Errors
    /// As [`Penetration::indent`].
    pub fn indent_states(&self, drive: &Drive, threads: usize) -> Result<Indentation, SphError> {
        drive.validate()?;
        let end = drive.duration(self.speed);
        let scene = Penetration {
            mass: 1.0,
            max_time: end,
            ..self.clone()
        };
        scene.validate()?;
        let mut sim = scene.simulation(threads)?;
        punch(&mut sim).mass = f64::INFINITY;
        let area = std::f64::consts::PI * scene.diameter * scene.diameter / 4.0;
        // The step is also kept to a tenth of a spacing's travel.
        let travel_step = 0.1 * scene.spacing / scene.speed;
        let rest = end - drive.hold;
        let (mut damped, mut work) = (0.0, 0.0);
        let mut held = None;
        let mut out = Vec::new();
        while sim.time < end {
            let speed = drive.speed_at(scene.speed, sim.time);
            if held.is_none() && sim.time >= rest && drive.hold > 0.0 {
                held = Some(sim.particles.clone());
            }
            punch(&mut sim).velocity = -speed;
            let dt = sim.stable_step().min(travel_step).min(end - sim.time);
            sim.step(dt);
            scene.check_finite(&sim)?;
            work += punch(&mut sim).force * speed * dt;
            if drive.damping > 0.0 && sim.time > rest {
                let keep = (-drive.damping * dt).exp();
                let p = &mut sim.particles;
                for i in 0..p.len() {
                    let v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
                    damped += 0.5 * p.mass[i] * v2 * (1.0 - keep * keep);
                    p.vx[i] *= keep;
                    p.vy[i] *= keep;
                }
            }
            if sim.steps % 10 == 0 || sim.time >= end {
                let p = *punch(&mut sim);
                let energies = sim.energies();
                let parts = sim.artificial_parts();
                out.push(IndentSample {
                    time: sim.time,
                    depth: -p.face,
                    speed,
                    stress: p.force / area,
                    work,
                    kinetic: energies.kinetic,
                    internal: energies.internal,
                    plastic: energies.plastic,
                    viscous: energies.viscous,
                    damped,
                    reflections: sim.reflections,
                    artificial_power: parts.stress_power,
                    viscous_stress: parts.viscous_force / area,
                    artificial_stress: parts.stress_force / area,
                });
            }
        }
        Ok(Indentation {
            samples: out,
            held,
            end: sim.particles,
        })
    }
}

/// A driven punch's run: its samples and the target's states.
#[derive(Debug, Clone)]
pub struct Indentation {
    /// As [`Penetration::indent`].
    pub samples: Vec<IndentSample>,
    /// The target when the hold began (None without a hold).
    pub held: Option<Particles>,
    /// The target at the end.
    pub end: Particles,
}

/// The punch of a simulation built from a penetration scene, which always has one.
fn punch(sim: &mut Simulation) -> &mut Punch {
    sim.punch
        .as_mut()
        .unwrap_or_else(|| unreachable!("a penetration scene has a punch"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_programme_ramps_to_rest_and_holds() {
        let d = Drive {
            depth: 4e-3,
            ramp: 10e-6,
            hold: 5e-6,
            damping: 0.0,
        };
        let v = 100.0;
        assert_eq!(d.speed_at(v, 0.0), v);
        assert_eq!(d.speed_at(v, 39.9e-6), v);
        assert!((d.speed_at(v, 45e-6) - 50.0).abs() < 1e-9);
        assert_eq!(d.speed_at(v, 50e-6), 0.0);
        assert_eq!(d.speed_at(v, 54e-6), 0.0);
        assert!((d.duration(v) - 55e-6).abs() < 1e-15);
        assert!(Drive::to_depth(1e-3).validate().is_ok());
        for bad in [
            Drive::to_depth(-1e-3),
            Drive::to_depth(f64::NAN),
            Drive { ramp: -1e-6, ..d },
            Drive {
                hold: f64::INFINITY,
                ..d
            },
            Drive { damping: -1.0, ..d },
            Drive { damping: f64::NAN, ..d },
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(
                (e.contains("indentation") || e.contains("hold damping")) && e.contains("expected"),
                "{e}"
            );
        }
    }
}
