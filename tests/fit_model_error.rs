//! The random-effects fit against an independent reference, and the depth-space
//! law's model error on synthetic shots with a known model error.

use nalgebra::DMatrix;
use penfit::fit::random_effects::{fit_random_effects, tau_interval, Likelihood, LinearMean, Observations};

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/random_effects_reml.json"
    ))
    .expect("the reference file ships with the tests");
    serde_json::from_str(&text).expect("valid JSON")
}

fn problem(r: &serde_json::Value) -> (LinearMean, Observations) {
    let data = r["data"].as_array().unwrap();
    let x = DMatrix::from_fn(
        data.len(),
        2,
        |i, j| if j == 0 { 1.0 } else { data[i]["x"].as_f64().unwrap() },
    );
    let obs = Observations {
        y: data.iter().map(|d| d["y"].as_f64().unwrap()).collect(),
        known_variance: data.iter().map(|d| d["v"].as_f64().unwrap()).collect(),
        group: vec![0; data.len()],
        groups: 1,
    };
    (LinearMean::new(x).unwrap(), obs)
}

/// tests/reference/random_effects_reml.py: REML and ML by Fisher scoring on tau^2,
/// cross-checked there by a golden-section search.
#[test]
fn reml_and_ml_match_the_independent_reference() {
    let r = reference();
    let (model, obs) = problem(&r);
    for (key, likelihood) in [("reml", Likelihood::Reml), ("ml", Likelihood::Ml)] {
        let fit = fit_random_effects(&model, &obs, &[1.0, 0.0], likelihood).unwrap();
        let want = &r[key];
        let tau2 = want["tau2"].as_f64().unwrap();
        assert!(
            (fit.tau[0].powi(2) / tau2 - 1.0).abs() < 1e-5,
            "{key}: tau^2 {} vs {tau2}",
            fit.tau[0].powi(2)
        );
        for j in 0..2 {
            let b = want["beta"][j].as_f64().unwrap();
            let se = want["se"][j].as_f64().unwrap();
            assert!(
                (fit.theta[j] - b).abs() < 1e-6,
                "{key}: beta{j} {} vs {b}",
                fit.theta[j]
            );
            assert!((fit.covariance[(j, j)].sqrt() / se - 1.0).abs() < 1e-5, "{key}: se{j}");
        }
        let ll = want["log_likelihood"].as_f64().unwrap();
        assert!(
            (fit.log_likelihood - ll).abs() < 1e-7,
            "{key}: log-likelihood {} vs {ll}",
            fit.log_likelihood
        );
    }
}

#[test]
fn the_tau_interval_brackets_the_estimate_where_the_profile_rises_by_the_chi2_quantile() {
    let r = reference();
    let (model, obs) = problem(&r);
    let fit = fit_random_effects(&model, &obs, &[1.0, 0.0], Likelihood::Reml).unwrap();
    let (lo, hi) = tau_interval(&model, &obs, &fit, 0, 0.95).unwrap();
    assert!(lo < fit.tau[0] && fit.tau[0] < hi, "{lo} < {} < {hi}", fit.tau[0]);
    // At each end the REML -2 l (computed here by generalised least squares)
    // is 3.8415 above its value at the estimate.
    let m2l = |tau: f64| {
        let n = obs.y.len();
        let x = DMatrix::from_fn(n, 2, |i, j| {
            if j == 0 {
                1.0
            } else {
                r["data"][i]["x"].as_f64().unwrap()
            }
        });
        let w: Vec<f64> = obs.known_variance.iter().map(|v| 1.0 / (v + tau * tau)).collect();
        let xtwx = DMatrix::from_fn(2, 2, |a, b| (0..n).map(|i| w[i] * x[(i, a)] * x[(i, b)]).sum::<f64>());
        let xtwy = nalgebra::DVector::from_fn(2, |a, _| (0..n).map(|i| w[i] * x[(i, a)] * obs.y[i]).sum::<f64>());
        let beta = xtwx.clone().lu().solve(&xtwy).unwrap();
        let chi2: f64 = (0..n)
            .map(|i| w[i] * (obs.y[i] - beta[0] - beta[1] * x[(i, 1)]).powi(2))
            .sum();
        -w.iter().map(|x| x.ln()).sum::<f64>() + chi2 + xtwx.determinant().ln()
    };
    let at_hat = m2l(fit.tau[0]);
    for end in [lo, hi] {
        let rise = m2l(end) - at_hat;
        assert!((rise - 3.841459).abs() < 1e-4, "end {end}: rise {rise}");
    }
}

