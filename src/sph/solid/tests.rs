//! Unit tests of the solid: conservation, symmetry, ghosts, contact and
//! the integrators on small particle sets.

use super::*;
use super::{contact::*, ghosts::*, pairs::*, rates::*};
use crate::sph::eos::Eos;
use crate::sph::neighbours::Neighbours;
use crate::sph::nose_surface::NoseSurface;

fn solid() -> Material {
    Material {
        eos: Eos::Linear {
            rho0: 2710.0,
            bulk_modulus: 67.5e9,
        },
        shear_modulus: 25.9e9,
        yield_stress: f64::INFINITY,
        tension_cutoff: f64::INFINITY,
    }
}

fn axisymmetric() -> Settings {
    Settings {
        alpha: 0.0,
        beta: 0.0,
        artificial_stress: 0.0,
        geometry: Geometry::Axisymmetric,
        ..Default::default()
    }
}

/// A target of rings (spacing dx, radius and depth in spacings) with the
/// particles inside a nose whose tip is at z = tip removed, every particle
/// compressed by 1% (a uniform pressure p0, no deviator), and the punch
/// held there: the axial force of the contact ghosts on it, over
/// p0 pi R^2. Uniform pressure pushes any body of revolution by p0 times its
/// projected area, whatever its nose.
fn hydrostatic_force_ratio(nose: Option<&crate::nose::Nose>, dx: f64) -> f64 {
    let (sim, r, p0) = hydrostatic(nose, dx);
    Simulation::punch_force(&sim.particles, &r) / (p0 * std::f64::consts::PI * HYDROSTATIC_RADIUS.powi(2))
}

/// The shank's radius in [`hydrostatic`] (m).
const HYDROSTATIC_RADIUS: f64 = 3.2e-3;

/// The set-up of [`hydrostatic_force_ratio`]: the simulation with its punch,
/// the particles' rates and the uniform pressure p0 (Pa).
fn hydrostatic(nose: Option<&crate::nose::Nose>, dx: f64) -> (Simulation, Vec<Rates>, f64) {
    let radius = HYDROSTATIC_RADIUS;
    let tip = -12e-3;
    let surface = nose.map(|n| NoseSurface::new(n, radius).unwrap());
    let (nr, nz) = ((24e-3 / dx) as usize, (32e-3 / dx) as usize);
    let all = Particles::rings(nr, nz, dx, -(nz as f64 - 0.5) * dx, 2710.0);
    let keep: Vec<usize> = (0..all.len())
        .filter(|&i| match &surface {
            Some(s) => !s.inside(all.x[i], all.y[i] - tip),
            None => !(all.x[i] < radius && all.y[i] > tip),
        })
        .collect();
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let n = keep.len();
    let mut p = Particles::rings(n, 1, dx, 0.0, 2710.0);
    p.x = pick(&all.x);
    p.y = pick(&all.y);
    p.mass = pick(&all.mass);
    p.rho = vec![2710.0 * 1.01; n];
    let mut sim = Simulation::new(p, dx, solid(), axisymmetric()).unwrap();
    sim.nose = surface;
    sim.punch = Some(Punch {
        mass: f64::INFINITY,
        radius,
        face: tip,
        velocity: 0.0,
        deceleration: 0.0,
        force: 0.0,
    });
    let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
    let p0 = solid().eos.pressure(2710.0 * 1.01, 0.0);
    (sim, r, p0)
}

