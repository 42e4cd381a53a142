//! One rate evaluation: the per-particle rates, the pair sums gathered into
//! them, and the hoop, boundary and artificial terms added per particle.

use super::{ghosts::*, pairs::*, particles::*, settings::*, simulation::*};
use crate::sph::neighbours::Neighbours;

/// Rates of one particle.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Rates {
    pub(super) drho: f64,
    pub(super) ax: f64,
    pub(super) ay: f64,
    pub(super) de: f64,
    pub(super) de_visc: f64,
    pub(super) grad_v: [[f64; 2]; 2],
    /// Out-of-plane strain rate: 0 in plane strain, v_r/r in axisymmetry.
    pub(super) d_out: f64,
    /// The part of ay from the punch's wall ghosts.
    pub(super) ay_wall: f64,
    /// Power per unit mass taken out by an absorbing boundary (W/kg, >= 0).
    pub(super) absorbed: f64,
}

impl Rates {
    /// The mean of two particles' rates, term by term (the trapezoid of a
    /// Verlet step).
    pub(super) fn mean(&self, o: &Rates) -> Rates {
        let m = |a: f64, b: f64| 0.5 * (a + b);
        let (g, h) = (&self.grad_v, &o.grad_v);
        let grad_v = [
            [m(g[0][0], h[0][0]), m(g[0][1], h[0][1])],
            [m(g[1][0], h[1][0]), m(g[1][1], h[1][1])],
        ];
        Rates {
            drho: m(self.drho, o.drho),
            ax: m(self.ax, o.ax),
            ay: m(self.ay, o.ay),
            de: m(self.de, o.de),
            de_visc: m(self.de_visc, o.de_visc),
            grad_v,
            d_out: m(self.d_out, o.d_out),
            ay_wall: m(self.ay_wall, o.ay_wall),
            absorbed: m(self.absorbed, o.absorbed),
        }
    }

    /// Adds another particle's partial sums (the hoop and boundary terms are
    /// added afterwards, per particle).
    pub(super) fn add(&mut self, o: &Rates) {
        self.drho += o.drho;
        self.ax += o.ax;
        self.ay += o.ay;
        self.de += o.de;
        self.de_visc += o.de_visc;
        for a in 0..2 {
            for b in 0..2 {
                self.grad_v[a][b] += o.grad_v[a][b];
            }
        }
        self.ay_wall += o.ay_wall;
    }
}

/// A state ready for rate evaluations ([`Simulation::evaluation`]).
pub(super) struct Evaluation {
    /// The particles' count; `ext` holds them first, then their ghosts.
    pub(super) n: usize,
    pub(super) ext: Particles,
    pub(super) nb: Neighbours,
    pub(super) map: Vec<(usize, Ghost)>,
    pub(super) walls: Vec<WallKind>,
    /// The punch's face height and velocity (m, m/s); zeros without one.
    pub(super) punch: (f64, f64),
}

/// What the artificial terms do in one state ([`Simulation::artificial_parts`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ArtificialParts {
    /// The whole force on the punch in this state (N, along +y; 0 without one).
    pub force: f64,
    /// The power of the artificial stress's forces on the particles' motion
    /// (W; per metre of depth in plane strain), which the pair form of the
    /// energy equation takes from the internal energy (0 without it).
    pub stress_power: f64,
    /// The artificial stress's part of the force on the punch (N, along +y;
    /// 0 without a punch or an artificial stress).
    pub stress_force: f64,
    /// The artificial viscosity's part of the force on the punch (N, along
    /// +y; 0 without a punch or a viscosity).
    pub viscous_force: f64,
}

impl Simulation {
    /// The artificial stress of one particle (Gray et al. 2001): -eps sigma'/rho^2
    /// for each tensile principal stress sigma', rotated back to x, y.
    pub(super) fn artificial(&self, sigma: [f64; 3], rho: f64) -> [f64; 3] {
        artificial_stress(self.settings.artificial_stress, sigma, rho)
    }