#[test]
fn consistent_data_give_a_tau_of_exactly_zero() {
    let r = reference();
    let (model, mut obs) = problem(&r);
    // Five times the known variance: the scatter is then inside it.
    obs.known_variance.iter_mut().for_each(|v| *v *= 5.0);
    let fit = fit_random_effects(&model, &obs, &[1.0, 0.0], Likelihood::Reml).unwrap();
    assert_eq!(fit.tau[0], 0.0);
    let (lo, hi) = tau_interval(&model, &obs, &fit, 0, 0.95).unwrap();
    assert_eq!(lo, 0.0);
    assert!(hi > 0.0 && hi.is_finite());
}

#[test]
fn too_few_observations_are_an_error_not_a_fake_interval() {
    let model = LinearMean::new(DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 1.0])).unwrap();
    let obs = Observations {
        y: vec![1.0, 2.0],
        known_variance: vec![0.01, 0.01],
        group: vec![0, 0],
        groups: 1,
    };
    let e = fit_random_effects(&model, &obs, &[0.0, 0.0], Likelihood::Reml).unwrap_err();
    assert!(e.to_string().contains("are needed, got 2"), "{e}");
}

use penfit::fit::selection_study::synthetic_observation;
use penfit::fit::{fit_depth_law, DepthLawOptions, DepthObservation, LawForm};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// A flat 3.6 g, 6.4 mm projectile into aluminium-1 (Bishop A0 Y0 = 1.4535 GPa,
/// Shaw 2012 Table 2), at `v0`, with depth `depth`.
fn flat_al1(id: usize, v0: f64, depth: f64, sd_rel: f64) -> DepthObservation {
    let mut o = synthetic_observation(format!("s{id}"), v0, 1.0);
    o.depth = depth;
    o.depth_sd = depth * sd_rel;
    o
}

/// Shaw's linear law for aluminium-1 (Shaw 2012, section 4): b0 = -0.1971 v + 1.2854, v in km/s.
fn shaw_linear(v0: f64) -> f64 {
    -0.1971 * v0 / 1e3 + 1.2854
}

/// Draws a shot from the linear law with model error `tau` in ln Lf and a
/// measurement error of `sd_rel`.
fn draw(rng: &mut impl Rng, id: usize, v0: f64, tau: f64, sd_rel: f64) -> DepthObservation {
    let mut o = flat_al1(id, v0, 1.0, sd_rel);
    let (ln_l, _) = o.ln_depth_and_slope(shaw_linear(v0), 0.0);
    let z: f64 = StandardNormal.sample(rng);
    let e: f64 = StandardNormal.sample(rng);
    o.depth = (ln_l + tau * z + sd_rel * e).exp();
    o.depth_sd = o.depth * sd_rel;
    o
}

/// 1000 seeded replicates of 20 shots with a known model error of 0.05 in
/// ln Lf: the 95% prediction bands of new shots cover 93-97% of them, and
/// tau is recovered within 10% on average.
#[test]
fn prediction_bands_hold_their_coverage_and_tau_is_recovered() {
    let (tau, sd_rel, reps, fresh) = (0.05, 0.005, 1000, 5);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(20120322);
    let (mut inside, mut total, mut tau_sum) = (0usize, 0usize, 0.0);
    for _ in 0..reps {
        let shots: Vec<_> = (0..20)
            .map(|i| draw(&mut rng, i, 500.0 + 2000.0 * i as f64 / 19.0, tau, sd_rel))
            .collect();
        let fit = fit_depth_law(&shots, LawForm::Polynomial(1), &DepthLawOptions::default()).unwrap();
        tau_sum += fit.model_error[0].tau;
        for k in 0..fresh {
            let v0 = rng.random_range(500.0..2500.0);
            let o = draw(&mut rng, 100 + k, v0, tau, sd_rel);
            let (lo, hi) = fit.predict(&o).unwrap().band(0.95, true);
            inside += usize::from(o.depth >= lo && o.depth <= hi);
            total += 1;
        }
    }
    let coverage = inside as f64 / total as f64;
    assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
    let mean_tau = tau_sum / reps as f64;
    assert!((mean_tau / tau - 1.0).abs() <= 0.10, "mean tau {mean_tau}");
}

