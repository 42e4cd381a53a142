//! `penfit report FILES --target T --config C`: the report on data that are
//! not shipped, in the units a range engineer writes.

mod common;

use common::penfit;
use std::path::Path;

/// A small data set of its own: synthetic aluminium-1 and -2 shots at
/// speeds and a seed the shipped data do not use.
fn own_data(dir: &Path) -> Vec<std::path::PathBuf> {
    let out = penfit()
        .args([
            "data",
            "synth",
            "--seed",
            "99",
            "--speeds",
            "0.6:2.2:0.4km/s",
            "--samples",
            "60",
            "--out",
        ])
        .arg(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    vec![dir.join("synthetic_shots.csv"), dir.join("synthetic_histories.csv")]
}

fn report(files: &[std::path::PathBuf], out: &Path, extra: &[&str]) -> std::process::Output {
    penfit()
        .arg("report")
        .args(files)
        .arg("--out")
        .arg(out)
        .args(["--samples", "2048"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_report_on_the_users_own_data_has_every_section_the_data_allow() {
    let dir = tempfile::tempdir().unwrap();
    let files = own_data(dir.path());
    let config = dir.path().join("report.toml");
    // A 55 gr, 0.224 in flat-nosed projectile from 2000 to 6500 ft/s.
    std::fs::write(
        &config,
        "seed = 5\n[[projectile]]\nname = \"55 gr flat\"\nmass_gr = 55\ndiameter_in = 0.224\nnose = \"flat\"\nspeeds_ft_s = [2000, 6500]\n",
    )
    .unwrap();
    let out_dir = dir.path().join("reports");
    let out = report(
        &files,
        &out_dir,
        &["--target", "aluminium-1", "--config", config.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(out_dir.join("aluminium-1-report.md")).unwrap();
    let html = std::fs::read_to_string(out_dir.join("aluminium-1-report.html")).unwrap();
    for heading in [
        "## The data: aluminium-1",
        "## b0 per shot and across speeds: aluminium-1",
        "## Final depth with confidence and prediction bands",
        "## Depth-time fits and their residuals",
        "## Coverage on shots the fit did not see",
        "## Speed against error",
        "## Provenance and notes",
    ] {
        assert!(md.contains(heading), "{heading} missing");
    }
    // Per-shot b0 for all five shots, the constant against the
    // velocity-dependent laws, both bands named, the config's projectile
    // and seed, and every input file's hash.
    assert_eq!(md.matches("| syn-aluminium-1-v").count(), 2 * 5, "data and b0 tables");
    assert!(md.contains("Constant against velocity-dependent"));
    assert!(md.contains("95% confidence band") && md.contains("95% prediction band"));
    assert!(md.contains("55 gr flat: no shot in the data was fired with this projectile"));
    assert!(md.contains("Monte Carlo seed 5; 2048 samples per speed"));
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert!(
            md.contains(&sha256_hex(&bytes)),
            "{} not in the provenance",
            f.display()
        );
    }
    // Self-contained HTML with every plot inline, each written beside it.
    assert!(!html.contains("https://") && !html.contains("<script"));
    let plots = md.matches("](plots/aluminium-1-").count();
    assert_eq!(html.matches("<svg").count(), plots);
    assert!(plots >= 6, "{plots} plots");
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let name = line.split("](").nth(1).unwrap().trim_end_matches(')');
        assert!(out_dir.join(name).is_file(), "{name}");
    }
    // The band plot runs over the config's speeds: 2000 ft/s = 0.6096 km/s.
    let bands = std::fs::read_to_string(out_dir.join("plots/aluminium-1-lf-bands-1.svg")).unwrap();
    assert!(bands.contains("Final depth, 55 gr flat") && bands.contains("impact speed v0 (km/s)"));
}

#[test]
fn a_report_on_the_users_data_refuses_what_it_cannot_make_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let files = own_data(dir.path());
    let out_dir = dir.path().join("reports");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[projectile]]\nmass = 3.6\ndiameter_mm = 6.4\n").unwrap();
    for (extra, want) in [
        (
            vec![],
            "--target: the data hold shots on 2 targets (aluminium-1, aluminium-2); name one of them",
        ),
        (
            vec!["--target", "steel"],
            "--target: no shot in the data is on target 'steel'",
        ),
        (
            vec!["--target", "aluminium-1", "--config", bad.to_str().unwrap()],
            "bad.toml: [[projectile]] 1 key 'mass': expected a unit of mass in the key name",
        ),
    ] {
        let out = report(&files, &out_dir, &extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!out_dir.exists(), "{extra:?}: wrote output");
    }
    let out = penfit().args(["report", "--target", "aluminium-1"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--target and --config are for a report on your own FILES"));
}

/// SHA-256 of `bytes` in hex.
fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}