#[test]
fn a_verlet_step_carries_its_end_rates_only_while_the_punch_is_as_it_left_it() {
    // The held punch on the compressed target: a Verlet run evaluates the
    // start once and then once a step; a new drive speed, or a midpoint
    // step in between, makes the next Verlet step evaluate its start
    // again, so no step starts from rates of another punch.
    let (mut sim, _, _) = hydrostatic(None, 2e-3);
    sim.settings.integrator = Integrator::Verlet;
    let dt = 0.5 * sim.stable_step();
    sim.step(dt);
    assert_eq!(sim.evaluations, 2, "the start and the end");
    sim.step(dt);
    sim.step(dt);
    assert_eq!(sim.evaluations, 4, "one a step");
    sim.punch.as_mut().unwrap().velocity = -10.0;
    sim.step(dt);
    assert_eq!(sim.evaluations, 6, "a new drive speed: the start again");
    sim.step(dt);
    assert_eq!(sim.evaluations, 7);
    sim.settings.integrator = Integrator::Midpoint;
    sim.step(dt);
    assert_eq!(sim.evaluations, 9, "the midpoint rule evaluates twice");
    sim.settings.integrator = Integrator::Verlet;
    sim.step(dt);
    assert_eq!(sim.evaluations, 11, "nothing carried over a midpoint step");
    assert!(sim.particles.e.iter().chain(&sim.particles.rho).all(|v| v.is_finite()));
}

#[test]
fn the_artificial_stress_power_is_what_its_forces_do_on_the_motion() {
    // A plane-strain block in tension (where the artificial stress acts)
    // with scattered velocities: the power the diagnostic reports, taken
    // from the internal energy's rate, is the power of the artificial
    // stress's forces on the particles, sum m v . (a_with - a_without),
    // because the pair form conserves energy pair by pair.
    let dx = 1e-3;
    let mut p = Particles::lattice(12, 12, dx, 0.0, 0.0, 2710.0 * 0.99);
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..p.len() {
        p.vx[i] = 10.0 * next();
        p.vy[i] = 10.0 * next();
        p.s[i] = [0.2e9, -0.1e9, 0.05e9];
    }
    let settings = Settings {
        artificial_stress: 0.3,
        threads: 1,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, dx, solid(), settings).unwrap();
    let n = sim.particles.len();
    let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
    let with = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
    sim.settings.artificial_stress = 0.0;
    let without = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
    let p = &sim.particles;
    let motion: f64 = (0..n)
        .map(|i| p.mass[i] * (p.vx[i] * (with[i].ax - without[i].ax) + p.vy[i] * (with[i].ay - without[i].ay)))
        .sum();
    let scale: f64 = (0..n)
        .map(|i| p.mass[i] * (p.vx[i] * with[i].ax).abs() + p.mass[i] * (p.vy[i] * with[i].ay).abs())
        .sum();
    assert_eq!(
        sim.artificial_parts().stress_power,
        0.0,
        "none without an artificial stress"
    );
    sim.settings.artificial_stress = 0.3;
    let got = sim.artificial_parts().stress_power;
    assert!(
        motion.abs() > 1e-6 * scale,
        "the artificial stress acts here: {motion} W of {scale}"
    );
    assert!(
        (got - motion).abs() < 1e-9 * scale,
        "reported {got} W against {motion} W on the motion"
    );
    assert_eq!(sim.settings.artificial_stress, 0.3, "the setting is restored");
}

#[test]
fn the_viscous_part_of_the_punch_force_is_all_that_its_speed_adds() {
    // A flat punch pressed on a target at uniform pressure. In one
    // evaluation the stress's push does not depend on the velocities, so
    // what moving the punch adds to its force is the viscosity's part,
    // and with the linear term alone (beta 0) that part is linear in the
    // speed. At rest it is zero, and in compression the artificial
    // stress has no part.
    let (mut sim, _, _) = hydrostatic(None, 1e-3);
    (sim.settings.alpha, sim.settings.artificial_stress) = (1.0, 0.3);
    let mut at = |speed: f64| {
        if let Some(p) = &mut sim.punch {
            p.velocity = -speed;
        }
        sim.artificial_parts()
    };
    let parts = at(0.0);
    let rest = parts.force;
    assert!(rest > 0.0, "the target pushes the punch up: {rest} N");
    assert_eq!(parts.viscous_force, 0.0, "no viscosity at rest");
    assert_eq!(parts.stress_force, 0.0, "no artificial stress in compression");
    let slow = at(10.0);
    let one = slow.force;
    let fast = at(20.0);
    assert!(
        slow.viscous_force > 1e-3 * rest,
        "the viscosity resists the approach: {} N against {rest} N",
        slow.viscous_force
    );
    assert!(
        ((one - rest) - slow.viscous_force).abs() < 1e-9 * rest,
        "the speed adds {} N, the viscous part is {} N",
        one - rest,
        slow.viscous_force
    );
    assert!(
        (fast.viscous_force - 2.0 * slow.viscous_force).abs() < 1e-9 * slow.viscous_force,
        "linear in the speed: {} N at 20 m/s against {} N at 10 m/s",
        fast.viscous_force,
        slow.viscous_force
    );
    assert_eq!(
        (sim.settings.alpha, sim.settings.beta),
        (1.0, 0.0),
        "the settings are restored"
    );
}