#[test]
fn a_confidence_band_is_narrower_than_the_prediction_band_and_both_contain_the_median() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let shots: Vec<_> = (0..12)
        .map(|i| draw(&mut rng, i, 500.0 + 150.0 * i as f64, 0.05, 0.005))
        .collect();
    let fit = fit_depth_law(&shots, LawForm::Polynomial(1), &DepthLawOptions::default()).unwrap();
    let p = fit.predict(&flat_al1(99, 1000.0, 0.02, 0.005)).unwrap();
    let (cl, ch) = p.band(0.95, false);
    let (pl, ph) = p.band(0.95, true);
    assert!(pl < cl && cl < p.median && p.median < ch && ch < ph);
    // The prediction sd holds tau: sqrt(conf^2 + tau^2 + own^2).
    let tau = fit.model_error[0].tau;
    let want = (p.sd_confidence.powi(2) + tau * tau + 0.005f64.powi(2)).sqrt();
    assert!((p.sd_prediction / want - 1.0).abs() < 1e-12);
    // A PIT value at the median is one half.
    assert!((p.cdf(p.median) - 0.5).abs() < 1e-12);
}

#[test]
fn an_unreachable_depth_is_left_out_of_the_law_with_a_warning() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let mut shots: Vec<_> = (0..8)
        .map(|i| draw(&mut rng, i, 500.0 + 200.0 * i as f64, 0.03, 0.005))
        .collect();
    let mut deep = flat_al1(50, 600.0, 1.0, 0.005);
    deep.depth = deep.strength_only_depth() * 1.2;
    shots.push(deep);
    let fit = fit_depth_law(&shots, LawForm::Constant, &DepthLawOptions::default()).unwrap();
    assert_eq!(fit.observations.len(), 8);
    assert_eq!(fit.unreachable.len(), 1);
    assert!(fit
        .law
        .warnings
        .iter()
        .any(|w| w.contains("s50") && w.contains("no b0 >= 0")));
}

/// A depth implied by a history fit is the closed form at the fitted b0, and
/// its standard deviation is that b0's standard error carried through
/// dLf/db0 (the delta method), checked against a central difference.
#[test]
fn a_history_fits_depth_carries_its_b0_standard_error() {
    use penfit::fit::{fit_shot, DepthObservation, ShotFitOptions};
    let files = [
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/synthetic/synthetic_shots.csv"),
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/synthetic/synthetic_histories.csv"),
    ];
    let (data, _) = penfit::data::load(&files, &penfit::data::LoadOptions::default()).unwrap();
    for shot in data.shots.iter().step_by(5) {
        let fit = fit_shot(shot, &ShotFitOptions::default()).unwrap();
        let o = DepthObservation::from_history_fit(shot, &fit, penfit::A0Law::Bishop).unwrap();
        let (b0, se) = (fit.b0.value, fit.b0.se);
        let lf = |b: f64| o.ln_depth_and_slope(b, 0.0).0.exp();
        assert!((o.depth / lf(b0) - 1.0).abs() < 1e-12, "{}", shot.id);
        let h = 1e-5 * b0;
        let carried = (lf(b0 + h) - lf(b0 - h)) / (2.0 * h) * se;
        assert!(se > 0.0 && o.depth_sd > 0.0, "{}", shot.id);
        assert!(
            (o.depth_sd / carried.abs() - 1.0).abs() < 1e-6,
            "{}: sd {} against {carried}",
            shot.id,
            o.depth_sd
        );
    }
}
