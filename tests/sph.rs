//! SPH solid: an elastic wave travels at the longitudinal speed, and the
//! energy balance closes.

use penfit::sph::eos::Eos;
use penfit::sph::solid::{AxialForm, Integrator, Material, Particles, Settings, Simulation};

// Aluminium-1 of Shaw (2012) Table 1: rho 2710 kg/m^3, E 68.9 GPa, nu 0.33.
const RHO: f64 = 2710.0;
const E: f64 = 68.9e9;
const NU: f64 = 0.33;

fn elastic() -> Material {
    Material {
        eos: Eos::Linear {
            rho0: RHO,
            bulk_modulus: E / (3.0 * (1.0 - 2.0 * NU)),
        },
        shear_modulus: E / (2.0 * (1.0 + NU)),
        yield_stress: f64::INFINITY,
        tension_cutoff: f64::INFINITY,
    }
}

/// A 300 x 12 strip (dx = 1 mm), periodic across, in uniaxial strain (v_y held at 0) with a
/// Gaussian velocity pulse in its middle: it splits into two waves of half the
/// amplitude that travel at c_L = sqrt((K + 4G/3)/rho).
fn strip() -> (Simulation, f64) {
    let dx = 1e-3;
    let (nx, ny) = (300, 12);
    let mut p = Particles::lattice(nx, ny, dx, 0.0, 0.0, RHO);
    let (xc, w) = (0.15, 8e-3);
    for i in 0..p.len() {
        p.vx[i] = (-((p.x[i] - xc) / w).powi(2)).exp();
        p.fix_vy[i] = true;
    }
    let settings = Settings {
        alpha: 0.2,
        beta: 0.4,
        artificial_stress: 0.0,
        // Periodic across the strip: a plane wave with no free edges to slow it.
        periodic_y: Some((-0.5 * dx, ny as f64 * dx)),
        ..Default::default()
    };
    (Simulation::new(p, dx, elastic(), settings).unwrap(), dx)
}

/// The right-going peak's position on the middle row (parabolic interpolation).
fn peak(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let row: Vec<usize> = (0..p.len())
        .filter(|&i| (p.y[i] - 6e-3).abs() < 1e-4 && p.x[i] > 0.151)
        .collect();
    let k = (1..row.len() - 1)
        .max_by(|&a, &b| p.vx[row[a]].total_cmp(&p.vx[row[b]]))
        .unwrap();
    let (a, b, c) = (p.vx[row[k - 1]], p.vx[row[k]], p.vx[row[k + 1]]);
    let dx = p.x[row[k + 1]] - p.x[row[k]];
    p.x[row[k]] + 0.5 * dx * (a - c) / (a - 2.0 * b + c)
}

#[test]
fn an_elastic_wave_travels_at_the_longitudinal_speed_within_2_percent() {
    let (mut sim, _) = strip();
    let c = elastic().wave_speed(RHO, 0.0);
    sim.run_until(4e-6);
    let x1 = peak(&sim);
    sim.run_until(12e-6);
    let x2 = peak(&sim);
    let speed = (x2 - x1) / 8e-6;
    eprintln!("wave speed {speed:.1} m/s, c_L {c:.1} m/s");
    assert!(
        (speed / c - 1.0).abs() < 0.02,
        "wave speed {speed:.0} m/s against c_L = {c:.0} m/s"
    );
}