#[test]
fn a_uniform_pressure_holds_the_crater_wall_against_a_flat_shank() {
    // The crater wall beside a flat punch's shank, at uniform pressure p0,
    // is at rest: the side's mirror ghosts balance the pressure that would
    // otherwise push the wall's first layers into the shank.
    let dx = 0.4e-3;
    let (sim, r, p0) = hydrostatic(None, dx);
    let (face, reach) = (sim.punch.unwrap().face, sim.kernel.support());
    // The pressure gradient across one spacing: the scale of the push.
    let scale = p0 / (2710.0 * dx);
    let mut checked = 0;
    for (i, ri) in r.iter().enumerate() {
        let (x, y) = (sim.particles.x[i], sim.particles.y[i]);
        if x > HYDROSTATIC_RADIUS && x < HYDROSTATIC_RADIUS + 2.0 * dx && y > face + reach && y < -reach {
            // Without the side's ghosts: -0.87 of the scale on the first
            // layer, -0.11 on the second (checked).
            assert!(
                ri.ax.abs() < 1e-9 * scale && ri.ay.abs() < 1e-9 * scale,
                "crater wall at r {x} m, z {y} m: a = ({}, {}) m/s^2, against {scale}",
                ri.ax,
                ri.ay
            );
            checked += 1;
        }
    }
    assert!(checked > 40, "{checked} wall particles checked");
}

#[test]
fn a_mirrored_deviator_keeps_its_invariants_and_mirrors_back() {
    let s = [3e8, -1e8, 2e8];
    assert_eq!(mirror_stress(s, [0.0, 1.0]), [3e8, -1e8, -2e8]);
    assert_eq!(mirror_stress(s, [1.0, 0.0]), [3e8, -1e8, -2e8]);
    for angle in [0.1f64, 0.7, 1.2, 2.9] {
        let n = [angle.cos(), angle.sin()];
        let m = mirror_stress(s, n);
        // Trace and determinant of the in-plane block are invariant.
        assert!((m[0] + m[1] - (s[0] + s[1])).abs() < 1e-6);
        let det = |t: [f64; 3]| t[0] * t[1] - t[2] * t[2];
        assert!((det(m) - det(s)).abs() < 1e-7 * det(s).abs().max(1e16));
        let back = mirror_stress(m, n);
        for k in 0..3 {
            assert!((back[k] - s[k]).abs() < 1e-6, "{angle}: {back:?}");
        }
    }
    // Across the diagonal (n at 45 degrees) the normal stresses swap.
    let d = std::f64::consts::FRAC_1_SQRT_2;
    let m = mirror_stress(s, [d, -d]);
    assert!((m[0] - s[1]).abs() < 1e-6 && (m[1] - s[0]).abs() < 1e-6 && (m[2] - s[2]).abs() < 1e-6);
}

