//! Time stepping: the midpoint predictor-corrector and velocity Verlet, the
//! update of the particles, and the energy book.

use super::{contact::*, particles::*, rates::*, settings::*, simulation::*};
use crate::sph::strength::{self, Deviator};

/// The columns [`Simulation::advance`] writes, for particles `lo..lo + x.len()`.
pub(super) struct Advancing<'a> {
    pub(super) lo: usize,
    pub(super) x: &'a mut [f64],
    pub(super) y: &'a mut [f64],
    pub(super) vx: &'a mut [f64],
    pub(super) vy: &'a mut [f64],
    pub(super) rho: &'a mut [f64],
    pub(super) e: &'a mut [f64],
    pub(super) s: &'a mut [Deviator],
    pub(super) plastic_strain: &'a mut [f64],
}

/// What a Verlet step hands the next: the rates at its end and the punch's
/// acceleration and force from them, valid while the step count and the
/// punch are as they were left.
pub(super) struct Carried {
    pub(super) steps: usize,
    pub(super) punch: Option<Punch>,
    pub(super) rates: Vec<Rates>,
    pub(super) punch_acceleration: f64,
    pub(super) punch_force: f64,
}

impl Simulation {
    /// Advances `state` in place by dt with the given rates, keeping its first
    /// `rates.len()` particles and dropping the rest (its ghosts, whose room
    /// stays for the next step's); positions move with the velocities
    /// `v_for_x` (x and y columns). Returns the plastic work done (J/m). In
    /// place, so a step copies the state no more than it must.
    ///
    /// The particles are updated in `ADVANCE_PIECES` fixed contiguous pieces
    /// shared among the threads, and the pieces' plastic work is added in
    /// piece order, so the result does not depend on the thread count.
    pub(super) fn advance(&self, state: &mut Particles, rates: &[Rates], v_for_x: (&[f64], &[f64]), dt: f64) -> f64 {
        const ADVANCE_PIECES: usize = 16;
        let m = &self.material;
        let n = rates.len();
        state.truncate(n);
        let per = n.div_ceil(ADVANCE_PIECES).max(1);
        let o = state;
        let (mass, fix_vx, fix_vy) = (&o.mass, &o.fix_vx, &o.fix_vy);
        let mut pieces: Vec<Advancing> = o.x[..n]
            .chunks_mut(per)
            .zip(o.y[..n].chunks_mut(per))
            .zip(o.vx[..n].chunks_mut(per))
            .zip(o.vy[..n].chunks_mut(per))
            .zip(o.rho[..n].chunks_mut(per))
            .zip(o.e[..n].chunks_mut(per))
            .zip(o.s[..n].chunks_mut(per))
            .zip(o.plastic_strain[..n].chunks_mut(per))
            .enumerate()
            .map(|(c, (((((((x, y), vx), vy), rho), e), s), plastic_strain))| Advancing {
                lo: c * per,
                x,
                y,
                vx,
                vy,
                rho,
                e,
                s,
                plastic_strain,
            })
            .collect();
        let threads = crate::threads::clamp(self.settings.threads);
        let work = crate::threads::each_mut(&mut pieces, threads, |a| {
            let mut plastic = 0.0;
            for k in 0..a.x.len() {
                let i = a.lo + k;
                let r = &rates[i];
                a.x[k] += dt * v_for_x.0[i];
                a.y[k] += dt * v_for_x.1[i];
                a.vx[k] = if fix_vx[i] { 0.0 } else { a.vx[k] + dt * r.ax };
                a.vy[k] = if fix_vy[i] { 0.0 } else { a.vy[k] + dt * r.ay };
                let rho = a.rho[k];
                a.rho[k] += dt * r.drho;
                let (s, dep) = strength::update(&a.s[k], &r.grad_v, r.d_out, dt, m.shear_modulus, m.yield_stress);
                a.s[k] = s;
                a.plastic_strain[k] += dep;
                // The elastic energy the return removes is dissipated: Y0 dep
                // per volume, at the density the step began with.
                let dw = if dep > 0.0 { m.yield_stress * dep / rho } else { 0.0 };
                a.e[k] += dt * r.de;
                plastic += mass[i] * dw;
            }
            plastic
        });
        drop(pieces);
        work.iter().sum()
    }

    /// One step of dt (s) by the settings' [`Integrator`], neighbours found
    /// once; then the contact corrections.
    pub fn step(&mut self, dt: f64) {
        let end = match self.settings.integrator {
            Integrator::Midpoint => {
                self.step_midpoint(dt);
                None
            }
            Integrator::Verlet => Some(self.step_verlet(dt)),
        };
        self.correct_contact();
        self.time += dt;
        self.steps += 1;
        // The end's rates are carried for the state the step leaves, contact
        // corrections included, and for the punch as it is now.
        self.carried = end.map(|(rates, punch_acceleration, punch_force)| Carried {
            steps: self.steps,
            punch: self.punch,
            rates,
            punch_acceleration,
            punch_force,
        });
    }

