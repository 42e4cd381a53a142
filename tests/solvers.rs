//! The closed form against the ODE integrator and the quadrature, across speeds
//! from 1 m/s to 0.4 c, and the solver selection.

mod common;

use common::scene;
use penfit::nose::{Flat, Nose};
use penfit::solver::{Inertia, Motion};
use penfit::tolerance::accept::SOLVERS_AGREE_REL;
use penfit::{Solver, SolverChoice};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn speeds() -> Vec<f64> {
    // 1 m/s to 0.4 c (c = 5042 m/s for aluminium): logarithmic.
    (0..=24)
        .map(|i| 10f64.powf(i as f64 * (2016.9f64).log10() / 24.0))
        .collect()
}

#[test]
fn closed_form_equals_ode_and_quadrature() {
    let s = scene("aluminium-1", "forrestal1988", 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
    for v0 in speeds() {
        let (motion, _, _) = s.motion(v0).unwrap();
        let exact = motion.solve(SolverChoice::Auto, 1e-12).unwrap();
        assert_eq!(exact.solver, Solver::ClosedForm);
        for solver in [Solver::Quadrature, Solver::Ode] {
            let r = motion.solve(SolverChoice::Force(solver), 1e-12).unwrap();
            assert_eq!(r.solver, solver);
            let (l, t) = (r.stop.depth().unwrap(), r.stop.time().unwrap());
            let (le, te) = (exact.stop.depth().unwrap(), exact.stop.time().unwrap());
            assert!(rel(l, le) < SOLVERS_AGREE_REL, "{solver} v0={v0}: Lf {l} vs {le}");
            assert!(rel(t, te) < SOLVERS_AGREE_REL, "{solver} v0={v0}: tf {t} vs {te}");
            assert!(r.rel_error < 1e-6, "{solver} v0={v0}: error estimate {}", r.rel_error);
        }
    }
}

#[test]
fn closed_form_history_equals_ode_history() {
    let s = scene("aluminium-2", "quartic", 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
    for v0 in [1.0, 100.0, 1500.0, 2016.0] {
        let (motion, _, _) = s.motion(v0).unwrap();
        let exact = motion.history(200, None, SolverChoice::Auto, 1e-12).unwrap();
        let ode = motion
            .history(200, None, SolverChoice::Force(Solver::Ode), 1e-12)
            .unwrap();
        assert_eq!((exact.solver, ode.solver), (Solver::ClosedForm, Solver::Ode));
        let lf = *exact.depth.last().unwrap();
        for i in 0..200 {
            assert!(rel(ode.time[i].max(1e-300), exact.time[i].max(1e-300)) < SOLVERS_AGREE_REL);
            assert!(
                (ode.depth[i] - exact.depth[i]).abs() < SOLVERS_AGREE_REL * lf,
                "v0={v0} i={i}"
            );
            assert!(
                (ode.velocity[i] - exact.velocity[i]).abs() < SOLVERS_AGREE_REL * v0,
                "v0={v0} i={i}"
            );
        }
        // The history ends at the stop: v = 0 and L = Lf.
        let f = motion.solve(SolverChoice::Auto, 1e-12).unwrap();
        assert!(rel(lf, f.stop.depth().unwrap()) < 1e-14);
        assert_eq!(*exact.velocity.last().unwrap(), 0.0);
    }
}

#[test]
fn masri_durban_ode_equals_quadrature() {
    let s = scene("aluminium-1", "masri-durban", 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
    for v0 in speeds() {
        let (motion, _, _) = s.motion(v0).unwrap();
        let q = motion.solve(SolverChoice::Auto, 1e-12).unwrap();
        assert_eq!(q.solver, Solver::Quadrature);
        let o = motion.solve(SolverChoice::Force(Solver::Ode), 1e-12).unwrap();
        assert!(
            rel(o.stop.depth().unwrap(), q.stop.depth().unwrap()) < SOLVERS_AGREE_REL,
            "v0={v0}"
        );
        assert!(
            rel(o.stop.time().unwrap(), q.stop.time().unwrap()) < SOLVERS_AGREE_REL,
            "v0={v0}"
        );
        let h = motion.history(100, None, SolverChoice::Auto, 1e-12).unwrap();
        assert_eq!(h.solver, Solver::Ode);
        assert!(rel(*h.depth.last().unwrap(), q.stop.depth().unwrap()) < SOLVERS_AGREE_REL);
    }
}

#[test]
fn closed_form_cannot_be_forced_on_an_instantaneous_law() {
    let s = scene("aluminium-1", "masri-durban", 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
    let (motion, _, _) = s.motion(1000.0).unwrap();
    let e = motion
        .solve(SolverChoice::Force(Solver::ClosedForm), 1e-10)
        .unwrap_err()
        .to_string();
    assert!(e.contains("closed-form") && e.contains("Masri-Durban"), "{e}");
    let e = motion
        .history(10, None, SolverChoice::Force(Solver::Quadrature), 1e-10)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a time history"), "{e}");
}

#[test]
fn quadrature_is_accurate_to_its_tolerance() {
    let m = Motion::new(0.01, 2000.0, 5e4, Inertia::Linear { k0: 0.1, k1: -1e-5 }).unwrap();
    let fine = m.solve(SolverChoice::Auto, 1e-14).unwrap();
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let r = m.solve(SolverChoice::Auto, tol).unwrap();
        let err = rel(r.stop.depth().unwrap(), fine.stop.depth().unwrap());
        assert!(err <= tol.max(1e-13), "tol {tol}: error {err}");
        assert!(
            r.rel_error >= err * 0.1,
            "estimate {} should not be far below the error {err}",
            r.rel_error
        );
    }
}

#[test]
fn fast_depth_path_equals_the_full_prediction() {
    for law in ["quartic", "forrestal1988", "masri-durban"] {
        let s = scene("aluminium-1", law, 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
        for v0 in [0.0, 1.0, 700.0, 2500.0] {
            let fast = s.depth(v0).unwrap();
            let full = s.predict(v0).unwrap().result.stop.depth();
            // The fast path folds k/F0 into the law's coefficients and uses the
            // fused table logarithm (or, without FMA, the C library's), the
            // full one the inlined table logarithm: the same number to a few ulp.
            match (fast, full) {
                (Some(a), Some(b)) => assert!(
                    a == b || ((a - b) / b).abs() < 8.0 * f64::EPSILON,
                    "{law} v0={v0}: {a} vs {b}"
                ),
                _ => assert_eq!(fast, full, "{law} v0={v0}"),
            }
        }
        assert!(s.depth(-1.0).is_err() && s.depth(f64::NAN).is_err());
    }
}

#[test]
fn a_sweep_equals_one_call_per_speed() {
    let mut speeds: Vec<f64> = (0..997).map(|i| 3.0 * i as f64).collect();
    // Hard cases inside one sweep: rest, a crawl, the lane remainder, huge speeds.
    speeds.extend([0.0, 1e-6, 1e-3, 0.4 * 5000.0, 1e5, 1e7]);
    for law in ["quartic", "linear", "forrestal1988", "masri-durban"] {
        let s = scene("aluminium-1", law, 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0);
        // The linear law turns negative at high speed: that speed's error is the sweep's.
        let valid: Vec<f64> = speeds.iter().copied().filter(|&v| s.depth(v).is_ok()).collect();
        assert_eq!(s.depths(&speeds).is_ok(), valid.len() == speeds.len(), "{law}");
        let sweep = s.depths(&valid).unwrap();
        for (&v0, &d) in valid.iter().zip(&sweep) {
            let one = s.depth(v0).unwrap().unwrap_or(f64::INFINITY);
            assert!(
                d == one || ((d - one) / one).abs() < 8.0 * f64::EPSILON,
                "{law} v0={v0}: sweep {d} vs {one}"
            );
        }
        let mut bad = valid.clone();
        bad[500] = f64::NAN;
        assert!(s.depths(&bad).is_err(), "{law}: a NaN speed is an error");
        bad[500] = -1.0;
        assert!(s.depths(&bad).is_err(), "{law}: a negative speed is an error");
    }
}