    /// The planar mass of particle i: its mass in plane strain, M/(2 pi r) in
    /// axisymmetry (|r| for the mirror ghosts).
    #[inline]
    pub(super) fn planar_mass(&self, p: &Particles, i: usize) -> f64 {
        match self.settings.geometry {
            Geometry::PlaneStrain => p.mass[i],
            Geometry::Axisymmetric => p.mass[i] / (std::f64::consts::TAU * p.x[i].abs().max(1e-3 * self.kernel.h())),
        }
    }

    /// Rates of the first `n` particles of `p` (the rest are ghosts).
    /// `walls` marks the ghosts that stand for the projectile, whose face (or
    /// tip) is at `punch.0` (m) moving at `punch.1` (m/s, along y) in this state.
    pub(super) fn rates(
        &self,
        p: &Particles,
        nb: &Neighbours,
        n: usize,
        walls: &[WallKind],
        punch: (f64, f64),
    ) -> Vec<Rates> {
        let threads = crate::threads::clamp(self.settings.threads);
        let pre = self.pre_records(p, threads);
        let mut summed = self.pair_rates(&pre, nb, n, walls, punch, threads);
        if self.settings.acceleration_correction > 0.0 {
            self.correct_acceleration(p, nb, n, &pre, &mut summed);
        }
        crate::threads::map(n, threads, |i| self.particle_terms(p, &pre, i, summed[i]))
    }

    /// What the pair loop reads of every particle and ghost of `p`.
    pub(super) fn pre_records(&self, p: &Particles, _threads: usize) -> Vec<Pre> {
        let all = p.len();
        let m = &self.material;
        // Per particle: sigma/rho^2, the artificial stress, sound speed and volume.
        let threads = crate::threads::clamp(self.settings.threads);
        crate::threads::map(all, threads, |i| {
            let pr = m.pressure(p.rho[i], p.e[i]);
            let sigma = [p.s[i][0] - pr, p.s[i][1] - pr, p.s[i][2]];
            let r2 = p.rho[i] * p.rho[i];
            Pre {
                x: p.x[i],
                y: p.y[i],
                vx: p.vx[i],
                vy: p.vy[i],
                rho: p.rho[i],
                p: pr,
                s: [sigma[0] / r2, sigma[1] / r2, sigma[2] / r2],
                r: self.artificial(sigma, p.rho[i]),
                c: m.wave_speed(p.rho[i], p.e[i]),
                mu: self.planar_mass(p, i),
                vol: self.planar_mass(p, i) / p.rho[i],
                inv_r: 1.0 / p.x[i].abs(),
                ring: p.mass[i] / std::f64::consts::TAU,
            }
        })
    }

    /// The pair sums of the first `n` particles' rates.
    pub(super) fn pair_rates(
        &self,
        pre: &[Pre],
        nb: &Neighbours,
        n: usize,
        walls: &[WallKind],
        punch: (f64, f64),
        threads: usize,
    ) -> Vec<Rates> {
        let (face_y, wall_v) = punch;
        let m = &self.material;
        let inv_w_dx = 1.0 / self.w_dx;
        let (alpha, beta, h) = (self.settings.alpha, self.settings.beta, self.kernel.h());
        let axi = self.settings.geometry == Geometry::Axisymmetric;
        let ring = self.settings.ring_symmetric();
        let flat_face = self.nose.is_none();
        // delta-SPH's 2 delta h c0 (1/s times m^2/s over h: the flux's scale).
        let diffuse = {
            let rho0 = m.eos.rho0();
            2.0 * self.settings.density_diffusion * h * (m.eos.bulk_modulus() / rho0).sqrt()
        };
        // Each pair once: particle i takes its share and, when j is a real
        // particle (not a ghost), j takes the mirror share; the ghosts' own
        // rates are never needed. The particles are split into CHUNKS fixed
        // contiguous blocks, each summed into its own buffer and the buffers
        // added in order, so the result does not depend on the thread count.
        // `acc` holds the rates of particles `base..`.
        let sums = PairSums {
            pre,
            nb,
            n,
            walls,
            kernel: self.kernel,
            nose: self.nose.as_ref(),
            face_y,
            wall_v,
            alpha,
            beta,
            h,
            inv_w_dx,
            diffuse,
            flat_face,
        };
        let any_walls = walls.iter().any(|&k| k != WallKind::None);
        let pairs = |i: usize, acc: &mut [Rates], base: usize| match (axi, ring, diffuse != 0.0, any_walls) {
            (false, _, false, false) => pair_particle::<false, false, false, false>(&sums, i, acc, base),
            (false, _, false, true) => pair_particle::<false, false, false, true>(&sums, i, acc, base),
            (false, _, true, false) => pair_particle::<false, false, true, false>(&sums, i, acc, base),
            (false, _, true, true) => pair_particle::<false, false, true, true>(&sums, i, acc, base),
            (true, false, false, false) => pair_particle::<true, false, false, false>(&sums, i, acc, base),
            (true, false, false, true) => pair_particle::<true, false, false, true>(&sums, i, acc, base),
            (true, false, true, false) => pair_particle::<true, false, true, false>(&sums, i, acc, base),
            (true, false, true, true) => pair_particle::<true, false, true, true>(&sums, i, acc, base),
            (true, true, false, false) => pair_particle::<true, true, false, false>(&sums, i, acc, base),
            (true, true, false, true) => pair_particle::<true, true, false, true>(&sums, i, acc, base),
            (true, true, true, false) => pair_particle::<true, true, true, false>(&sums, i, acc, base),
            (true, true, true, true) => pair_particle::<true, true, true, true>(&sums, i, acc, base),
        };
        block_sums(n, nb, threads, Rates::default(), pairs, Rates::add)
    }

