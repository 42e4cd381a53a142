//! Hard numerical cases: each gives a correct number, a documented limit, or a
//! clear error, never a silent NaN or infinity.

mod common;

use penfit::b0::{B0Law, Constant, LawLibrary, NamedLaw};
use penfit::nose::{Cone, Flat, Hemisphere, Nose, Ogive};
use penfit::solver::{Inertia, Motion};
use penfit::{A0Law, PreparedScene, Projectile, Scene, Solver, SolverChoice, Stop, Target, TargetLibrary, Warning};

fn al1() -> Target {
    TargetLibrary::shipped().get("aluminium-1").unwrap().clone()
}

fn constant(b0: f64) -> NamedLaw {
    NamedLaw {
        name: format!("constant {b0}"),
        source: String::new(),
        target: None,
        law: B0Law::Constant(Constant::new(b0).unwrap()),
    }
}

fn prepared(target: Target, mass: f64, nose: Nose, law: NamedLaw, a0: A0Law) -> PreparedScene {
    let p = Projectile::new(mass, 6.4e-3, nose, 0.1).unwrap();
    PreparedScene::new(Scene::new(target, p, vec![], law, a0)).unwrap()
}

fn finite_stop(s: &PreparedScene, v0: f64) -> (f64, f64) {
    for choice in [
        SolverChoice::Auto,
        SolverChoice::Force(Solver::Quadrature),
        SolverChoice::Force(Solver::Ode),
    ] {
        let (m, _, _) = s.motion(v0).unwrap();
        let r = m.solve(choice, 1e-10).unwrap();
        let (l, t) = (r.stop.depth().unwrap(), r.stop.time().unwrap());
        assert!(
            l.is_finite() && t.is_finite() && l >= 0.0 && t >= 0.0,
            "v0={v0} {choice:?}: {l} {t}"
        );
        assert!(r.rel_error.is_finite());
    }
    let r = s.predict(v0).unwrap().result;
    (r.stop.depth().unwrap(), r.stop.time().unwrap())
}

#[test]
fn speeds_from_a_micrometre_per_second_to_the_wave_speed() {
    let s = prepared(al1(), 3.6e-3, Nose::Flat(Flat), constant(1.041), A0Law::Bishop);
    let f0 = s.strength_force();
    for v0 in [1e-6, 1e-3, 1.0, 100.0, 1000.0, 3000.0, 0.99 * al1().wave_speed()] {
        let (l, t) = finite_stop(&s, v0);
        assert!(l > 0.0 && t > 0.0);
        if v0 <= 1e-3 {
            // Far below alpha the inertial term vanishes: Lf -> m v0^2/(2 F0), tf -> m v0/F0.
            assert!((l / (3.6e-3 * v0 * v0 / (2.0 * f0)) - 1.0).abs() < 1e-9);
            assert!((t / (3.6e-3 * v0 / f0) - 1.0).abs() < 1e-9);
        }
    }
    let p = s.predict(0.99 * al1().wave_speed()).unwrap();
    assert!(p.warnings.iter().any(|w| matches!(w, Warning::NotRigid { .. })));
    assert!(s.predict(1000.0).unwrap().warnings.is_empty());
    // Far past any physical speed the closed form still returns a number.
    let (l, t) = (
        s.predict(1e12).unwrap().result.stop.depth().unwrap(),
        s.predict(1e12).unwrap().result.stop.time().unwrap(),
    );
    assert!(l.is_finite() && t.is_finite() && l > 0.0);
    // v0 = 0 is a zero depth, not 0/0.
    assert_eq!(s.predict(0.0).unwrap().result.stop, Stop::At { depth: 0.0, time: 0.0 });
}

#[test]
fn masses_from_a_milligram_to_a_tonne() {
    // Lf and tf are exactly proportional to m at fixed D0 (docs/physics.md, motion).
    let light = prepared(al1(), 1e-6, Nose::Flat(Flat), constant(1.041), A0Law::Bishop);
    let heavy = prepared(al1(), 1e3, Nose::Flat(Flat), constant(1.041), A0Law::Bishop);
    for v0 in [1.0, 1000.0] {
        let (l1, t1) = finite_stop(&light, v0);
        let (l2, t2) = finite_stop(&heavy, v0);
        assert!((l2 / l1 / 1e9 - 1.0).abs() < 1e-12 && (t2 / t1 / 1e9 - 1.0).abs() < 1e-12);
    }
}

