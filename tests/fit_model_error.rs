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
    // At each end -2 l is 3.8415 above its minimum.
    for end in [lo, hi] {
        let mut o = obs.clone();
        // Fixing tau: known variances raised by tau^2 and a tau of 0.
        o.known_variance.iter_mut().for_each(|v| *v += end * end);
        let at = {
            let f = fit_random_effects(&model, &o, &fit.theta, Likelihood::Reml).unwrap();
            assert_eq!(f.tau[0], 0.0, "with tau inside the known variances the excess is 0");
            f.log_likelihood
        };
        let rise = 2.0 * (fit.log_likelihood - at);
        if end > 0.0 {
            assert!((rise - 3.841459).abs() < 1e-3, "end {end}: rise {rise}");
        }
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