    /// Particle i's rates `r` from the pair sums, with its own terms added:
    /// the hoop sources in axisymmetry, an absorbing boundary's dashpots and
    /// the fixed velocity components.
    pub(super) fn particle_terms(&self, p: &Particles, pre: &[Pre], i: usize, summed: Rates) -> Rates {
        let m = &self.material;
        let h = self.kernel.h();
        let axi = self.settings.geometry == Geometry::Axisymmetric;
        let ring = self.settings.ring_symmetric();
        let mut r = summed;
        if axi {
            // Hoop sources; particles sit off the axis (r > 0) by construction.
            let rr = p.x[i].max(1e-3 * h);
            let rho = p.rho[i];
            let pr = pre[i].p;
            let (srr, srz) = (p.s[i][0] - pr, p.s[i][2]);
            let stt = -(p.s[i][0] + p.s[i][1]) - pr;
            // Whole at every ring, the innermost included. The hoop rate is
            // the ring's own: a ring of radius r moving out at v_r stretches
            // at v_r/r exactly. The hoop forces (sigma_rr - sigma_tt)/r and
            // sigma_rz/r are that rate's and the shear's partners in the
            // work (with the pair term's r_j/r_i, what the r-weighted
            // divergence needs), so the elastic system's work balances.
            // Blending either by w = r/h within h of the axis (the rate
            // into dv_r/dr, the axial force into a neighbour sum for
            // d sigma_rz/dr, its limit on the axis) would leave a term with
            // no partner in the work: such a blended axial force remakes the
            // particle-scale motion of a held punch's target (30 J of
            // viscous work per 75 us at 0.566 mm, against 3-7 J without),
            // and the held stress creeps (docs/sph.md).
            let hoop = p.vx[i] / rr;
            r.d_out = hoop;
            r.drho -= rho * hoop;
            r.ax += (srr - stt) / (rho * rr);
            // The hoop forces' work leaves the internal energy, so the total
            // is conserved; with the pair term's r_j/r_i this sums to the hoop
            // stress power sigma_tt v_r / (rho r) in the continuum. The
            // ring-symmetric axial row has sigma_rz/r inside its pair sum.
            if ring {
                r.de -= p.vx[i] * (srr - stt) / (rho * rr);
            } else {
                r.ay += srz / (rho * rr);
                r.de -= (p.vx[i] * (srr - stt) + p.vy[i] * srz) / (rho * rr);
            }
        }
        if p.absorb[i] != Absorb::No {
            // Dashpots at the particle's state velocity; c from the
            // reference density (the impedance of the undisturbed solid).
            let rho0 = m.eos.rho0();
            let (cl, cs) = (m.wave_speed(rho0, 0.0), (m.shear_modulus / rho0).sqrt());
            let (cx, cy) = if p.absorb[i] == Absorb::NormalX {
                (cl, cs)
            } else {
                (cs, cl)
            };
            let (ax, ay) = (-cx * p.vx[i] / self.dx, -cy * p.vy[i] / self.dx);
            r.ax += ax;
            r.ay += ay;
            r.absorbed = -(ax * p.vx[i] + ay * p.vy[i]);
        }
        if p.fix_vy[i] {
            r.ay = 0.0;
        }
        if p.fix_vx[i] {
            r.ax = 0.0;
        }
        r
    }