#[test]
fn tiny_and_huge_strengths() {
    for y0 in [1e-300, 1.0, 1e6, 5e9] {
        let t = Target::new("x", 2710.0, 68.9e9, 0.33, y0).unwrap();
        let s = prepared(t, 3.6e-3, Nose::Flat(Flat), constant(1.041), A0Law::Bishop);
        let (l, _) = finite_stop(&s, 1000.0);
        assert!(l > 0.0, "Y0={y0}");
    }
    // A yield stress so large the cavity-expansion A0 is negative is refused clearly.
    let t = Target::new("x", 2710.0, 68.9e9, 0.33, 1e11).unwrap();
    let p = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap();
    let e = PreparedScene::new(Scene::new(t, p, vec![], constant(1.0), A0Law::Bishop))
        .unwrap_err()
        .to_string();
    assert!(e.contains("yield stress Y0 (Pa)"), "{e}");
}

#[test]
fn no_inertial_term_b_zero_is_linear_deceleration() {
    // B = 0 exactly: Lf = m v0^2 / (2 F0), tf = m v0 / F0, no 0/0.
    let s = prepared(al1(), 3.6e-3, Nose::Flat(Flat), constant(0.0), A0Law::Bishop);
    let f0 = s.strength_force();
    for v0 in [1.0, 1000.0, 5000.0] {
        let (l, t) = finite_stop(&s, v0);
        assert!((l / (3.6e-3 * v0 * v0 / (2.0 * f0)) - 1.0).abs() < 1e-14);
        assert!((t / (3.6e-3 * v0 / f0) - 1.0).abs() < 1e-14);
        let h = s.history(v0, 11, None).unwrap();
        for (i, &ti) in h.time.iter().enumerate() {
            let v = v0 - f0 / 3.6e-3 * ti;
            assert!((h.velocity[i] - v.max(0.0)).abs() < 1e-9 * v0);
            assert!((h.depth[i] - (v0 * ti - f0 / 3.6e-3 * ti * ti / 2.0)).abs() < 1e-12 * l.max(1e-300) + 1e-15);
        }
    }
}

#[test]
fn no_strength_never_stops_and_is_an_answer() {
    for (target, a0) in [
        (al1(), A0Law::Given(0.0)),
        (Target::new("soft", 2710.0, 68.9e9, 0.33, 0.0).unwrap(), A0Law::Bishop),
    ] {
        let s = prepared(target, 3.6e-3, Nose::Flat(Flat), constant(1.041), a0);
        for choice in [
            SolverChoice::Auto,
            SolverChoice::Force(Solver::Quadrature),
            SolverChoice::Force(Solver::Ode),
        ] {
            let (m, _, _) = s.motion(1000.0).unwrap();
            assert_eq!(m.solve(choice, 1e-10).unwrap().stop, Stop::Never);
        }
        assert!(matches!(
            s.history(1000.0, 10, None).unwrap_err(),
            penfit::PhysicsError::NeedsEndTime
        ));
        // v = v0 / (1 + beta v0 t), L = ln(1 + beta v0 t)/beta, beta = k/m.
        let (motion, _, _) = s.motion(1000.0).unwrap();
        let Inertia::Constant(k) = motion.inertia() else {
            panic!()
        };
        let beta = k / 3.6e-3;
        for solver in [Solver::ClosedForm, Solver::Ode] {
            let h = motion
                .history(21, Some(1e-4), SolverChoice::Force(solver), 1e-12)
                .unwrap();
            for i in 0..21 {
                let t = h.time[i];
                assert!(
                    (h.velocity[i] / (1000.0 / (1.0 + beta * 1000.0 * t)) - 1.0).abs() < 1e-8,
                    "{solver}"
                );
                let l = (beta * 1000.0 * t).ln_1p() / beta;
                assert!(
                    (h.depth[i] - l).abs() <= 1e-8 * l + 1e-300,
                    "{solver} {i}: {} vs {l}",
                    h.depth[i]
                );
            }
        }
    }
    // Masri-Durban with no strength never stops either.
    let t = Target::new("soft", 2710.0, 68.9e9, 0.33, 0.0).unwrap();
    let md = LawLibrary::shipped().resolve("masri-durban", None).unwrap();
    let s = prepared(t, 3.6e-3, Nose::Flat(Flat), md, A0Law::Bishop);
    assert_eq!(s.predict(1000.0).unwrap().result.stop, Stop::Never);
    // A sweep of a law set by the impact speed: never stops, except at rest.
    let t = Target::new("soft", 2710.0, 68.9e9, 0.33, 0.0).unwrap();
    let quartic = LawLibrary::shipped().resolve("quartic-0.4gpa", None).unwrap();
    let s = prepared(t, 3.6e-3, Nose::Flat(Flat), quartic, A0Law::Bishop);
    assert_eq!(
        s.depths(&[0.0, 1.0, 1500.0]).unwrap(),
        vec![0.0, f64::INFINITY, f64::INFINITY]
    );
}