#[test]
fn uniform_pressure_pushes_every_nose_by_its_projected_area() {
    // The mirror ghosts' force on a nose converges to p0 pi R^2 as the
    // spacing falls (the error is the particles' uneven distance from a
    // surface the lattice does not follow). Measured, F/(p0 pi R^2), with
    // the curved images' push along the nose's normal only:
    //   spacing  flat   hemisphere  cone 30 deg  ogive CRH 3
    //   0.8 mm   1.024  1.216       1.361        1.638
    //   0.4 mm   0.999  0.787       1.151        1.143
    //   0.2 mm   0.993  0.899       1.011        0.984
    // so curved-nose runs need 0.2 mm (R/16) for a contact force within 10%
    // (docs/sph.md). The flat face follows the lattice; its shank's side
    // ghosts fill the shank above the face's images, so each place in the
    // projectile is filled once.
    use crate::nose::{Cone, Hemisphere, Nose, Ogive};
    let noses = [
        None,
        Some(Nose::Hemisphere(Hemisphere)),
        Some(Nose::Cone(Cone::new(30f64.to_radians()).unwrap())),
        Some(Nose::Ogive(Ogive::new(3.0).unwrap())),
    ];
    for (dx, tol) in [(0.4e-3, 0.25), (0.2e-3, 0.11)] {
        for nose in &noses {
            let ratio = hydrostatic_force_ratio(nose.as_ref(), dx);
            let name = nose.as_ref().map_or("flat face".to_string(), |n| n.describe());
            let tol = if nose.is_none() { 0.01 } else { tol };
            assert!((ratio - 1.0).abs() < tol, "{name} at {dx} m: F / (p0 pi R^2) = {ratio}");
        }
    }
}

#[test]
fn axisymmetric_operators_give_the_hoop_terms_up_to_the_axis() {
    // Uniform radial expansion v_r = a r: div v = 2a (a from dv_r/dr, a from
    // the hoop rate v_r/r), at every ring, the innermost included (mirror
    // ghosts complete its kernel).
    let dx = 1e-3;
    let rates_of = |set: &dyn Fn(&mut Particles, usize)| ring_block_rates(axisymmetric(), set);
    let a = 1e3;
    let (_, r) = rates_of(&|p, i| p.vx[i] = a * p.x[i]);
    for ring in 0..15 {
        let c = 10 * 20 + ring;
        // v_r/r exactly, the innermost ring too.
        assert!(
            (r[c].d_out / a - 1.0).abs() < 1e-12,
            "hoop rate at ring {ring}: {}",
            r[c].d_out
        );
        assert!(
            (r[c].grad_v[0][0] / a - 1.0).abs() < 0.03,
            "dv_r/dr at ring {ring}: {}",
            r[c].grad_v[0][0]
        );
        assert!(
            (r[c].drho / (-2.0 * 2710.0 * a) - 1.0).abs() < 0.02,
            "drho at ring {ring}: {}",
            r[c].drho
        );
        assert!(r[c].ax.abs() < 1e-9 && r[c].ay.abs() < 1e-9);
    }
    // v_r = k r^3: the hoop rate is each ring's own v_r/r = k r^2, the
    // innermost ring's too, where dv_r/dr = 3 k r^2 is three times it
    // (a blend into dv_r/dr within h of the axis would give ring 0 2.2
    // times its rate).
    let k = 1e9;
    let (sim, r) = rates_of(&|p, i| p.vx[i] = k * p.x[i].powi(3));
    for ring in 0..15 {
        let c = 10 * 20 + ring;
        let want = k * sim.particles.x[c].powi(2);
        assert!(
            (r[c].d_out / want - 1.0).abs() < 1e-12,
            "hoop rate at ring {ring}: {} vs {want}",
            r[c].d_out
        );
    }
    // A uniform deviator S_rr = s, S_zz = 0 (so S_tt = -s): the divergence in
    // cylindrical coordinates is (sigma_rr - sigma_tt)/r = 2 s / r, at every
    // ring (the axis mirrors complete the inner rings' kernels, so the
    // uniform field's pair sum vanishes there too).
    let s = 1e8;
    let (sim, r) = rates_of(&|p, i| p.s[i] = [s, 0.0, 0.0]);
    assert_uniform_radial_push(&sim, &r, s);
    // A shear S_rz = k r, odd in r as symmetry demands: the axial divergence
    // d S_rz/dr + S_rz/r = 2 k at every ring, the innermost included (the
    // axial hoop force must not fade there: it is half of the shear's push).
    let k = 1e11;
    let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, 0.0, k * p.x[i]]);
    let want = 2.0 * k / 2710.0;
    for ring in 0..15 {
        let c = 10 * 20 + ring;
        assert!(
            (r[c].ay / want - 1.0).abs() < 0.01,
            "a_z at ring {ring}: {} vs {want}",
            r[c].ay
        );
        assert!(r[c].ax.abs() < 1e-6 * want, "a_r at ring {ring}: {}", r[c].ax);
    }
    assert!(Simulation::new(
        Particles::lattice(3, 3, dx, 0.0, 0.0, 2710.0),
        dx,
        solid(),
        axisymmetric()
    )
    .is_err());
}

