//! Recovery and coverage on synthetic data with a known truth.
//!
//! The nominal 95% intervals must cover the truth in 93-97% of 1000 seeded
//! replicates (binomial sd 0.7%, so the window is about +-3 sd), for the
//! per-shot b0 and for the law's coefficients.

use penfit::b0::LawLibrary;
use penfit::data::synth::{generate, SynthSpec};
use penfit::fit::{fit_law, fit_shot, B0Point, LawForm, ShotFitOptions};
use penfit::nose::{Flat, Nose};
use penfit::{Projectile, TargetLibrary};

const REPLICATES: u64 = 1000;

fn spec(target: &str, law: &str, speeds: Vec<f64>, samples: usize, seed: u64) -> SynthSpec {
    let t = TargetLibrary::shipped().get(target).unwrap().clone();
    let law = LawLibrary::shipped().resolve(law, Some(target)).unwrap();
    SynthSpec {
        targets: vec![(t, law)],
        projectile: Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap(),
        speeds,
        depth_noise: 0.05e-3,
        time_resolution: 0.1e-6,
        samples,
        seed,
    }
}

#[test]
fn per_shot_b0_is_recovered_and_its_interval_covers_95_percent() {
    let mut covered = 0;
    let mut mean_err = 0.0;
    for seed in 0..REPLICATES {
        let (data, truth) = generate(&spec("aluminium-1", "quartic", vec![1500.0], 100, seed)).unwrap();
        let f = fit_shot(&data.shots[0], &ShotFitOptions::default()).unwrap();
        let b0 = truth.target[0].shots[0].b0;
        let (lo, hi) = f.b0.best_interval();
        covered += (lo <= b0 && b0 <= hi) as u32;
        mean_err += (f.b0.value - b0) / f.b0.se;
    }
    let rate = covered as f64 / REPLICATES as f64;
    eprintln!("per-shot b0 coverage: {rate}");
    assert!((0.93..=0.97).contains(&rate), "coverage {rate}");
    // Unbiased: the mean standardised error is within 3 sd of 0.
    let z = mean_err / REPLICATES as f64 * (REPLICATES as f64).sqrt();
    assert!(z.abs() < 3.0, "bias z = {z}");
}

#[test]
fn b0_and_a0_together_are_recovered() {
    // A0 of aluminium-1 (Bishop) is 3.6339; the history runs to the stop.
    let (data, truth) = generate(&spec("aluminium-1", "quartic", vec![1000.0], 400, 7)).unwrap();
    let f = fit_shot(
        &data.shots[0],
        &ShotFitOptions {
            fit_a0: true,
            ..Default::default()
        },
    )
    .unwrap();
    let a0 = f.a0.unwrap();
    assert!((a0.value - 3.6339).abs() < 3.0 * a0.se, "A0 {} +- {}", a0.value, a0.se);
    let b0 = truth.target[0].shots[0].b0;
    assert!(
        (f.b0.value - b0).abs() < 3.0 * f.b0.se,
        "b0 {} +- {} vs {b0}",
        f.b0.value,
        f.b0.se
    );
    assert!(f.correlation.unwrap().abs() < 0.995);
    assert!(
        f.warnings.iter().all(|w| !w.contains("not identifiable")),
        "{:?}",
        f.warnings
    );
}