    /// Velocity Verlet with the trapezoidal corrector ([`Integrator::Verlet`]):
    /// one rate evaluation, at the predicted end of the step. Returns that
    /// evaluation's rates and the punch's acceleration and force from them,
    /// for the next step's start.
    pub(super) fn step_verlet(&mut self, dt: f64) -> (Vec<Rates>, f64, f64) {
        let mut base = std::mem::take(&mut self.particles);
        let n = base.len();
        let carried = self
            .carried
            .take()
            .filter(|c| c.steps == self.steps && c.punch == self.punch && c.rates.len() == n);
        let (r0, a0, f0) = match carried {
            Some(c) => (c.rates, c.punch_acceleration, c.punch_force),
            None => {
                let e = self.evaluation(base);
                let r = self.rates_at(&e);
                self.evaluations += 1;
                let (a, f) = (self.punch_acceleration(&e.ext, &r), Self::punch_force(&e.ext, &r));
                base = e.ext;
                base.truncate(n);
                (r, a, f)
            }
        };
        // The half-step velocities move the positions: x + dt v + dt^2 a / 2.
        let threads = crate::threads::clamp(self.settings.threads);
        let vhx = crate::threads::map(n, threads, |i| base.vx[i] + 0.5 * dt * r0[i].ax);
        let vhy = crate::threads::map(n, threads, |i| base.vy[i] + 0.5 * dt * r0[i].ay);
        // The predicted end: everything advanced by the start's rates.
        let mut pred = base.prefix_with_room(n, n / 8 + 16);
        self.advance(&mut pred, &r0, (&vhx, &vhy), dt);
        let punch0 = self.punch_state();
        let punch1 = (punch0.0 + dt * (punch0.1 + 0.5 * dt * a0), punch0.1 + dt * a0);
        let end = self.evaluation_at(pred, punch1);
        let r1 = self.rates_at(&end);
        self.evaluations += 1;
        let (a1, f1) = (self.punch_acceleration(&end.ext, &r1), Self::punch_force(&end.ext, &r1));
        drop(end);
        // The trapezoid of the start's and the end's rates advances the base.
        let mean: Vec<Rates> = crate::threads::map(n, threads, |i| r0[i].mean(&r1[i]));
        let plastic = self.advance(&mut base, &mean, (&vhx, &vhy), dt);
        self.book(&mean, &base.mass, dt, plastic);
        self.particles = base;
        if let Some(p) = &mut self.punch {
            p.force = 0.5 * (f0 + f1);
            p.face = punch1.0;
            p.velocity += 0.5 * dt * (a0 + a1);
            p.deceleration = 0.5 * (a0 + a1);
        }
        (r1, a1, f1)
    }

    /// One step of dt (s): midpoint predictor-corrector, neighbours found once.
    pub(super) fn step_midpoint(&mut self, dt: f64) {
        // The step's base state with its ghosts appended; its first n entries
        // are the particles, which are taken back at the end of the step.
        let particles = std::mem::take(&mut self.particles);
        let Evaluation {
            n,
            ext,
            nb,
            map,
            walls,
            punch: punch0,
        } = self.evaluation(particles);
        let r0 = self.rates(&ext, &nb, n, &walls, punch0);
        let mut half = ext.prefix_with_room(n, map.len() + map.len() / 8 + 16);
        self.advance(&mut half, &r0, (&ext.vx, &ext.vy), 0.5 * dt);
        // The punch by the same midpoint rule: its force is the reaction to the
        // wall ghosts' push on the particles (momentum is conserved).
        let a0 = self.punch_acceleration(&ext, &r0);
        let punch_half = (punch0.0 + 0.5 * dt * punch0.1, punch0.1 + 0.5 * dt * a0);
        // The same ghosts and neighbour list serve the half step.
        let half = self.with_ghosts(half, &map, punch_half);
        let r1 = self.rates(&half, &nb, n, &walls, punch_half);
        self.evaluations += 2;
        let a1 = self.punch_acceleration(&ext, &r1);
        let force = Self::punch_force(&ext, &r1);
        if let Some(p) = &mut self.punch {
            p.force = force;
            p.face += dt * punch_half.1;
            p.velocity += dt * a1;
            p.deceleration = a1;
        }
        // The corrector updates the base state in place: it is not needed again.
        let mut next = ext;
        let plastic = self.advance(&mut next, &r1, (&half.vx, &half.vy), dt);
        self.book(&r1, &next.mass, dt, plastic);
        self.particles = next;
    }

    /// Books a step's dissipation: the viscous heating and the absorbing
    /// boundaries' take at the rates that advanced it over dt, and the
    /// plastic work its stress update returned (J; J/m in plane strain).
    pub(super) fn book(&mut self, rates: &[Rates], mass: &[f64], dt: f64, plastic: f64) {
        self.viscous += dt * rates.iter().zip(mass).map(|(r, m)| m * r.de_visc).sum::<f64>();
        self.plastic += plastic;
        self.absorbed += dt * rates.iter().zip(mass).map(|(r, m)| m * r.absorbed).sum::<f64>();
    }

    /// Steps at the stable step until `t_end` (s); returns the steps taken.
    pub fn run_until(&mut self, t_end: f64) -> usize {
        let start = self.steps;
        while self.time < t_end {
            let dt = self.stable_step().min(t_end - self.time);
            if dt.is_nan() || dt <= 0.0 {
                break;
            }
            self.step(dt);
        }
        self.steps - start
    }
}