/// 20 rings by 21 layers at rest (1 mm apart), `set` on each particle, and
/// their rates with the solver's own axis ghosts and lists (each pair once,
/// from its lower index).
fn ring_block_rates(settings: Settings, set: &dyn Fn(&mut Particles, usize)) -> (Simulation, Vec<Rates>) {
    let dx = 1e-3;
    let mut p = Particles::rings(20, 21, dx, 0.0, 2710.0);
    for i in 0..p.len() {
        set(&mut p, i);
    }
    let sim = Simulation::new(p, dx, solid(), settings).unwrap();
    let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
    (sim, r)
}

/// The uniform deviator S_rr = s (S_zz = 0, so S_tt = -s) of a 20-ring,
/// 21-layer block pushes the middle layer's first 15 rings out by
/// (sigma_rr - sigma_tt)/(rho r) = 2s/(rho r) within 1%, and not along the
/// axis: the axis mirrors complete the inner rings' kernels, so the
/// uniform field's pair sum vanishes there too.
fn assert_uniform_radial_push(sim: &Simulation, r: &[Rates], s: f64) {
    for ring in 0..15 {
        let c = 10 * 20 + ring;
        let want = 2.0 * s / (2710.0 * sim.particles.x[c]);
        assert!(
            (r[c].ax / want - 1.0).abs() < 0.01,
            "a_r at ring {ring}: {} vs {want}",
            r[c].ax
        );
        assert!(r[c].ay.abs() < 1e-6 * want, "a_z at ring {ring}: {}", r[c].ay);
    }
}

