//! `penfit mc` as a user runs it.

mod common;

use common::{penfit, repo};

fn mc(extra: &[&str]) -> std::process::Output {
    penfit()
        .args([
            "mc",
            "--target",
            "aluminium-1",
            "--speeds",
            "0.5,1.5km/s",
            "--mass",
            "normal(3.6g, 0.02g)",
            "--diameter",
            "6.4mm",
        ])
        .args(["--v0", "normal(0m/s, 10m/s)", "--samples", "8192", "--quiet"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn json_bands_with_mc_errors_and_the_seed() {
    let out = mc(&["--b0", "quartic", "--json", "--seed", "5"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "no progress bar without a terminal");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["seed"], 5);
    let b = &v["bands"][0];
    let edges = b["depth_mm"].as_array().unwrap();
    assert_eq!(edges.len(), 3);
    // Table 3 at 0.5 km/s: 7.4 mm nominal; the median sits there.
    assert!((edges[1]["value"].as_f64().unwrap() - 7.38).abs() < 0.05, "{b}");
    assert!(edges[0]["mc_se"].as_f64().unwrap() > 0.0);
    assert_eq!(b["delta_method_agrees"], true);
}

#[test]
fn thread_count_does_not_change_the_numbers() {
    let a = mc(&["--b0", "quartic", "--json", "--threads", "1"]);
    let b = mc(&["--b0", "quartic", "--json", "--threads", "2"]);
    assert!(a.status.success() && b.status.success());
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn a_saved_fit_and_sobol_indices() {
    let fit = repo("fits/aluminium-1-b0.toml");
    let out = mc(&[
        "--b0",
        fit.to_str().unwrap(),
        "--sobol",
        "2000",
        "--yield-stress",
        "lognormal(0.4GPa, 0.05)",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Sobol indices of Lf") && text.contains("Y0 "), "{text}");
}

#[test]
fn bad_distributions_are_clear_errors() {
    let out = mc(&["--b0", "quartic", "--friction", "uniform(0.2, 0.1)"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--friction"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = mc(&["--b0", "quartic", "--yield-stress", "gamma(1GPa, 2)"]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("is not normal, lognormal, uniform, truncnormal or triangular")
    );
}

#[test]
fn sample_counts_that_cannot_give_a_band_are_refused_before_any_work() {
    for (extra, expect) in [
        (
            vec!["--samples", "0"],
            "--samples: expected at least 1 sample per speed",
        ),
        (vec!["--sobol", "1"], "--sobol: expected at least 2 base samples"),
        (vec!["--sobol", "0"], "--sobol: expected at least 2 base samples"),
        (
            vec!["--percentiles", "0,50"],
            "--percentiles: 0 is not a percentile strictly between 0 and 100",
        ),
    ] {
        let out = penfit()
            .args([
                "mc",
                "--target",
                "aluminium-1",
                "--speeds",
                "1km/s",
                "--diameter",
                "6.4mm",
            ])
            .args(["--mass", "normal(3.6g, 0.05g)", "--b0", "quartic", "--quiet"])
            .args(&extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(expect), "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?}: printed before refusing");
    }
}
