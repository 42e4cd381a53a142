//! The rigid punch: its state, the force the particles put on it, and the
//! contact corrections that keep particles out of it.

use super::{particles::*, rates::*, simulation::*};

/// A rigid punch (the projectile) moving along y, in contact through mirror
/// ghosts of the particles beneath its nose: they push back when compressed,
/// let go when the material moves away (no sticking), and keep particles from
/// passing the surface. No friction. The nose is a flat face unless the
/// simulation has a [`NoseSurface`](crate::sph::nose_surface::NoseSurface); then `face` is the height of its tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Punch {
    /// Mass (kg).
    pub mass: f64,
    /// Radius (m).
    pub radius: f64,
    /// Height of the face (m).
    pub face: f64,
    /// Velocity along y (m/s; negative moves down into a target below).
    pub velocity: f64,
    /// Its deceleration over the last step (m/s^2, positive when slowing a
    /// downward punch).
    pub deceleration: f64,
    /// The particles' push on it over the last step (N, along +y): with an
    /// infinite mass the punch is driven at constant velocity and this is the
    /// force needed to drive it.
    pub force: f64,
}

/// The kinetic energy (J) of particle i and a free punch together: what a
/// contact correction between them may take (the punch's part is left out
/// when it is driven, infinite mass).
pub(super) fn contact_kinetic(p: &Particles, i: usize, punch: &Punch) -> f64 {
    let own = 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
    if punch.mass.is_finite() {
        own + 0.5 * punch.mass * punch.velocity * punch.velocity
    } else {
        own
    }
}

impl Simulation {
    /// The punch's acceleration from the wall ghosts' push on the particles:
    /// -(sum of M_i a_wall,i)/M_p (0 without a punch); `p` holds the
    /// particles the rates are of (first).
    pub(super) fn punch_acceleration(&self, p: &Particles, rates: &[Rates]) -> f64 {
        self.punch.map_or(0.0, |punch| Self::punch_force(p, rates) / punch.mass)
    }

    /// The force on the punch, -(sum of M_i a_wall,i) (N, along +y).
    pub(super) fn punch_force(p: &Particles, rates: &[Rates]) -> f64 {
        -rates.iter().zip(&p.mass).map(|(r, m)| m * r.ay_wall).sum::<f64>()
    }

    /// The punch's face height and velocity (m, m/s); zeros without one.
    pub(super) fn punch_state(&self) -> (f64, f64) {
        self.punch.map_or((0.0, 0.0), |p| (p.face, p.velocity))
    }

    /// Puts back a particle the step carried inside the projectile.
    pub(super) fn correct_contact(&mut self) {
        if let (Some(punch), Some(nose)) = (&mut self.punch, &self.nose) {
            // A particle the step carried inside the projectile is put back
            // across the nearer of the nose surface and the shank's side. Across
            // the nose, if it was moving into it, it and the punch exchange the
            // normal impulse that stops their approach (an inelastic contact
            // along the normal, the punch moving along the axis only).
            let p = &mut self.particles;
            for i in 0..p.len() {
                let h = p.y[i] - punch.face;
                if !nose.inside(p.x[i], h) {
                    continue;
                }
                let c = nose.contact(p.x[i], h);
                let side = nose.radius() - p.x[i];
                let free = punch.mass.is_finite();
                let before = contact_kinetic(p, i, punch);
                if h >= nose.length() && side < -c.distance {
                    p.x[i] = 2.0 * nose.radius() - p.x[i];
                    p.vx[i] = p.vx[i].max(0.0);
                } else {
                    let [nr, nz] = c.normal;
                    p.x[i] -= 2.0 * c.distance * nr;
                    p.y[i] -= 2.0 * c.distance * nz;
                    let un = p.vx[i] * nr + (p.vy[i] - punch.velocity) * nz;
                    if un < 0.0 {
                        let inv_mass = 1.0 / p.mass[i] + nz * nz / punch.mass;
                        let j = -un / inv_mass;
                        p.vx[i] += j * nr / p.mass[i];
                        p.vy[i] += j * nz / p.mass[i];
                        let dv = -j * nz / punch.mass;
                        if free {
                            self.correction_impulse += punch.mass * dv;
                            punch.velocity += dv;
                        }
                    }
                }
                if free {
                    self.contact += before - contact_kinetic(p, i, punch);
                }
                self.reflections += 1;
            }
        } else if let Some(punch) = &mut self.punch {
            // A particle the step carried past the face is put back across it
            // and shares the face's normal velocity, the momentum it gains
            // taken from the punch (an inelastic contact): it must not pass.
            let p = &mut self.particles;
            for i in 0..p.len() {
                if p.x[i] < punch.radius && p.y[i] > punch.face {
                    let free = punch.mass.is_finite();
                    let before = contact_kinetic(p, i, punch);
                    if p.y[i] - punch.face < punch.radius - p.x[i] {
                        // Nearer the face: back below it, sharing its normal velocity.
                        p.y[i] = 2.0 * punch.face - p.y[i];
                        let common = if punch.mass.is_finite() {
                            (punch.mass * punch.velocity + p.mass[i] * p.vy[i]) / (punch.mass + p.mass[i])
                        } else {
                            // A driven punch keeps its velocity.
                            punch.velocity
                        };
                        p.vy[i] = common;
                        if punch.mass.is_finite() {
                            self.correction_impulse += punch.mass * (common - punch.velocity);
                        }
                        punch.velocity = common;
                    } else {
                        // Nearer the side: back outside the shank, at rest radially.
                        p.x[i] = 2.0 * punch.radius - p.x[i];
                        p.vx[i] = p.vx[i].max(0.0);
                    }
                    if free {
                        self.contact += before - contact_kinetic(p, i, punch);
                    }
                    self.reflections += 1;
                }
            }
        }
    }
}