/// 12 rings by 14 layers in a disordered state: positions jittered by up
/// to 0.15 dx, velocities up to 60 m/s, deviators up to 0.3 GPa, densities
/// up to 2% off, from a fixed hash (the same state every run), with the
/// viscosity and the artificial stress on; the axis ghosts complete it.
fn disordered_rings(axial_form: AxialForm, boost: f64) -> (Simulation, Vec<Rates>) {
    let dx = 1e-3;
    let mut p = Particles::rings(12, 14, dx, 0.0, 2710.0);
    // A reproducible value in [-1, 1) for particle i and channel k.
    let u = |i: usize, k: u64| {
        let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z ^= z >> 31;
        z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 29;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    for i in 0..p.len() {
        p.x[i] += 0.15 * dx * u(i, 1);
        p.y[i] += 0.15 * dx * u(i, 2);
        p.vx[i] = 60.0 * u(i, 3);
        p.vy[i] = 60.0 * u(i, 4) + boost;
        p.rho[i] *= 1.0 + 0.02 * u(i, 5);
        p.s[i] = [3e8 * u(i, 6), 3e8 * u(i, 7), 3e8 * u(i, 8)];
    }
    let settings = Settings {
        alpha: 1.0,
        beta: 2.0,
        artificial_stress: 0.3,
        axial_form,
        ..axisymmetric()
    };
    let sim = Simulation::new(p, dx, solid(), settings).unwrap();
    let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
    (sim, r)
}

#[test]
fn the_ring_symmetric_axial_row_conserves_axial_momentum_in_any_frame() {
    // docs/sph.md, Options that are not the default: the default
    // row's pair forces M_i m_j and M_j m_i differ, so a disordered state's
    // pair sums move axial momentum, and its energy partner (weighted by
    // r_j/r_i) changes with an axial boost. The ring-symmetric row does
    // neither, and both conserve the total energy exactly.
    for form in [AxialForm::HoopSource, AxialForm::RingSymmetric] {
        let (sim, r) = disordered_rings(form, 0.0);
        let p = &sim.particles;
        let (mut pz, mut scale, mut power, mut power_scale) = (0.0, 0.0, 0.0, 0.0);
        for (i, ri) in r.iter().enumerate().take(p.len()) {
            pz += p.mass[i] * ri.ay;
            scale += (p.mass[i] * ri.ay).abs();
            let kinetic = p.mass[i] * (p.vx[i] * ri.ax + p.vy[i] * ri.ay);
            power += kinetic + p.mass[i] * ri.de;
            power_scale += kinetic.abs();
        }
        assert!(scale > 0.0 && power_scale > 0.0);
        assert!(
            power.abs() < 1e-11 * power_scale,
            "{form:?}: total power {power:e} W of {power_scale:e}"
        );
        if form == AxialForm::RingSymmetric {
            assert!(pz.abs() < 1e-12 * scale, "{form:?}: sum M a_z = {pz:e} N of {scale:e}");
        } else {
            assert!(pz.abs() > 1e-4 * scale, "{form:?}: sum M a_z = {pz:e} N of {scale:e}");
        }
        // Every particle's energy rate under a 2 km/s axial boost.
        let (_, boosted) = disordered_rings(form, 2000.0);
        let worst = (0..p.len())
            .map(|i| (boosted[i].de - r[i].de).abs() / r[i].de.abs().max(1.0))
            .fold(0.0, f64::max);
        if form == AxialForm::RingSymmetric {
            assert!(
                worst < 1e-9,
                "{form:?}: de changed by {worst:e} of itself under the boost"
            );
        } else {
            assert!(worst > 1e-2, "{form:?}: de changed by only {worst:e} under the boost");
        }
        // The forces themselves do not see the boost in either form.
        for i in 0..p.len() {
            assert!((boosted[i].ay - r[i].ay).abs() <= 1e-9 * r[i].ay.abs().max(1.0));
        }
    }
}

#[test]
fn the_booked_viscous_heating_is_the_viscous_forces_power_in_both_axial_forms() {
    // The viscous heating a run reports (Energies::viscous) is the rate
    // sum M_i de_visc_i; it must equal the power the viscous forces take
    // from the motion, -sum M_i v_i . a_visc_i, with a_visc the rates'
    // change when the viscosity is switched off. The ring form's first
    // booking left the ring weights out of the interior pairs and
    // reported 22 MJ of viscous heating in an 11 kJ shot.
    for form in [AxialForm::HoopSource, AxialForm::RingSymmetric] {
        for boost in [0.0, 2000.0] {
            let (sim, r) = disordered_rings(form, boost);
            let inviscid = Settings {
                alpha: 0.0,
                beta: 0.0,
                ..sim.settings
            };
            let dry = Simulation::new(sim.particles.clone(), 1e-3, solid(), inviscid).unwrap();
            let r0 = dry.rates_at(&dry.evaluation(dry.particles.clone()));
            let p = &sim.particles;
            let (mut booked, mut power, mut scale) = (0.0, 0.0, 0.0);
            for i in 0..p.len() {
                booked += p.mass[i] * r[i].de_visc;
                let w = p.mass[i] * (p.vx[i] * (r[i].ax - r0[i].ax) + p.vy[i] * (r[i].ay - r0[i].ay));
                power -= w;
                scale += w.abs();
                assert_eq!(r0[i].de_visc, 0.0);
            }
            assert!(booked > 0.0, "{form:?}, boost {boost}: booked {booked:e} W");
            assert!(
                (booked - power).abs() < 1e-9 * scale,
                "{form:?}, boost {boost}: booked {booked:e} W against the viscous power {power:e} W (scale {scale:e})"
            );
        }
    }
}

#[test]
fn the_ring_symmetric_axial_row_reproduces_linear_stresses_but_ring_0s_shear() {
    let settings = Settings {
        axial_form: AxialForm::RingSymmetric,
        ..axisymmetric()
    };
    let rates_of = |set: &dyn Fn(&mut Particles, usize)| ring_block_rates(settings, set);
    // S_zz = k z (S_rr = 0, so S_tt = -k z): a_z = k/rho at every ring, the
    // innermost too, and no radial push from it.
    let k = 1e11;
    let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, k * p.y[i], 0.0]);
    for ring in 0..15 {
        let c = 10 * 20 + ring;
        let ratio = r[c].ay / (k / 2710.0);
        assert!((ratio - 1.0).abs() < 0.015, "a_z at ring {ring}: {ratio} of k/rho");
    }
    // S_rz = k r: the divergence 2k/rho, met within 1.5% from the third ring
    // out, 2% short at the second and 27% short at the innermost, where
    // sum_j V_j r_j dW/dr falls short of r_i: the documented limit of this
    // form (the default's hoop source is within 1% there).
    let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, 0.0, k * p.x[i]]);
    let want = 2.0 * k / 2710.0;
    let ratio = |ring: usize| r[10 * 20 + ring].ay / want;
    assert!(
        (0.70..0.76).contains(&ratio(0)),
        "a_z at ring 0: {} of 2k/rho",
        ratio(0)
    );
    assert!((ratio(1) - 1.0).abs() < 0.03, "a_z at ring 1: {} of 2k/rho", ratio(1));
    for ring in 2..15 {
        assert!(
            (ratio(ring) - 1.0).abs() < 0.015,
            "a_z at ring {ring}: {} of 2k/rho",
            ratio(ring)
        );
    }
    // The radial row is the default's: a uniform S_rr = s pushes out by
    // 2s/(rho r) and not along the axis.
    let s = 1e8;
    let (sim, r) = rates_of(&|p, i| p.s[i] = [s, 0.0, 0.0]);
    assert_uniform_radial_push(&sim, &r, s);
}