    /// Shaw and Reid's (2009) acceleration correction on the summed rates of
    /// the first `n` particles: each loses kappa times the kernel average of
    /// the viscous acceleration around it,
    ///
    /// ```text
    /// <a_v>_i = sum_j V_j a_v,j W_ij / sum_j V_j W_ij   (j = i included)
    /// ```
    ///
    /// (Shepard-normalised, so a uniform viscous acceleration is removed whole
    /// and a free surface needs no ghosts), less its mass-weighted mean, so the
    /// correction moves no momentum; its power goes back out of the internal
    /// energy (and out of the booked viscous heating), so no energy is made.
    pub(super) fn correct_acceleration(
        &self,
        p: &Particles,
        nb: &Neighbours,
        n: usize,
        pre: &[Pre],
        summed: &mut [Rates],
    ) {
        let kappa = self.settings.acceleration_correction;
        let (alpha, beta, h) = (self.settings.alpha, self.settings.beta, self.kernel.h());
        let ring = self.settings.ring_symmetric();
        let threads = crate::threads::clamp(self.settings.threads);
        // The viscous acceleration of each particle, -sum_j m_j Pi_ij grad W,
        // ghosts included (its pairs once, as in the rates).
        let visc = block_pair_sums::<2>(
            n,
            nb,
            threads,
            |_| [0.0; 2],
            |i, j| {
                let (dx, dy) = (p.x[i] - p.x[j], p.y[i] - p.y[j]);
                let dist = (dx * dx + dy * dy).sqrt();
                if dist == 0.0 {
                    return None;
                }
                let (vx, vy) = (p.vx[i] - p.vx[j], p.vy[i] - p.vy[j]);
                let vdotx = vx * dx + vy * dy;
                if vdotx >= 0.0 {
                    return None;
                }
                let pi = monaghan(alpha, beta, h, vdotx, dist, pre[i].c + pre[j].c, p.rho[i] + p.rho[j]);
                let dw = self.kernel.dw_dr(dist) / dist;
                let (gx, gy) = (dw * dx, dw * dy);
                let (mi, mj) = (pre[i].mu, pre[j].mu);
                // The axial row's weights, as in the rates.
                let (mi_y, mj_y) = if ring {
                    let mean_inv_r = 0.5 * (pre[i].inv_r + pre[j].inv_r);
                    (pre[i].ring * mean_inv_r, pre[j].ring * mean_inv_r)
                } else {
                    (mi, mj)
                };
                Some(([-mj * pi * gx, -mj_y * pi * gy], [mi * pi * gx, mi_y * pi * gy]))
            },
        );
        // [V a_x W, V a_y W, V W] over each particle's real neighbours and itself.
        let w0 = self.kernel.w(0.0);
        let sums = block_pair_sums::<3>(
            n,
            nb,
            threads,
            |i| {
                [
                    pre[i].vol * w0 * visc[i][0],
                    pre[i].vol * w0 * visc[i][1],
                    pre[i].vol * w0,
                ]
            },
            |i, j| {
                if j >= n {
                    return None;
                }
                let (dx, dy) = (p.x[i] - p.x[j], p.y[i] - p.y[j]);
                let w = self.kernel.w((dx * dx + dy * dy).sqrt());
                if w == 0.0 {
                    return None;
                }
                let (vi, vj) = (pre[i].vol * w, pre[j].vol * w);
                Some((
                    [vj * visc[j][0], vj * visc[j][1], vj],
                    [vi * visc[i][0], vi * visc[i][1], vi],
                ))
            },
        );
        let mut correction: Vec<[f64; 2]> = sums
            .iter()
            .map(|s| [kappa * s[0] / s[2], kappa * s[1] / s[2]])
            .collect();
        // Its mass-weighted mean, taken out so the total momentum is untouched.
        let mass: f64 = p.mass[..n].iter().sum();
        let mean = (0..n).fold([0.0; 2], |m, i| {
            [m[0] + p.mass[i] * correction[i][0], m[1] + p.mass[i] * correction[i][1]]
        });
        for (i, c) in correction.iter_mut().enumerate() {
            c[0] -= mean[0] / mass;
            c[1] -= mean[1] / mass;
            // A held velocity component gets no correction (its acceleration is
            // zeroed afterwards anyway), and so no energy is exchanged for it.
            if p.fix_vx[i] {
                c[0] = 0.0;
            }
            if p.fix_vy[i] {
                c[1] = 0.0;
            }
            let r = &mut summed[i];
            r.ax -= c[0];
            r.ay -= c[1];
            let power = p.vx[i] * c[0] + p.vy[i] * c[1];
            r.de += power;
            r.de_visc += power;
        }
    }

