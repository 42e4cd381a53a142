//! Law fits: the refit of the paper's data, ill-conditioning, too little data.

mod common;

use common::repo;
use penfit::b0::LawLibrary;
use penfit::data::{load, LoadOptions};
use penfit::fit::{check_against, fit_law, refit, B0Point, FitError, LawForm, ShotFitOptions, DEFAULT_FORMS};

fn points(speeds_m_s: &[f64], f: impl Fn(f64) -> f64) -> Vec<B0Point> {
    speeds_m_s
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            // A fixed, deterministic scatter so the fit is not exact.
            let wiggle = [0.011, -0.007, 0.004, -0.012, 0.009, -0.003, 0.006, -0.010, 0.002][i % 9];
            B0Point {
                shot_id: format!("p{i}"),
                v0: v,
                b0: f(v) + wiggle,
                se: Some(0.01 + 0.001 * i as f64),
            }
        })
        .collect()
}

const SPEEDS: [f64; 9] = [500.0, 750.0, 1000.0, 1250.0, 1500.0, 1750.0, 2000.0, 2250.0, 2500.0];

#[test]
fn refit_from_the_papers_rounded_tables() {
    // Shaw (2012) Table 3 (SPH Lf, whole mm) and Table 4 (SPH tf, whole us).
    let (data, _) = load(&[repo("data/shaw2012/flat_sph_shots.csv")], &LoadOptions::default()).unwrap();
    let opts = ShotFitOptions::default();
    for (target, above) in [("aluminium-1", true), ("aluminium-2", false)] {
        let r = refit(&data, Some(target), &opts, &DEFAULT_FORMS).unwrap();
        assert_eq!(r.shots.len(), 9, "{target}: {:?}", r.failures);
        for f in &r.shots {
            let (lo, hi) = f.b0.best_interval();
            assert!(
                lo < f.b0.value && f.b0.value < hi && lo > 0.0,
                "{target} {}: {:?}",
                f.shot_id,
                f.b0
            );
            assert_eq!(f.data, "final observations");
        }
        // docs/physics.md, what the model reproduces: rounding to 1 mm makes b0 at 0.5 km/s uncertain by
        // about +-10% (aluminium-1, Lf = 7 mm); aluminium-2 stops at 4 mm there, so
        // the same rounding leaves b0 far less certain.
        let slow = &r.shots[0];
        let half_width = (slow.b0.best_interval().1 - slow.b0.best_interval().0) / 2.0 / slow.b0.value;
        let expected = if target == "aluminium-1" { 0.05..0.2 } else { 0.2..0.6 };
        assert!(expected.contains(&half_width), "{target}: +-{half_width}");
        let best = r.comparison.best().unwrap();
        // Where the paper's quartic (its eq. 19) falls relative to the fitted band:
        // inside it up to 1.5 km/s, outside it from 1.75 km/s (above for
        // aluminium-1, below for aluminium-2): the SPH depths of Table 3 ask for a
        // b0 that falls faster (aluminium-1) or levels off sooner (aluminium-2).
        let quartic = LawLibrary::shipped().resolve("quartic", Some(target)).unwrap();
        let checks = check_against(best, &quartic.law, &SPEEDS);
        for c in &checks {
            if c.v0 <= 1500.0 {
                assert!(c.inside(), "{target} {}: {c:?}", c.v0);
            } else {
                assert!(
                    !c.inside() && (c.law_b0 > c.band.1) == above,
                    "{target} {}: {c:?}",
                    c.v0
                );
            }
        }
    }
}