#[test]
fn the_artificial_stress_equals_the_rotation_to_principal_axes() {
    // Against the textbook form: rotate by theta = atan2(2 sxy, sxx - syy)/2,
    // act on the tensile principal stresses, rotate back.
    let textbook = |eps: f64, sg: [f64; 3], rho: f64| {
        let (sxx, syy, sxy) = (sg[0], sg[1], sg[2]);
        let (sn, cs) = (0.5 * (2.0 * sxy).atan2(sxx - syy)).sin_cos();
        let s1 = cs * cs * sxx + 2.0 * cs * sn * sxy + sn * sn * syy;
        let s2 = sn * sn * sxx - 2.0 * cs * sn * sxy + cs * cs * syy;
        let r1 = if s1 > 0.0 { -eps * s1 / (rho * rho) } else { 0.0 };
        let r2 = if s2 > 0.0 { -eps * s2 / (rho * rho) } else { 0.0 };
        [
            cs * cs * r1 + sn * sn * r2,
            sn * sn * r1 + cs * cs * r2,
            cs * sn * (r1 - r2),
        ]
    };
    let values = [-3e9, -1e8, -1.0, 0.0, 2.5e7, 4e8, 1e9];
    for &a in &values {
        for &b in &values {
            for &c in &values {
                let sg = [a, b, c];
                let got = artificial_stress(0.3, sg, 2710.0);
                let want = textbook(0.3, sg, 2710.0);
                // Both round the principal stresses to an ulp of the
                // largest component, which sets the scale of the error.
                let scale = 0.3 * sg.iter().fold(0.0_f64, |m, v| m.max(v.abs())) / (2710.0 * 2710.0);
                for k in 0..3 {
                    assert!((got[k] - want[k]).abs() <= 1e-14 * scale, "{sg:?}: {got:?} vs {want:?}");
                }
            }
        }
    }
    assert_eq!(artificial_stress(0.0, [1e9, 1e9, 1e9], 2710.0), [0.0; 3]);
}