#[test]
fn both_integrators_carry_the_wave_at_second_order_and_verlet_evaluates_once_a_step() {
    // The strip without viscosity, stepped at fixed steps dt, dt/2 and dt/4
    // (dt the stable step at CFL 0.3) to 6 us: the difference between
    // successive solutions (the velocities, root mean square) falls by 2^p,
    // p the observed order, 2 for both. Measured: midpoint 2.00 (differences
    // 6.40e-4 and 1.60e-4 m/s), Verlet 2.02 (1.62e-3 and 4.00e-4: the same
    // order, a constant 2.5 times larger). The Verlet step evaluates the rates
    // once (and once to start), the midpoint twice; both keep the wave within
    // 2% of c_L and kinetic plus internal energy within 1e-3 of the pulse's
    // (measured at dt: +4.8e-4 midpoint, +6.8e-4 Verlet, falling as dt^2.3;
    // docs/sph.md, The model). Both end at exactly 6 us: whole steps of
    // a common dt, or the end time's offset would masquerade as error.
    let c = elastic().wave_speed(RHO, 0.0);
    for integrator in [Integrator::Midpoint, Integrator::Verlet] {
        let run = |parts: usize| {
            let (sim, dx) = strip();
            let settings = Settings {
                alpha: 0.0,
                beta: 0.0,
                integrator,
                ..sim.settings
            };
            let mut sim = Simulation::new(sim.particles, dx, elastic(), settings).unwrap();
            let e0 = sim.energies();
            // Whole steps to exactly 6 us, the first run's at most the stable step.
            let steps = (6e-6 / sim.stable_step()).ceil() as usize * parts;
            let dt = 6e-6 / steps as f64;
            for _ in 0..steps {
                sim.step(dt);
            }
            let e1 = sim.energies();
            let drift = (e1.kinetic + e1.internal) / (e0.kinetic + e0.internal) - 1.0;
            eprintln!("{integrator:?}, dt/{parts}: energy drift {drift:+.2e}");
            assert!(drift.abs() < 1e-3, "{integrator:?}, dt/{parts}: energy drift {drift:e}");
            let evaluations = match integrator {
                Integrator::Midpoint => 2 * steps,
                Integrator::Verlet => steps + 1,
            };
            assert_eq!(sim.evaluations, evaluations, "{integrator:?}, dt/{parts}");
            (sim.particles.vx.clone(), peak(&sim))
        };
        let ((u1, _), (u2, x2), (u4, _)) = (run(1), run(2), run(4));
        let rms =
            |a: &[f64], b: &[f64]| (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        let (d12, d24) = (rms(&u1, &u2), rms(&u2, &u4));
        let order = (d12 / d24).log2();
        eprintln!("{integrator:?}: differences {d12:.3e}, {d24:.3e}, observed order {order:.2}");
        assert!((1.8..2.3).contains(&order), "{integrator:?}: observed order {order:.2}");
        // The peak started at 0.15 m: 6 us at c_L.
        let speed = (x2 - 0.15) / 6e-6;
        assert!(
            (speed / c - 1.0).abs() < 0.02,
            "{integrator:?}: wave speed {speed:.0} m/s against c_L = {c:.0} m/s"
        );
    }
}

#[test]
fn the_energy_balance_closes_and_viscous_heating_is_booked() {
    let (mut sim, _) = strip();
    let start = sim.energies();
    sim.run_until(10e-6);
    let end = sim.energies();
    let total = |e: &penfit::sph::solid::Energies| e.kinetic + e.internal;
    let drift = (total(&end) - total(&start)).abs() / total(&start);
    assert!(drift < 1e-3, "kinetic + internal drifts by {drift:e}");
    // The pulse turns partly into strain energy (internal), and viscosity heats.
    assert!(end.internal > 0.1 * start.kinetic);
    assert!(
        end.viscous >= 0.0 && end.viscous < 0.05 * start.kinetic,
        "viscous {:e}",
        end.viscous
    );
}

#[test]
fn the_acceleration_correction_returns_the_smooth_viscous_loss_and_conserves() {
    // The strip with the penetration runs' viscosity (alpha 1, beta 2), with
    // and without Shaw and Reid's correction: the smooth pulse is what the
    // correction spares, so far less is dissipated, while kinetic + internal
    // energy and the momentum along the strip stay conserved.
    let run = |kappa: f64| {
        let (sim, dx) = strip();
        let settings = Settings {
            alpha: 1.0,
            beta: 2.0,
            acceleration_correction: kappa,
            ..sim.settings
        };
        let mut sim = Simulation::new(sim.particles, dx, elastic(), settings).unwrap();
        let momentum = |s: &Simulation| {
            let p = &s.particles;
            (0..p.len()).map(|i| p.mass[i] * p.vx[i]).sum::<f64>()
        };
        let (e0, p0) = (sim.energies(), momentum(&sim));
        sim.run_until(10e-6);
        let (e1, p1) = (sim.energies(), momentum(&sim));
        let total = |e: &penfit::sph::solid::Energies| e.kinetic + e.internal;
        let drift = (total(&e1) - total(&e0)).abs() / total(&e0);
        assert!(drift < 1e-3, "kappa {kappa}: kinetic + internal drifts by {drift:e}");
        assert!((p1 / p0 - 1.0).abs() < 1e-9, "kappa {kappa}: momentum {p0:e} -> {p1:e}");
        e1.viscous / e0.kinetic
    };
    let (plain, corrected) = (run(0.0), run(1.0));
    eprintln!("viscous loss: {plain:.4} of the pulse's energy plain, {corrected:.4} corrected");
    assert!(plain > 0.01, "the plain viscosity must dissipate measurably: {plain}");
    assert!(
        corrected >= 0.0 && corrected < 0.5 * plain,
        "corrected loss {corrected} against plain {plain}"
    );
    let bad = Settings {
        acceleration_correction: 1.5,
        ..Settings::default()
    };
    let err = bad.validate().unwrap_err().to_string();
    assert!(
        err.contains("acceleration correction") && err.contains("[0, 1]"),
        "{err}"
    );
}

#[test]
fn bad_inputs_are_refused_with_the_parameter_named() {
    let p = Particles::lattice(3, 3, 1e-3, 0.0, 0.0, RHO);
    let mut m = elastic();
    m.shear_modulus = -1.0;
    let err = Simulation::new(p.clone(), 1e-3, m, Settings::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("shear modulus"), "{err}");
    let err = Simulation::new(p, 0.0, elastic(), Settings::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("smoothing length"), "{err}");
    for cutoff in [0.0, -1e9, f64::NAN] {
        let mut m = elastic();
        m.tension_cutoff = cutoff;
        let err = Simulation::new(
            Particles::lattice(3, 3, 1e-3, 0.0, 0.0, RHO),
            1e-3,
            m,
            Settings::default(),
        )
        .err()
        .unwrap()
        .to_string();
        assert!(err.contains("tension cutoff"), "{cutoff}: {err}");
    }
}

#[test]
fn the_tension_cutoff_floors_the_pressure_and_only_in_tension() {
    // Mie-Gruneisen's expansion branch grows without bound as the density
    // falls (eta = 1 - rho0/rho -> -infinity): at 13% of the density, as an
    // axis particle torn under a flat face at 2.5 km/s, it gives -4.2 TPa.
    let mut m = penfit::sph::penetration::aluminium(0.4e9);
    let torn = m.eos.pressure(342.0, 0.0);
    assert!(torn < -4.0e12, "{torn:e}");
    assert_eq!(m.pressure(342.0, 0.0), torn, "no cutoff by default");
    m.tension_cutoff = 1.5e9;
    assert_eq!(m.pressure(342.0, 0.0), -1.5e9);
    // Mild tension and any compression are the equation of state's own.
    for (rho, e) in [(2700.0, 0.0), (2710.0, 1e5), (3500.0, 1e6), (2000.0, 5e6)] {
        let p = m.eos.pressure(rho, e);
        if p >= -1.5e9 {
            assert_eq!(m.pressure(rho, e), p, "rho {rho}, e {e}");
        } else {
            assert_eq!(m.pressure(rho, e), -1.5e9, "rho {rho}, e {e}");
        }
    }
    assert!(m.eos.pressure(2700.0, 0.0) < 0.0 && m.eos.pressure(2700.0, 0.0) > -1.5e9);
}

mod common;

/// The 3.6 g, 6.4 mm projectile with this nose at v0 (m/s) into aluminium-1
/// at 0.8 mm spacing, a 20 x 40 mm target with absorbing walls.
fn coarse_al1(nose: penfit::nose::Nose, speed: f64) -> penfit::sph::penetration::Penetration {
    penfit::sph::penetration::Penetration {
        material: penfit::sph::penetration::aluminium(0.4e9),
        mass: 3.6e-3,
        diameter: 6.4e-3,
        nose,
        speed,
        spacing: 0.8e-3,
        target_radius: 0.02,
        target_depth: 0.04,
        max_time: 200e-6,
        cfl: 0.3,
        viscosity: (1.0, 2.0),
        acceleration_correction: 0.0,
        artificial_stress: penfit::sph::penetration::DEFAULT_ARTIFICIAL_STRESS,
        density_diffusion: 0.0,
        axial_form: AxialForm::HoopSource,
        integrator: Integrator::Midpoint,
        absorbing: true,
    }
}

#[test]
fn a_slow_penetration_conserves_energy_and_a_bad_scene_is_refused() {
    // 300 m/s into aluminium-1 at 0.8 mm: projectile, target kinetic and
    // internal energy together stay within 1% of the impact energy (measured
    // 0.07% since the face ghosts' pair work is taken relative to the
    // projectile; 0.5% before), and the projectile stops.
    use penfit::sph::penetration::Penetration;
    let scene = coarse_al1(penfit::nose::Nose::Flat(penfit::nose::Flat), 300.0);
    let out = scene.run(2, &|_, _| {}).unwrap();
    assert!(out.stopped);
    assert!(
        out.energy_error().abs() < 0.01,
        "energy balance {:+.3}",
        out.energy_error()
    );
    let depth = out.history.last().unwrap().depth;
    assert!(depth > 1e-3 && depth < 4e-3, "depth {depth}");
    // Depth never decreases while the projectile moves in.
    assert!(out.history.windows(2).all(|w| w[1].depth >= w[0].depth));
    // The contact's inelastic corrections take a small share of the momentum;
    // the rest comes from the face's pressure.
    assert!(
        (0.0..0.05).contains(&out.correction_share),
        "corrections took {:.3} of the momentum",
        out.correction_share
    );
    let coarse = Penetration {
        spacing: 2e-3,
        ..scene.clone()
    };
    assert!(coarse
        .run(1, &|_, _| {})
        .unwrap_err()
        .to_string()
        .contains("quarter of the projectile diameter"));
}

#[test]
fn the_progress_bar_estimates_the_stop_from_the_rigid_law_and_ends_at_the_stop() {
    // The bar's fraction is the time over an estimated stop time (the rigid
    // law with Bishop's A0 and b0 read off the run; stop_clock), not over the
    // run's limit, which is ten target crossings: 400 us here against a stop
    // near 40 us, so a bar against the limit would end at a tenth.
    use penfit::sph::penetration::{DEFAULT_CFL, DEFAULT_INTEGRATOR};
    let scene = penfit::sph::penetration::Penetration {
        cfl: DEFAULT_CFL,
        integrator: DEFAULT_INTEGRATOR,
        max_time: 400e-6,
        ..coarse_al1(penfit::nose::Nose::Flat(penfit::nose::Flat), 1000.0)
    };
    // alpha = A0 Y0 pi R^2/m. With E and nu from the solid's shear modulus and
    // the EOS's bulk modulus (69.9 GPa, 0.350) Bishop's A0 Y0 is 1.466 GPa,
    // Shaw's Table 2 SPH value for aluminium-1, against 1.4535 GPa from Table
    // 1's E and nu.
    let area_per_mass = std::f64::consts::PI * 3.2e-3 * 3.2e-3 / 3.6e-3;
    let alpha = scene.quasi_static_deceleration();
    assert!(
        (alpha / area_per_mass / 1.466e9 - 1.0).abs() < 2e-3,
        "A0 Y0 = {}",
        alpha / area_per_mass
    );
    let calls = std::cell::RefCell::new(Vec::new());
    let out = scene
        .run(2, &|done, total| calls.borrow_mut().push((done, total)))
        .unwrap();
    assert!(out.stopped);
    let calls = calls.into_inner();
    let stop = out.history.last().unwrap().time;
    assert_eq!(*calls.last().unwrap(), (stop, stop), "the last call fills the bar");
    let mut worst: f64 = 0.0;
    for &(done, total) in &calls {
        assert!(done <= total && total <= scene.max_time, "{done} of {total}");
        if done > 0.25 * stop {
            worst = worst.max((total / stop - 1.0).abs());
        }
    }
    eprintln!(
        "stop {stop:.3e} s, {} calls, worst estimate after a quarter {worst:.3}",
        calls.len()
    );
    // The claim (docs/sph.md) is 20% in this shot, where the worst miss is
    // 0.196 (the run is deterministic): the estimate runs long mid-run, as b0
    // rises while the projectile slows.
    assert!(
        worst < 0.20,
        "the estimated stop missed by {worst:.3} after a quarter of the run"
    );
}

#[test]
fn the_ring_symmetric_axial_form_stops_the_projectile_conserving_energy_in_fewer_steps() {
    // 1 km/s flat into aluminium-1 at 0.8 mm (docs/sph.md, Options that are not the default).
    // Measured: the default 15.89 mm in 1,415 steps, the ring-symmetric form
    // 13.98 mm (-12%) in 1,211 (-14%), both balances -0.12%. At this spacing
    // the most negative internal energies (-24 and -40 MJ/kg) sit at the
    // shank's corner in both forms, not on the axis, so they are not compared.
    let mut out = Vec::new();
    for form in [AxialForm::HoopSource, AxialForm::RingSymmetric] {
        let scene = penfit::sph::penetration::Penetration {
            axial_form: form,
            ..coarse_al1(penfit::nose::Nose::Flat(penfit::nose::Flat), 1000.0)
        };
        let run = scene.run(2, &|_, _| {}).unwrap();
        assert!(run.stopped, "{form:?}");
        assert!(
            run.energy_error().abs() < 0.01,
            "{form:?}: energy balance {:+.4}",
            run.energy_error()
        );
        out.push((run.history.last().unwrap().depth, run.steps));
    }
    let ((d0, n0), (d1, n1)) = (out[0], out[1]);
    assert!((0.8..1.0).contains(&(d1 / d0)), "depths {d0} and {d1} m");
    assert!(n1 < n0, "steps {n0} and {n1}");
}

/// `penfit sph run` for the paper's 3.6 g, 6.4 mm flat nose into aluminium-1.
#[test]
fn curved_noses_penetrate_deeper_than_a_flat_one_and_nothing_passes_them() {
    // 600 m/s into aluminium-1 at 0.8 mm. The model's order at this speed
    // (quartic b0): flat 9.9, hemisphere 11.4, ogive CRH 3 13.2 mm; the
    // coarse SPH (measured 6.50, 10.99 and 11.85 mm) must keep flat <
    // hemisphere and flat < ogive, stop, close its energy within 2% (measured
    // -0.1%, -0.4% and -0.8%; a curved nose's was -22.5% while its images
    // pushed tangentially too and the wall work was split in pairs, docs/sph.md),
    // and leave no particle inside the projectile by more than half a spacing.
    use penfit::nose::{Flat, Hemisphere, Nose, Ogive};
    use penfit::sph::nose_surface::NoseSurface;
    let shot = |nose: Nose, integrator: Integrator, tension_cutoff: f64| {
        let base = coarse_al1(nose.clone(), 600.0);
        let scene = penfit::sph::penetration::Penetration {
            integrator,
            material: Material {
                tension_cutoff,
                ..base.material
            },
            ..base
        };
        let out = scene.run(2, &|_, _| {}).unwrap();
        assert!(out.stopped, "{}", nose.describe());
        assert!(
            out.energy_error().abs() < 0.02,
            "{}: energy {}",
            nose.describe(),
            out.energy_error()
        );
        let depth = out.history.last().unwrap().depth;
        let surface = NoseSurface::new(&nose, 3.2e-3).unwrap();
        let tip = -depth + 0.4e-3;
        let p = &out.target;
        let inside = (0..p.len()).filter(|&i| surface.inside(p.x[i], p.y[i] - tip)).count();
        assert_eq!(
            inside,
            0,
            "{}: {inside} particles inside the projectile",
            nose.describe()
        );
        eprintln!(
            "{} ({integrator:?}): {:.2} mm, energy {:+.3}",
            nose.describe(),
            depth * 1e3,
            out.energy_error()
        );
        depth
    };
    let none = f64::INFINITY;
    let flat = shot(Nose::Flat(Flat), Integrator::Midpoint, none);
    let hemisphere = shot(Nose::Hemisphere(Hemisphere), Integrator::Midpoint, none);
    let ogive = shot(Nose::Ogive(Ogive::new(3.0).unwrap()), Integrator::Midpoint, none);
    assert!(
        hemisphere > flat && ogive > flat,
        "flat {flat}, hemisphere {hemisphere}, ogive {ogive}"
    );
    // The one-evaluation integrator along a curved nose, whose contact is
    // the delicate part (the images' normal push only), with the shots'
    // tension cutoff: the same checks, and the depth within 2% of the
    // midpoint rule's. Measured: 9.82 mm for both, balances -0.01% and
    // -0.00%; at 0.4 mm and 1 km/s hemisphere 26.07 against 26.07 mm, ogive
    // CRH 3 36.67 against 36.69, cone 30 degrees 30.86 against 30.87. Without
    // the cutoff (above) this coarse hemisphere is a documented limit of
    // Verlet: -4.5% and 11.45 mm, where the midpoint rule keeps -0.8% and
    // 9.80 mm (docs/sph.md, The model).
    let cutoff = penfit::sph::penetration::DEFAULT_TENSION_CUTOFF;
    let midpoint = shot(Nose::Hemisphere(Hemisphere), Integrator::Midpoint, cutoff);
    let verlet = shot(Nose::Hemisphere(Hemisphere), Integrator::Verlet, cutoff);
    assert!(
        (verlet / midpoint - 1.0).abs() < 0.02,
        "hemisphere: {verlet} m with Verlet, {midpoint} m with the midpoint rule"
    );
}

/// `sph run` into aluminium-1 with these arguments, named x and written to
/// `out`, which must fail: its standard error.
fn sph_run_al1_refused(args: &[&str], out: &std::path::Path) -> String {
    let bad = common::sph_run_al1()
        .args(args)
        .args(["--name", "x", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(!bad.status.success(), "{args:?} is refused");
    String::from_utf8_lossy(&bad.stderr).into_owned()
}

#[test]
fn sph_run_writes_a_shot_the_loader_and_the_fit_accept() {
    // Shaw (2012) Table 3, SPH column: 3.6 g, 6.4 mm flat nose into aluminium-1
    // at 1.0 km/s stops at 20 mm. At the coarse 0.8 mm spacing (eight particles
    // across the nose) in a 20 x 40 mm absorbing-walled target penfit's
    // defaults (Verlet at CFL 0.4, the 1.5 GPa tension cutoff) get 14.62 mm in
    // 740 steps, and 15.80 mm without the cutoff (the paper spacing, 0.25 mm,
    // gives 19.74 mm with it; docs/sph.md): within 30% here, the coarse
    // spacing's shortfall.
    let dir = tempfile::tempdir().unwrap();
    let run = |out: &std::path::Path, extra: &[&str]| {
        common::sph_run_al1()
            .args(["--speed", "1km/s"])
            .args([
                "--target-radius",
                "20mm",
                "--target-depth",
                "40mm",
                "--name",
                "al1",
                "--quiet",
                "--out",
            ])
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    // The depth `sph run` prints.
    let final_depth = |text: &str| -> f64 {
        let after = text.split("final depth ").nth(1).expect("a final depth");
        after.split(" mm").next().unwrap().parse().unwrap()
    };
    let out = run(dir.path(), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let depth = final_depth(&text);
    assert!(
        (depth / 20.0 - 1.0).abs() < 0.3,
        "final depth {depth} mm against the paper's SPH 20 mm"
    );
    assert!(
        text.contains("energy balance") && text.contains("particle-steps/s") && text.contains("of the impact momentum"),
        "{text}"
    );
    // The default tension cutoff (1.5 GPa) can be turned off: 15.80 mm then,
    // 8.1% deeper (with the midpoint rule at CFL 0.3, 15.89 against 14.69 mm;
    // docs/sph.md).
    let plain = tempfile::tempdir().unwrap();
    let none = run(plain.path(), &["--tension-cutoff", "none"]);
    assert!(none.status.success(), "{}", String::from_utf8_lossy(&none.stderr));
    let none_depth = final_depth(&String::from_utf8_lossy(&none.stdout));
    assert!(
        none_depth > depth && none_depth < 1.10 * depth,
        "{none_depth} mm without a cutoff, {depth} with"
    );
    // The default is the one-evaluation integrator at CFL 0.4: 14.62 mm in
    // 740 steps and 741 evaluations; the two-evaluation midpoint rule at CFL
    // 0.3 gets 14.69 mm in 1,015 steps and
    // 2,030 evaluations (docs/sph.md, The model); each run says which
    // ran.
    assert!(text.contains("(verlet integrator, "), "{text}");
    let midpoint_dir = tempfile::tempdir().unwrap();
    let midpoint = run(midpoint_dir.path(), &["--integrator", "midpoint", "--cfl", "0.3"]);
    assert!(
        midpoint.status.success(),
        "{}",
        String::from_utf8_lossy(&midpoint.stderr)
    );
    let midpoint_text = String::from_utf8_lossy(&midpoint.stdout).to_string();
    let midpoint_depth = final_depth(&midpoint_text);
    assert!(
        (depth / midpoint_depth - 1.0).abs() < 0.02,
        "{depth} mm with the default Verlet, {midpoint_depth} with the midpoint rule"
    );
    let counts = |text: &str| -> (usize, usize) {
        let steps = text.split(" steps (").next().unwrap().rsplit(' ').next().unwrap();
        let evaluations = text
            .split(" rate evaluations")
            .next()
            .unwrap()
            .rsplit(' ')
            .next()
            .unwrap();
        (steps.parse().unwrap(), evaluations.parse().unwrap())
    };
    let (steps, evaluations) = counts(&text);
    assert_eq!(evaluations, steps + 1, "{text}");
    let (midpoint_steps, midpoint_evaluations) = counts(&midpoint_text);
    assert!(midpoint_text.contains("(midpoint integrator, "), "{midpoint_text}");
    assert_eq!(midpoint_evaluations, 2 * midpoint_steps, "{midpoint_text}");
    // CFL 0.4 against 0.3: fewer steps (740 against 990 for Verlet at 0.3).
    assert!(
        steps < midpoint_steps,
        "{steps} steps at CFL 0.4, {midpoint_steps} at 0.3"
    );
    let bad = run(midpoint_dir.path(), &["--integrator", "euler"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("midpoint"));
    let shots = dir.path().join("al1_shots.csv");
    let hist = dir.path().join("al1_histories.csv");
    // The history holds t, depth, velocity and deceleration (the nose force
    // over the mass, positive while the shot slows).
    let history = std::fs::read_to_string(&hist).unwrap();
    let mut rows = history.lines();
    assert_eq!(
        rows.next().unwrap(),
        "shot_id,t_us,depth_mm,velocity_m_s,deceleration_m_s2"
    );
    let decel: Vec<f64> = rows
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .collect();
    assert!(decel.len() > 10 && decel.iter().all(|a| a.is_finite()));
    let mean = decel.iter().sum::<f64>() / decel.len() as f64;
    assert!(mean > 0.0, "mean deceleration {mean} m/s^2");
    // A penfit command on the shot's two files.
    let on_shot = |args: &[&str]| common::penfit().args(args).arg(&shots).arg(&hist).output().unwrap();
    let check = on_shot(&["data", "check"]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stdout));
    let fit = on_shot(&["fit", "shots"]);
    assert!(fit.status.success(), "{}", String::from_utf8_lossy(&fit.stderr));
    // The at-rest interface stress A0 Y0 from the same history, with A0 fitted
    // beside b0. Table 2 of the paper has 1.45-1.48 GPa; penfit's SPH overshoots
    // (docs/sph.md), so this asserts only that the fit runs and gives a
    // stress of the right order, 1-3 GPa.
    let fit_a0 = on_shot(&["fit", "shots", "--fit-a0"]);
    assert!(fit_a0.status.success(), "{}", String::from_utf8_lossy(&fit_a0.stderr));
    let table = String::from_utf8_lossy(&fit_a0.stdout).to_string();
    let a0: f64 = table
        .lines()
        .find(|l| l.starts_with("al1"))
        .and_then(|l| l.split_whitespace().find(|w| w.contains("+-")))
        .and_then(|w| w.split("+-").next())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no fitted A0 in\n{table}"));
    let stress = a0 * 0.4;
    assert!((1.0..3.0).contains(&stress), "A0 Y0 = {stress} GPa");
    // The final state: one snapshot row per target particle (20 x 40 mm at 0.8
    // mm is 25 x 50 rings), and the crater chart.
    let snap = std::fs::read_to_string(dir.path().join("al1_snapshot.csv")).unwrap();
    let mut lines = snap.lines();
    assert_eq!(lines.next().unwrap(), penfit::sph::snapshot::HEADER);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 25 * 50);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    // The material under the nose has flowed plastically; the far field has not.
    let max_strain = rows.iter().map(|r| r[11]).fold(0.0, f64::max);
    assert!(max_strain > 0.5, "largest plastic strain {max_strain}");
    assert!(rows.iter().any(|r| r[11] == 0.0));
    let svg = std::fs::read_to_string(dir.path().join("al1_crater.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("projectile") && svg.contains("radius r (mm)"));
    // A second run refuses to replace the shot, before spending the run's time.
    let again = run(dir.path(), &[]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    // Bad input names the flag and what it expected.
    let err = sph_run_al1_refused(&["--speed=-1km/s"], dir.path());
    assert!(
        err.contains("--speed: expected a finite, positive velocity, got -1km/s"),
        "{err}"
    );
    let err = sph_run_al1_refused(&["--speed", "1km/s", "--alpha=-0.5"], dir.path());
    assert!(
        err.contains("--alpha: artificial viscosity alpha -0.5: expected a finite value >= 0"),
        "{err}"
    );
    assert!(!dir.path().join("x_shots.csv").exists());
    // A target of the user's own with no shock constants needs them as flags.
    let targets = dir.path().join("mine.csv");
    std::fs::write(
        &targets,
        "name,density_kg_m3,youngs_modulus_gpa,poisson_ratio,yield_stress_gpa\nsteel-x,7850,200,0.29,0.79\n",
    )
    .unwrap();
    let bad = common::penfit()
        .args(["sph", "run", "--target", "steel-x", "--targets-file"])
        .arg(&targets)
        .args([
            "--mass",
            "3.6g",
            "--diameter",
            "6.4mm",
            "--speed",
            "1km/s",
            "--name",
            "x",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("steel-x") && err.contains("--c0"), "{err}");
    let fresh = tempfile::tempdir().unwrap();
    let err = sph_run_al1_refused(&["--speed", "1km/s", "--tension-cutoff=-1GPa"], fresh.path());
    assert!(
        err.contains("--tension-cutoff: expected a finite, positive pressure, got -1GPa"),
        "{err}"
    );
    let err = sph_run_al1_refused(&["--speed", "1km/s", "--spacing=-1mm"], fresh.path());
    assert!(
        err.contains("--spacing: expected a finite, positive length, got -1mm"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(fresh.path()).unwrap().count(), 0, "nothing written");
    assert!(!dir.path().join("x_shots.csv").exists());
    // Noses: a bad one and a profile file are refused before any run, and an
    // acceleration correction outside [0, 1] too.
    let profile = dir.path().join("nose.csv");
    std::fs::write(&profile, "x_mm,r_mm\n0,0\n1,3.2\n").unwrap();
    for (flag, value, want) in [
        ("--nose", "cone:95deg", "half-angle"),
        ("--nose", profile.to_str().unwrap(), "profile nose cannot be written"),
        (
            "--acceleration-correction",
            "2",
            "--acceleration-correction: acceleration correction 2",
        ),
        (
            "--density-diffusion",
            "1.5",
            "--density-diffusion: density diffusion delta 1.5",
        ),
        ("--cfl", "0", "--cfl: CFL number 0: expected a value in (0, 1]"),
    ] {
        let err = sph_run_al1_refused(&["--speed", "1km/s", flag, value], dir.path());
        assert!(err.contains(want), "{flag} {value}: {err}");
        assert!(!dir.path().join("x_shots.csv").exists());
    }
    for value in ["-0.1", "NaN"] {
        let err = sph_run_al1_refused(
            &["--speed", "1km/s", &format!("--artificial-stress={value}")],
            dir.path(),
        );
        assert!(
            err.contains("artificial stress coefficient") && err.contains(">= 0"),
            "{value}: {err}"
        );
        assert!(!dir.path().join("x_shots.csv").exists());
    }
}

#[test]
fn a_sharded_sweep_merges_into_one_data_set_with_no_loss_or_duplication() {
    // Two targets x two speeds split into two shards, one by --shard and one
    // from a Slurm array's environment; the merge holds each pair once.
    let dir = tempfile::tempdir().unwrap();
    let sweep_with = |shard: Option<&str>, slurm: Option<&str>, extra: &[&str]| {
        let mut c = common::penfit();
        c.args([
            "sph",
            "sweep",
            "--targets",
            "aluminium-1,aluminium-2",
            "--speeds",
            "0.3,0.4km/s",
        ])
        .args([
            "--mass",
            "3.6g",
            "--diameter",
            "6.4mm",
            "--target-radius",
            "20mm",
            "--target-depth",
            "40mm",
        ])
        .args(["--quiet", "--out"])
        .arg(dir.path());
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        if let Some(id) = slurm {
            c.env("SLURM_ARRAY_TASK_ID", id)
                .env("SLURM_ARRAY_TASK_MIN", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "2");
        }
        c.args(extra).output().unwrap()
    };
    let sweep = |shard: Option<&str>, slurm: Option<&str>| {
        let out = sweep_with(shard, slurm, &[]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    assert!(sweep(Some("1/2"), None).contains("shard 1/2: 2 of 4 jobs"));
    assert!(sweep(None, Some("2")).contains("shard 2/2: 2 of 4 jobs"));
    // A resubmitted task: refused as it stands (the files are there), and
    // with --skip-done it skips its finished shots and leaves them as they
    // were. With one of a shot's four files gone, that shot is run again,
    // and refused without --force since the other three are there.
    let first = dir.path().join("aluminium-1-300ms_histories.csv");
    let before = std::fs::read(&first).unwrap();
    let again = sweep_with(Some("1/2"), None, &[]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists; pass --force"));
    let resumed = sweep_with(Some("1/2"), None, &["--skip-done"]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let text = String::from_utf8_lossy(&resumed.stdout);
    assert_eq!(text.matches(", skipped").count(), 2, "{text}");
    assert_eq!(std::fs::read(&first).unwrap(), before);
    std::fs::remove_file(dir.path().join("aluminium-1-300ms_crater.svg")).unwrap();
    let partial = sweep_with(Some("1/2"), None, &["--skip-done"]);
    assert!(!partial.status.success());
    assert!(String::from_utf8_lossy(&partial.stderr).contains("aluminium-1-300ms_shots.csv exists"));
    let redone = sweep_with(Some("1/2"), None, &["--skip-done", "--force"]);
    assert!(redone.status.success(), "{}", String::from_utf8_lossy(&redone.stderr));
    let text = String::from_utf8_lossy(&redone.stdout);
    assert_eq!(text.matches(", skipped").count(), 1, "{text}");
    assert!(dir.path().join("aluminium-1-300ms_crater.svg").exists());
    let merge = || {
        common::penfit()
            .args(["sph", "merge"])
            .arg(dir.path())
            .args(["--name", "all"])
            .output()
            .unwrap()
    };
    let out = merge();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("merged 4 shots"));
    let rows = common::csv_rows(dir.path().join("all_shots.csv").to_str().unwrap());
    let mut ids: Vec<String> = rows.iter().map(|r| r["shot_id"].clone()).collect();
    ids.sort();
    assert_eq!(
        ids,
        [
            "aluminium-1-300ms",
            "aluminium-1-400ms",
            "aluminium-2-300ms",
            "aluminium-2-400ms"
        ]
    );
    // The merged set is not replaced without --force.
    assert!(!merge().status.success());
}

#[test]
fn a_driven_punch_follows_its_programme_and_is_held_at_rest() {
    // The driven (infinite-mass) punch follows its programme exactly: its
    // speed to 4 mm, down to rest over 10 us (0.5 mm more), held 10 us; the
    // target pushes back on it while it moves and holds it at rest. Whether
    // the push reaches Shaw's (2012) Table 2 stress, A0 Y0 = 1.45-1.48 GPa, is
    // a study, not this test: moving, it grows with the speed (1.6-2.1 GPa at
    // 12.5-100 m/s, 0.4 mm); held at rest on a rigid support at 16 mm in a
    // 40 x 80 mm target it creeps down through A0 Y0 (1.396 GPa over 100-200
    // us of the hold, 1.28 GPa at 225-300 us) with Gray et al.'s artificial
    // stress of 0.3, and stays within 5% (1.435 GPa over 150-300 us) at the
    // shots' 0.15; 1.21-1.32 GPa in a 20 x 40 mm one (docs/sph.md).
    use penfit::nose::{Flat, Nose};
    use penfit::sph::indentation::Drive;
    use penfit::sph::penetration::{aluminium, Penetration};
    let scene = Penetration {
        material: aluminium(0.4e9),
        mass: 1.0,
        diameter: 6.4e-3,
        nose: Nose::Flat(Flat),
        speed: 100.0,
        spacing: 0.8e-3,
        target_radius: 0.02,
        target_depth: 0.04,
        max_time: 1.0,
        cfl: 0.3,
        viscosity: (1.0, 2.0),
        acceleration_correction: 0.0,
        artificial_stress: penfit::sph::penetration::DEFAULT_ARTIFICIAL_STRESS,
        density_diffusion: 0.0,
        axial_form: AxialForm::HoopSource,
        integrator: Integrator::Midpoint,
        absorbing: true,
    };
    assert!(scene
        .indent(&Drive::to_depth(-1.0), 2)
        .unwrap_err()
        .to_string()
        .contains("indentation depth"));
    let drive = Drive {
        depth: 0.004,
        ramp: 10e-6,
        hold: 10e-6,
        damping: 0.0,
    };
    let run = scene.indent_states(&drive, 2).unwrap();
    // The target's state when the hold began: the same particles, whose
    // plastic strain the hold can only add to.
    let held = run.held.as_ref().expect("a hold was asked for");
    assert_eq!(held.len(), run.end.len());
    assert!(held.plastic_strain.iter().any(|&e| e > 0.0));
    assert!(held
        .plastic_strain
        .iter()
        .zip(&run.end.plastic_strain)
        .all(|(a, b)| b >= a));
    assert!(
        held.y.iter().zip(&run.end.y).any(|(a, b)| a != b),
        "the held target still moves"
    );
    assert!(scene.indent_states(&Drive::to_depth(0.001), 2).unwrap().held.is_none());
    let s = run.samples;
    assert!(s.windows(2).all(|w| w[1].time > w[0].time && w[1].depth >= w[0].depth));
    // The contact's corrections are a running count: the driven face meets
    // particles it must put back (at 0.8 mm, 100 m/s).
    assert!(s.windows(2).all(|w| w[1].reflections >= w[0].reflections));
    assert!(s.last().unwrap().reflections > 0, "the contact corrected no particle");
    // The artificial stress's sampled power is a number, and it acts.
    assert!(s.iter().all(|x| x.artificial_power.is_finite()));
    assert!(s.iter().any(|x| x.artificial_power != 0.0));
    let t_drive = 0.004 / 100.0;
    let moving: Vec<_> = s.iter().filter(|x| x.time <= t_drive).collect();
    // Held: the steps that began after the ramp (a step is at most 0.8 us here).
    let held: Vec<_> = s.iter().filter(|x| x.time > t_drive + 11e-6).collect();
    assert!(moving.iter().all(|x| x.speed == 100.0) && held.iter().all(|x| x.speed == 0.0));
    let last = s.last().unwrap();
    assert!((last.time - 60e-6).abs() < 1e-12, "ends at {} s", last.time);
    // 4 mm, then the ramp's 100 m/s * 10 us / 2 = 0.5 mm, then still.
    assert!((last.depth - 0.0045).abs() < 0.01e-3, "depth {}", last.depth);
    assert!(held.iter().all(|x| x.depth == last.depth));
    let mean = |w: &[&penfit::sph::indentation::IndentSample]| w.iter().map(|x| x.stress).sum::<f64>() / w.len() as f64;
    let (push, rest) = (mean(&moving), mean(&held));
    assert!(push > 0.2e9 && push < 5e9, "mean interface stress {push:e} Pa");
    // Held still, the target keeps pushing (it does not let go of the face).
    assert!(
        rest > 0.1e9 && rest < push,
        "at rest {rest:e} Pa against {push:e} Pa moving"
    );
}

#[test]
fn a_held_punch_books_its_work_and_the_hold_damping_takes_only_kinetic_energy() {
    // A driven punch on a rigid support (no absorbing walls, so nothing leaves),
    // with the shots' tension cutoff: its work on the target, F v dt summed, is
    // the target's kinetic and internal energy plus what the hold's damping
    // took. The damping (dynamic relaxation, 2e5/s here) takes the target's
    // ringing, so over the last 5 us of the hold the target moves less than
    // undamped, and what it took is booked.
    use penfit::nose::{Flat, Nose};
    use penfit::sph::indentation::{Drive, IndentSample};
    use penfit::sph::penetration::{aluminium, Penetration, DEFAULT_TENSION_CUTOFF};
    use penfit::sph::solid::Material;
    let scene = Penetration {
        material: Material {
            tension_cutoff: DEFAULT_TENSION_CUTOFF,
            ..aluminium(0.4e9)
        },
        mass: 1.0,
        diameter: 6.4e-3,
        nose: Nose::Flat(Flat),
        speed: 100.0,
        spacing: 0.8e-3,
        target_radius: 0.0128,
        target_depth: 0.0256,
        max_time: 1.0,
        cfl: 0.3,
        viscosity: (1.0, 2.0),
        acceleration_correction: 0.0,
        artificial_stress: penfit::sph::penetration::DEFAULT_ARTIFICIAL_STRESS,
        density_diffusion: 0.0,
        axial_form: AxialForm::HoopSource,
        integrator: Integrator::Midpoint,
        absorbing: false,
    };
    let run = |damping: f64| {
        let drive = Drive {
            depth: 0.002,
            ramp: 10e-6,
            hold: 20e-6,
            damping,
        };
        let s = scene.indent(&drive, 2).unwrap();
        let end = drive.duration(scene.speed);
        let late: Vec<f64> = s.iter().filter(|x| x.time > end - 5e-6).map(|x| x.kinetic).collect();
        (*s.last().unwrap(), late.iter().sum::<f64>() / late.len() as f64)
    };
    let ((free, free_late), (damped, damped_late)) = (run(0.0), run(2e5));
    let show = |s: &IndentSample| {
        format!(
            "work {:.3} J, kinetic {:.4} J, internal {:.3} J, damped {:.4} J, plastic {:.3} J, viscous {:.3} J",
            s.work, s.kinetic, s.internal, s.damped, s.plastic, s.viscous
        )
    };
    eprintln!("undamped: {}; last 5 us kinetic {free_late:.4} J", show(&free));
    eprintln!("damped: {}; last 5 us kinetic {damped_late:.4} J", show(&damped));
    for (what, s) in [("undamped", free), ("damped", damped)] {
        let books = s.kinetic + s.internal + s.damped;
        assert!(s.work > 1.0, "{what}: the punch does work: {}", show(&s));
        assert!(
            (books / s.work - 1.0).abs() < 0.01,
            "{what}: kinetic + internal + damped {books} J: {}",
            show(&s)
        );
        // (The plastic and viscous works are booked in the pair form, which
        // also carries energy between rings, so they are not bounded by the
        // internal energy: docs/sph.md.)
        assert!(s.plastic > 0.0 && s.viscous > 0.0, "{what}: {}", show(&s));
    }
    assert_eq!(free.damped, 0.0);
    assert!(damped.damped > 0.0, "the damping takes energy: {}", show(&damped));
    assert!(
        damped_late < 0.5 * free_late,
        "the target rings less: kinetic {damped_late} J damped against {free_late} J"
    );
}

#[test]
fn absorbing_ends_let_a_plane_wave_leave_and_book_its_energy() {
    // The strip's two pulses reach its ends after about 24 us. With free ends
    // they reflect and stay; with Lysmer-Kuhlemeyer dashpots on the end columns
    // (exact at normal incidence in the continuum) they leave, and what leaves is
    // booked as absorbed so kinetic + internal + absorbed is conserved.
    use penfit::sph::solid::Absorb;
    let remaining = |absorbing: bool| {
        let (mut sim, dx) = strip();
        if absorbing {
            let p = &mut sim.particles;
            for i in 0..p.len() {
                if p.x[i] < 0.5 * dx || p.x[i] > 298.5 * dx {
                    p.absorb[i] = Absorb::NormalX;
                }
            }
        }
        let start = sim.energies();
        sim.run_until(45e-6);
        let end = sim.energies();
        let total = start.kinetic + start.internal;
        let balance = (end.kinetic + end.internal + end.absorbed) / total - 1.0;
        assert!(balance.abs() < 2e-3, "balance {balance:e}");
        (end.kinetic + end.internal - end.viscous) / total
    };
    let free = remaining(false);
    let absorbed = remaining(true);
    eprintln!("energy left in the strip: free ends {free:.4}, absorbing ends {absorbed:.4}");
    // Measured: 0.838 of the energy, viscous heat aside, stays with free ends
    // and 0.0007 with absorbing ones.
    assert!(free > 0.75, "free ends keep the waves: {free}");
    assert!(absorbed < 0.01, "absorbing ends keep {absorbed} of the energy");
}

#[test]
fn pair_sums_conserve_momentum_and_do_not_depend_on_the_thread_count() {
    // Each pair is evaluated once and its force given to both particles with
    // opposite signs, so the strip's x momentum (no walls, periodic across)
    // is conserved to rounding; the sums go through fixed blocks, so one thread
    // and three give the same bits.
    let run = |threads: usize| {
        let (mut sim, _) = strip();
        sim.settings.threads = threads;
        let p0: f64 = (0..sim.particles.len())
            .map(|i| sim.particles.mass[i] * sim.particles.vx[i])
            .sum();
        sim.run_until(3e-6);
        let p1: f64 = (0..sim.particles.len())
            .map(|i| sim.particles.mass[i] * sim.particles.vx[i])
            .sum();
        (p0, p1, sim.particles.vx.clone(), sim.particles.e.clone())
    };
    let (p0, p1, vx1, e1) = run(1);
    assert!((p1 - p0).abs() < 1e-10 * p0.abs(), "momentum {p0:e} -> {p1:e}");
    let (_, _, vx3, e3) = run(3);
    assert_eq!(vx1, vx3);
    assert_eq!(e1, e3);
}

#[test]
fn a_yielding_block_does_not_depend_on_the_thread_count() {
    // The particle update runs in fixed pieces shared among the threads and
    // adds their plastic work in piece order, so one thread and three give the
    // same bits: every column of the state and every energy tally. Aluminium-1
    // with Mie-Gruneisen (Meyers 1994) and a shear velocity gradient strong
    // enough to yield, as in `benches/sph.rs`.
    let run = |threads: usize| {
        let material = Material {
            eos: Eos::MieGruneisen {
                rho0: RHO,
                c0: 5350.0,
                s: 1.34,
                gamma0: 2.0,
            },
            shear_modulus: E / (2.0 * (1.0 + NU)),
            yield_stress: 0.4e9,
            tension_cutoff: f64::INFINITY,
        };
        let dx = 0.2e-3;
        let mut p = Particles::lattice(37, 41, dx, 0.0, 0.0, RHO);
        for i in 0..p.len() {
            p.vy[i] = -500.0 * (-(p.x[i] / 2e-3).powi(2)).exp() * (p.y[i] / 8e-3);
        }
        let settings = Settings {
            threads,
            ..Default::default()
        };
        let mut sim = Simulation::new(p, dx, material, settings).unwrap();
        let dt = sim.stable_step();
        for _ in 0..20 {
            sim.step(dt);
        }
        let e = sim.energies();
        let q = &sim.particles;
        let state = [&q.x, &q.y, &q.vx, &q.vy, &q.rho, &q.e, &q.plastic_strain].map(|c| c.to_vec());
        (state, q.s.clone(), [e.kinetic, e.internal, e.viscous, e.plastic])
    };
    let one = run(1);
    assert!(one.2[3] > 0.0, "the block yields: plastic work {}", one.2[3]);
    assert_eq!(one, run(3));
}

#[test]
fn a_cylinder_upset_between_frictionless_platens_flows_at_the_yield_stress() {
    // Uniaxial stress in axisymmetry: an aluminium-1 cylinder (Y0 0.4 GPa) of
    // 24 rings by 48 layers (9.6 x 19.2 mm), standing on a frictionless support
    // (v_z held at 0 in the lowest layer) and pressed by a frictionless platen
    // (the punch's face, wider than the cylinder), flows at sigma_zz = -Y0
    // once past the elastic strain Y0/E = 0.6%. The hoop stress takes part:
    // S_rr = S_tt = Y0/3 and S_zz = -2 Y0/3, so a yield test or a hoop rate
    // that left S_tt out would flow at another stress. The platen speeds up
    // to 20 m/s over 5 us, so the stress wave it sends (rho c_L v = 0.35 GPa
    // at full speed if started at once) is small; the stresses are means over
    // strains of 2-4%, about three wave round trips. Measured: the platen
    // stress F/A (A = A0 L0/L, incompressible) 0.3966 GPa (-0.9%), the
    // mid-height sigma_zz -0.3975 GPa (-0.6%), von Mises 0.4000 GPa; the
    // platen's 0.392 and 0.396 GPa with 12 and 48 rings (a scratch run).
    use penfit::sph::penetration::aluminium;
    use penfit::sph::solid::{Geometry, Punch};
    use penfit::sph::strength::von_mises;
    let (dx, nr, nz) = (0.4e-3, 24, 48);
    let y0 = 0.4e9;
    let mut p = Particles::rings(nr, nz, dx, 0.5 * dx, RHO);
    for i in 0..p.len() {
        p.fix_vy[i] = p.y[i] < dx;
    }
    let settings = Settings {
        geometry: Geometry::Axisymmetric,
        threads: 2,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, dx, aluminium(y0), settings).unwrap();
    let l0 = nz as f64 * dx;
    sim.punch = Some(Punch {
        mass: f64::INFINITY,
        radius: 10.0 * nr as f64 * dx,
        face: l0,
        velocity: 0.0,
        deceleration: 0.0,
        force: 0.0,
    });
    let a0 = std::f64::consts::PI * (nr as f64 * dx).powi(2);
    let (v, ramp) = (20.0, 5e-6);
    let (mut platen, mut middle, mut mises) = (Vec::new(), Vec::new(), Vec::new());
    loop {
        let face = sim.punch.unwrap().face;
        let strain = 1.0 - face / l0;
        if strain > 0.04 {
            break;
        }
        if let Some(punch) = &mut sim.punch {
            punch.velocity = -v * (sim.time / ramp).min(1.0);
        }
        let dt = sim.stable_step();
        sim.step(dt);
        if strain > 0.02 && sim.steps % 10 == 0 {
            let punch = sim.punch.unwrap();
            platen.push(punch.force / (a0 * l0 / punch.face));
            let q = &sim.particles;
            let (mut vol, mut szz, mut vm) = (0.0, 0.0, 0.0);
            for i in (0..q.len()).filter(|&i| q.y[i] > 0.33 * face && q.y[i] < 0.67 * face) {
                let w = q.mass[i] / q.rho[i];
                vol += w;
                szz += w * (q.s[i][1] - sim.material.pressure(q.rho[i], q.e[i]));
                vm += w * von_mises(&q.s[i]);
            }
            middle.push(szz / vol);
            mises.push(vm / vol);
        }
    }
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let (f, s, m) = (mean(&platen), mean(&middle), mean(&mises));
    eprintln!(
        "upset: platen {:.4} GPa, mid-height sigma_zz {:.4} GPa, von Mises {:.4} GPa ({} samples)",
        f / 1e9,
        s / 1e9,
        m / 1e9,
        platen.len()
    );
    assert!(platen.len() >= 20);
    assert!(
        (f / y0 - 1.0).abs() < 0.02,
        "platen stress {f:e} Pa against Y0 {y0:e} Pa"
    );
    assert!((-s / y0 - 1.0).abs() < 0.02, "mid-height sigma_zz {s:e} Pa against -Y0");
    assert!(
        (m / y0 - 1.0).abs() < 0.01,
        "mid-height von Mises stress {m:e} Pa: not at yield"
    );
}

/// `sph run --convergence` runs the shot at sqrt(2) and 2 times its spacing
/// and writes the final depth's grid convergence index, read as a 95% band,
/// as its standard uncertainty; where the three depths give no order it
/// refuses and writes nothing.
#[test]
fn sph_run_states_the_final_depths_discretisation_error() {
    let dir = tempfile::tempdir().unwrap();
    let run = |speed: &str, name: &str| {
        common::sph_run_al1()
            .args(["--speed", speed, "--target-radius", "20mm", "--target-depth", "40mm"])
            .args(["--convergence", "--quiet", "--name", name, "--out"])
            .arg(dir.path())
            .output()
            .unwrap()
    };
    let out = run("0.4km/s", "slow");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("discretisation: "))
        .expect("the estimate is printed");
    // The three depths, fine to coarse, as printed (mm), give the index again.
    let numbers: Vec<f64> = line
        .trim_start_matches("discretisation: final depths ")
        .split(" mm at ")
        .next()
        .unwrap()
        .split(", ")
        .map(|d| d.parse().unwrap())
        .collect();
    assert_eq!(numbers.len(), 3, "{line}");
    let rows = common::csv_rows(dir.path().join("slow_shots.csv").to_str().unwrap());
    let depth: f64 = rows[0]["final_depth_mm"].parse().unwrap();
    let sd: f64 = rows[0]["final_depth_sd_mm"].parse().unwrap();
    assert!((depth - numbers[0]).abs() < 0.005, "{depth} against {line}");
    // The coarse depths are printed to 0.01 mm, to which the index is
    // sensitive: their index lies near the printed one.
    let c = penfit::sph::convergence::grid_convergence([0.8, 0.8 * 2f64.sqrt(), 1.6], [depth, numbers[1], numbers[2]])
        .unwrap();
    let gci: f64 = line
        .split("GCI ")
        .nth(1)
        .unwrap()
        .split('%')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((c.gci_fine * 100.0 - gci).abs() < 0.05 * gci, "{gci}% against {c:?}");
    // The sd written is the printed index, read as a 95% band.
    assert!(
        (sd / (gci / 100.0 * depth / 1.96) - 1.0).abs() < 0.003,
        "sd {sd} against GCI {gci}%"
    );
    assert!(line.contains(&format!("final_depth_sd {sd:.3} mm")), "{line}");
    assert!(sd > 0.5 * 0.8 / 2.0, "larger than the half spacing stated without it");
    // At 1 km/s the coarse runs are not yet converging: refused, nothing written.
    let out = run("1km/s", "fast");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--convergence: the final depths ")
            && err.contains("the differences do not shrink as the spacing does"),
        "{err}"
    );
    assert!(!dir.path().join("fast_shots.csv").exists());
}