    /// What the artificial terms do in this state: the power of the
    /// artificial stress's pair forces on the particles' motion, and the
    /// parts of the force on the punch that the artificial viscosity and the
    /// artificial stress make (the rest is the stress's own push). A
    /// diagnostic, not part of a step: it evaluates the rates three times,
    /// as they are, without the artificial stress and without the viscosity,
    /// and takes the differences. Each term enters the pair force linearly,
    /// so each difference is that term's part exactly.
    pub fn artificial_parts(&mut self) -> ArtificialParts {
        let state = self.evaluation(self.particles.clone());
        let with = self.rates_at(&state);
        let ext = &state.ext;
        let force = Self::punch_force(ext, &with);
        let mut parts = ArtificialParts {
            force,
            ..Default::default()
        };
        let eps = self.settings.artificial_stress;
        if eps != 0.0 {
            self.settings.artificial_stress = 0.0;
            let without = self.rates_at(&state);
            self.settings.artificial_stress = eps;
            parts.stress_power = -with
                .iter()
                .zip(&without)
                .zip(&ext.mass)
                .map(|((a, b), m)| m * (a.de - b.de))
                .sum::<f64>();
            parts.stress_force = force - Self::punch_force(ext, &without);
        }
        let (alpha, beta) = (self.settings.alpha, self.settings.beta);
        if (alpha, beta) != (0.0, 0.0) {
            (self.settings.alpha, self.settings.beta) = (0.0, 0.0);
            let inviscid = self.rates_at(&state);
            (self.settings.alpha, self.settings.beta) = (alpha, beta);
            parts.viscous_force = force - Self::punch_force(ext, &inviscid);
        }
        parts
    }

    /// What a rate evaluation of `particles` (the simulation's own state,
    /// taken or cloned) needs: the state with its ghosts appended, the
    /// neighbour lists of its first n entries, the ghost map, the wall kinds
    /// and the punch (face, velocity). Shared by [`Simulation::step`] and
    /// [`Simulation::artificial_parts`], so the diagnostic sees the step's
    /// own state.
    pub(super) fn evaluation(&self, particles: Particles) -> Evaluation {
        self.evaluation_at(particles, self.punch_state())
    }

    /// As [`Simulation::evaluation`], with the punch's face height and
    /// velocity given (m, m/s): a Verlet step's predicted punch.
    pub(super) fn evaluation_at(&self, particles: Particles, punch: (f64, f64)) -> Evaluation {
        let n = particles.len();
        let map = self.ghost_map(&particles);
        let walls = wall_kinds(n, &map);
        let ext = self.with_ghosts(particles, &map, punch);
        let nb = Neighbours::build_forward(&ext.x, &ext.y, self.kernel.support(), self.settings.threads, n);
        Evaluation {
            n,
            ext,
            nb,
            map,
            walls,
            punch,
        }
    }

    /// The rates of an [`Evaluation`]'s state, with the settings as they are.
    pub(super) fn rates_at(&self, e: &Evaluation) -> Vec<Rates> {
        self.rates(&e.ext, &e.nb, e.n, &e.walls, e.punch)
    }
}