#[test]
fn density_diffusion_is_the_laplacian_of_the_density_and_conserves_it() {
    // A lattice at rest with a quadratic density rho0 (1 + a |x - x_c|^2):
    // its Laplacian is 4 a rho0 everywhere, so delta-SPH's rate at an
    // interior particle is delta h c0 4 a rho0 (Brookshaw's SPH Laplacian,
    // second order on a lattice), and sum_i V_i drho_i is 0 (each pair's
    // flux is antisymmetric). Uniform density feels nothing.
    let (dx, rho0, a, delta) = (1e-3, 2710.0, 100.0, 0.1);
    let c = 10 * 21 + 10;
    let rates_for = |quadratic: bool, delta: f64| {
        let mut p = Particles::lattice(21, 21, dx, 0.0, 0.0, rho0);
        let (xc, yc) = (p.x[c], p.y[c]);
        if quadratic {
            for i in 0..p.len() {
                p.rho[i] = rho0 * (1.0 + a * ((p.x[i] - xc).powi(2) + (p.y[i] - yc).powi(2)));
            }
        }
        let settings = Settings {
            density_diffusion: delta,
            ..Default::default()
        };
        let sim = Simulation::new(p, dx, solid(), settings).unwrap();
        let n = sim.particles.len();
        let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
        let r = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
        let p = &sim.particles;
        let net: f64 = (0..p.len()).map(|i| p.mass[i] / p.rho[i] * r[i].drho).sum();
        let scale: f64 = (0..p.len()).map(|i| (p.mass[i] / p.rho[i] * r[i].drho).abs()).sum();
        (r[c].drho, net, scale, sim.h())
    };
    let c0 = (67.5e9_f64 / rho0).sqrt();
    let (got, net, scale, h) = rates_for(true, delta);
    let want = delta * h * c0 * 4.0 * a * rho0;
    assert!((got / want - 1.0).abs() < 0.02, "drho {got} against {want}");
    assert!(net.abs() < 1e-12 * scale, "net {net} of {scale}");
    assert_eq!(rates_for(true, 0.0).0, 0.0);
    assert_eq!(rates_for(false, delta).0, 0.0);
    // Validated: a fraction in [0, 1].
    for bad in [-0.1, 1.5, f64::NAN] {
        let s = Settings {
            density_diffusion: bad,
            ..Default::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("density diffusion"));
    }
}

#[test]
fn the_discrete_operators_reproduce_linear_fields() {
    // Interior particle of a lattice: a linear velocity gives its gradient,
    // and a linear stress gives its divergence over the density.
    let dx = 1e-3;
    let mut p = Particles::lattice(21, 21, dx, 0.0, 0.0, 2710.0);
    let (a, b) = (1e3, 1e12);
    for i in 0..p.len() {
        p.vx[i] = a * p.x[i];
        p.s[i] = [b * p.x[i], 0.0, 0.0];
    }
    let sim = Simulation::new(
        p,
        dx,
        solid(),
        Settings {
            alpha: 0.0,
            beta: 0.0,
            artificial_stress: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    let n = sim.particles.len();
    let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
    let r = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
    let c = 10 * 21 + 10;
    let g = r[c].grad_v;
    assert!(
        (g[0][0] / a - 1.0).abs() < 0.02 && g[1][1].abs() < 1e-9 * a && g[0][1].abs() < 1e-9 * a,
        "{g:?}"
    );
    assert!((r[c].drho / (-2710.0 * a) - 1.0).abs() < 0.02, "drho {}", r[c].drho);
    assert!(
        (r[c].ax / (b / 2710.0) - 1.0).abs() < 0.02,
        "ax {} vs {}",
        r[c].ax,
        b / 2710.0
    );
}