#[test]
fn badly_scaled_speeds_give_the_same_law() {
    // The same points with v in m/s and with v in km/s (as if a user forgot units):
    // the internal basis u = (v - c)/h makes both fits the same law.
    let si = points(&SPEEDS, |v| {
        0.0019 * (v / 1e3).powi(4) - 0.0373 * (v / 1e3).powi(3) + 0.2860 * (v / 1e3).powi(2) - 1.0059 * v / 1e3 + 1.8603
    });
    let km: Vec<B0Point> = si
        .iter()
        .map(|p| B0Point {
            v0: p.v0 / 1e3,
            ..p.clone()
        })
        .collect();
    for form in [LawForm::Polynomial(1), LawForm::Polynomial(2), LawForm::Polynomial(4)] {
        let a = fit_law(&si, form, 0.95).unwrap();
        let b = fit_law(&km, form, 0.95).unwrap();
        for &v in &SPEEDS {
            assert!((a.eval(v) - b.eval(v / 1e3)).abs() < 1e-10, "{form:?} at {v}");
            assert!((a.se(v) - b.se(v / 1e3)).abs() < 1e-10);
        }
        assert!(a.condition < 100.0, "{form:?}: condition {}", a.condition);
    }
}

#[test]
fn a_quartic_through_nine_points_works() {
    let p = points(&SPEEDS, |v| 1.8603 - 1.0059 * v / 1e3 + 0.2860 * (v / 1e3).powi(2));
    let f = fit_law(&p, LawForm::Polynomial(4), 0.95).unwrap();
    assert_eq!((f.n, f.dof), (9, 4));
    assert!(f
        .intervals
        .iter()
        .all(|(lo, hi)| lo < hi && lo.is_finite() && hi.is_finite()));
    // Outside the fitted range the law says so.
    assert!(f.extrapolates(3000.0) && !f.extrapolates(1000.0));
}

#[test]
fn too_high_a_degree_is_refused_clearly() {
    let p = points(&SPEEDS, |v| 1.0 - v / 1e4);
    let e = fit_law(&p, LawForm::Polynomial(8), 0.95).unwrap_err().to_string();
    assert!(e.contains("poly8") && e.contains("10 are needed, got 9"), "{e}");
    let e = fit_law(&p, LawForm::Polynomial(9), 0.95).unwrap_err().to_string();
    assert!(e.contains("distinct impact speeds: 10 are needed, got 9"), "{e}");
}

#[test]
fn one_shot_or_two_identical_shots_give_an_error_not_a_fake_interval() {
    let one = vec![B0Point {
        shot_id: "a".into(),
        v0: 1000.0,
        b0: 1.1,
        se: Some(0.01),
    }];
    assert!(matches!(
        fit_law(&one, LawForm::Constant, 0.95),
        Err(FitError::TooLittleData { .. })
    ));
    let two = vec![
        one[0].clone(),
        B0Point {
            shot_id: "b".into(),
            ..one[0].clone()
        },
    ];
    let e = fit_law(&two, LawForm::Constant, 0.95).unwrap_err();
    assert!(matches!(e, FitError::Degenerate(_)), "{e}");
    assert!(e.to_string().contains("no honest interval"));
    let e = fit_law(&two, LawForm::Polynomial(1), 0.95).unwrap_err().to_string();
    assert!(e.contains("distinct impact speeds: 2 are needed, got 1"), "{e}");
}

#[test]
fn bounded_form_tends_to_one_half_and_is_refused_below_it() {
    let p = points(&SPEEDS, |v| 0.5 + 2.7 * (-v / 720.0).exp());
    let f = fit_law(&p, LawForm::Bounded, 0.95).unwrap();
    assert!((f.parameters[1] - 720.0).abs() < 0.2 * 720.0, "{:?}", f.parameters);
    assert!((f.eval(1e6) - 0.5).abs() < 1e-12);
    let low = points(&SPEEDS, |_| 0.3);
    assert!(fit_law(&low, LawForm::Bounded, 0.95).is_err());
}

#[test]
fn forms_are_compared_and_the_simpler_wins_a_tie() {
    // Exactly linear data with small scatter: linear should be recommended over poly2-4.
    let p = points(&SPEEDS, |v| 1.2854 - 0.1971 * v / 1e3);
    let c = penfit::fit::compare_laws(&p, &DEFAULT_FORMS, 0.95);
    let best = c.best().unwrap();
    assert_eq!(best.form, LawForm::Polynomial(1), "{}", c.reason);
    assert!(
        c.scores.iter().all(|s| s.fit.is_ok()),
        "{:?}",
        c.scores.iter().map(|s| &s.fit).collect::<Vec<_>>().len()
    );
}