#[test]
fn no_resistance_at_all_coasts() {
    let m = Motion::new(1.0, 100.0, 0.0, Inertia::Constant(0.0)).unwrap();
    assert_eq!(m.solve(SolverChoice::Auto, 1e-10).unwrap().stop, Stop::Never);
    let h = m.history(3, Some(2.0), SolverChoice::Auto, 1e-10).unwrap();
    assert_eq!(h.depth, vec![0.0, 100.0, 200.0]);
}

#[test]
fn extreme_noses_give_numbers() {
    for nose in [
        Nose::Cone(Cone::new(1e-3f64.to_radians()).unwrap()),
        Nose::Cone(Cone::new(89.999f64.to_radians()).unwrap()),
        Nose::Ogive(Ogive::new(0.5).unwrap()),
        Nose::Ogive(Ogive::new(50.0).unwrap()),
        Nose::Hemisphere(Hemisphere),
    ] {
        for mu in [0.0, 0.1] {
            let p = Projectile::new(3.6e-3, 6.4e-3, nose.clone(), mu).unwrap();
            let s = PreparedScene::new(Scene::new(al1(), p, vec![], constant(1.041), A0Law::Bishop)).unwrap();
            let (l, t) = finite_stop(&s, 1000.0);
            assert!(l > 0.0 && t > 0.0, "{nose:?} mu={mu}");
        }
    }
    // CRH 0.5 predicts exactly as the hemisphere.
    let lf = |nose: Nose| {
        let p = Projectile::new(3.6e-3, 6.4e-3, nose, 0.125).unwrap();
        let s = PreparedScene::new(Scene::new(al1(), p, vec![], constant(1.041), A0Law::Bishop)).unwrap();
        s.predict(800.0).unwrap().result.stop.depth().unwrap()
    };
    let (a, b) = (
        lf(Nose::Ogive(Ogive::new(0.5).unwrap())),
        lf(Nose::Hemisphere(Hemisphere)),
    );
    assert!((a / b - 1.0).abs() < 1e-14);
}

#[test]
fn nan_and_negative_inputs_are_clear_errors() {
    let e = Target::new("x", f64::NAN, 68.9e9, 0.33, 0.4e9).unwrap_err().to_string();
    assert!(e.contains("density") && e.contains("NaN"), "{e}");
    let e = Projectile::new(-1.0, 6.4e-3, Nose::Flat(Flat), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mass m (kg)") && e.contains("> 0"), "{e}");
    let e = Projectile::new(1.0, f64::INFINITY, Nose::Flat(Flat), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("diameter"), "{e}");
    let e = Motion::new(1.0, f64::NAN, 1.0, Inertia::Constant(1.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("impact velocity"), "{e}");
    let e = Motion::new(1.0, 10.0, 1.0, Inertia::Linear { k0: 1.0, k1: -1.0 })
        .unwrap_err()
        .to_string();
    assert!(e.contains("resistive force"), "{e}");
    let s = prepared(al1(), 3.6e-3, Nose::Flat(Flat), constant(1.0), A0Law::Bishop);
    assert!(s.predict(-1.0).unwrap_err().to_string().contains("impact velocity"));
    assert!(s.predict(f64::NAN).is_err());
    assert!(Constant::new(-0.1).is_err());
}

#[test]
fn polynomial_outside_its_range_warns_and_a_negative_b0_is_an_error() {
    let law = LawLibrary::shipped().resolve("quartic", Some("aluminium-1")).unwrap();
    let s = prepared(al1(), 3.6e-3, Nose::Flat(Flat), law, A0Law::Bishop);
    assert!(s.predict(1500.0).unwrap().warnings.is_empty());
    let p = s.predict(3000.0).unwrap();
    let text = p.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("\n");
    assert!(text.contains("outside its fitted range 0.500-2.500 km/s"), "{text}");
    let p = s.predict(200.0).unwrap();
    assert!(!p.warnings.is_empty());
    // The linear law extrapolated far enough goes negative: an error, not a NaN depth.
    let lin = LawLibrary::shipped().resolve("linear", Some("aluminium-1")).unwrap();
    let s = prepared(al1(), 3.6e-3, Nose::Flat(Flat), lin, A0Law::Bishop);
    let e = s.predict(7000.0).unwrap_err().to_string();
    assert!(e.contains("b0 must be finite and >= 0"), "{e}");
}
