//! `penfit fit` and `penfit refit` run as a user runs them, and the artifacts.

mod common;

use common::{penfit, repo};

#[test]
fn refit_writes_an_artifact_and_a_report_and_never_overwrites_silently() {
    let dir = tempfile::tempdir().unwrap();
    let (fits, reports) = (dir.path().join("fits"), dir.path().join("reports"));
    let run = |extra: &[&str]| {
        penfit()
            .arg("refit")
            .arg(repo("data/synthetic/synthetic_shots.csv"))
            .arg(repo("data/synthetic/synthetic_histories.csv"))
            .args(["--target", "aluminium-1", "--fits"])
            .arg(&fits)
            .arg("--reports")
            .arg(&reports)
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("target aluminium-1: 9 shot(s) fitted") && text.contains("recommended:"),
        "{text}"
    );
    let artifact = fits.join("aluminium-1-b0.toml");
    let saved = std::fs::read_to_string(&artifact).unwrap();
    // Provenance: the data files' SHA-256.
    let bytes = std::fs::read(repo("data/synthetic/synthetic_histories.csv")).unwrap();
    let sha: String = {
        use sha2::Digest;
        sha2::Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    };
    assert!(saved.contains(&sha), "provenance hash missing");
    assert!(saved.contains("penfit_version") && saved.contains("covariance") && saved.contains("valid_range_m_s"));
    assert!(reports.join("aluminium-1-b0-refit.md").exists());
    // Again without --force: refused, artifact untouched.
    let again = run(&[]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists; pass --force"));
    assert_eq!(std::fs::read_to_string(&artifact).unwrap(), saved);
    assert!(run(&["--force"]).status.success());
    // predict loads the artifact by path.
    let p = penfit()
        .args([
            "predict",
            "--target",
            "aluminium-1",
            "--mass",
            "3.6g",
            "--diameter",
            "6.4mm",
            "--speed",
            "1km/s",
            "--json",
            "--b0",
        ])
        .arg(&artifact)
        .output()
        .unwrap();
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    let v: serde_json::Value = serde_json::from_slice(&p.stdout).unwrap();
    assert_eq!(v["b0_law"], "aluminium-1-b0");
    // The synthetic truth (quartic) gives 20.90 mm at 1 km/s; the refit law agrees closely.
    assert!(
        (v["predictions"][0]["depth_mm"].as_f64().unwrap() - 20.90).abs() < 0.2,
        "{v}"
    );
}

#[test]
fn fit_shots_prints_each_shot() {
    let out = penfit()
        .args(["fit", "shots"])
        .arg(repo("data/shaw2012/flat_sph_shots.csv"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().filter(|l| l.starts_with("shaw-")).count(), 18, "{text}");
    assert!(text.contains("final observations"));
}

#[test]
fn fit_law_needs_a_target_when_the_data_hold_two() {
    let out = penfit()
        .args(["fit", "law", "--dry-run"])
        .arg(repo("data/shaw2012/flat_sph_shots.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("choose one with --target"));
}

#[test]
fn bad_data_stop_the_fit_with_the_problems_listed() {
    let out = penfit()
        .args(["fit", "shots"])
        .arg(repo("tests/data/bad/negative_mass.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("negative_mass.csv: row 3, column 'mass_g'"), "{err}");
}