#[test]
fn a_history_that_ends_early_warns_that_a0_is_not_identifiable() {
    let (mut data, _) = generate(&spec("aluminium-1", "quartic", vec![2000.0], 400, 3)).unwrap();
    let h = data.shots[0].history.as_mut().unwrap();
    // Keep the first 15% of the samples: the projectile has barely slowed.
    let keep = h.len() * 15 / 100;
    h.time.truncate(keep);
    h.depth.truncate(keep);
    let f = fit_shot(
        &data.shots[0],
        &ShotFitOptions {
            fit_a0: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        f.warnings
            .iter()
            .any(|w| w.contains("A0 is not identifiable from this history: it ends before the projectile slows down")),
        "{:?}",
        f.warnings
    );
}

#[test]
fn law_coefficients_are_recovered_and_cover_95_percent() {
    // Truth: Shaw's (2012) linear law for 0.4 GPa, b0 = 1.2854 - 0.1971 v (km/s).
    let speeds: Vec<f64> = (0..9).map(|i| 500.0 + 250.0 * i as f64).collect();
    let truth = |v: f64| 1.2854 - 0.1971 * v / 1e3;
    let mut covered = [0u32; 2];
    for seed in 0..REPLICATES {
        let (data, _) = generate(&spec("aluminium-1", "linear", speeds.clone(), 40, 10_000 + seed)).unwrap();
        let points: Vec<B0Point> = data
            .shots
            .iter()
            .map(|s| {
                let f = fit_shot(
                    s,
                    &ShotFitOptions {
                        profile: false,
                        ..Default::default()
                    },
                )
                .unwrap();
                B0Point {
                    shot_id: f.shot_id,
                    v0: f.v0,
                    b0: f.b0.value,
                    se: Some(f.b0.se),
                }
            })
            .collect();
        let fit = fit_law(&points, LawForm::Polynomial(1), 0.95).unwrap();
        // In the fit's basis u = (v - c)/h: c0 = b0(c), c1 = slope * h.
        let true_c = [truth(fit.center), -0.1971 / 1e3 * fit.scale];
        for j in 0..2 {
            let (lo, hi) = fit.intervals[j];
            covered[j] += (lo <= true_c[j] && true_c[j] <= hi) as u32;
        }
    }
    for (j, c) in covered.iter().enumerate() {
        let rate = *c as f64 / REPLICATES as f64;
        eprintln!("law coefficient c{j} coverage: {rate}");
        assert!((0.93..=0.97).contains(&rate), "coefficient c{j}: coverage {rate}");
    }
}

#[test]
fn velocity_time_and_combined_histories_recover_b0() {
    // Add a velocity record (model + N(0, 2 m/s)) to a synthetic depth history.
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let (mut data, truth) = generate(&spec("aluminium-1", "quartic", vec![1500.0], 300, 11)).unwrap();
    let b0_true = truth.target[0].shots[0].b0;
    let shot = &mut data.shots[0];
    let t = shot.target.clone();
    let law = LawLibrary::shipped().resolve("quartic", Some("aluminium-1")).unwrap();
    let scene = penfit::PreparedScene::new(penfit::Scene::new(
        t,
        shot.projectile.clone(),
        vec![],
        law,
        penfit::A0Law::Bishop,
    ))
    .unwrap();
    let (motion, _, _) = scene.motion(1500.0).unwrap();
    let h = shot.history.as_mut().unwrap();
    let (f0, penfit::solver::Inertia::Constant(k)) = (motion.strength_force(), motion.inertia()) else {
        panic!()
    };
    let exact = penfit::solver::ClosedFormMotion::new(shot.projectile.mass(), 1500.0, f0, k);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let noise = Normal::new(0.0, 2.0).unwrap();
    h.velocity = Some(
        h.time
            .iter()
            .map(|&t| exact.state(t).1 + noise.sample(&mut rng))
            .collect(),
    );
    for data_kind in [
        penfit::fit::FitData::Velocity,
        penfit::fit::FitData::Depth,
        penfit::fit::FitData::History,
    ] {
        let f = fit_shot(
            &data.shots[0],
            &ShotFitOptions {
                data: data_kind,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            (f.b0.value - b0_true).abs() < 4.0 * f.b0.se,
            "{data_kind:?}: {} +- {} vs {b0_true}",
            f.b0.value,
            f.b0.se
        );
        let expected_n = if data_kind == penfit::fit::FitData::History {
            600
        } else {
            300
        };
        assert_eq!(f.n, expected_n, "{data_kind:?}");
        if data_kind == penfit::fit::FitData::Velocity {
            assert_eq!(f.residual_quantity, penfit::units::Quantity::Velocity);
            assert!(
                (f.residual_rms - 2.0).abs() < 0.3,
                "velocity residual RMS {}",
                f.residual_rms
            );
        }
    }
    // A velocity-only fit of a history without velocity is a clear error.
    let (plain, _) = generate(&spec("aluminium-1", "quartic", vec![1500.0], 50, 1)).unwrap();
    let e = fit_shot(
        &plain.shots[0],
        &ShotFitOptions {
            data: penfit::fit::FitData::Velocity,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no velocity history"), "{e}");
}
