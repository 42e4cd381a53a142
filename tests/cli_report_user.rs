//! `penfit report FILES --target T --config C`: the report on data that are
//! not shipped, in the units a range engineer writes.

mod common;

use common::penfit;
use std::path::Path;

/// A small data set of its own: synthetic aluminium-1 and -2 shots at
/// speeds and a seed the shipped data do not use.
fn own_data(dir: &Path) -> Vec<std::path::PathBuf> {
    common::synthetic_data(dir, &["--seed", "99", "--speeds", "0.6:2.2:0.4km/s", "--samples", "60"])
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
    assert!(!md.contains("as given"), "metric units need no second column");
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
    assert!(String::from_utf8_lossy(&out.stderr).contains("--target and --targets are for a report on your own FILES"));
}

/// SHA-256 of `bytes` in hex.
fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The config of the imperial report: one projectile in grains and inches
/// with a scattered mass, a speed scatter, and two published laws.
const IMPERIAL_CONFIG: &str = r#"seed = 11
compare = ["forrestal1988", "masri-durban"]

[scatter]
v0_scatter = "normal(0ft/s, 30ft/s)"
yield_stress = "normal(58ksi, 1.5ksi)"

[[projectile]]
name = "55.6 gr flat"
mass = "normal(55.556gr, 0.3gr)"
diameter_in = 0.25197
nose = "flat"
speeds_ft_s = [1800, 7500]
"#;

/// Every shot's b0 and its standard error, and the calibrated law, as fitted
/// from `files` on my-alloy.
fn fits(files: &[std::path::PathBuf], targets: &Path) -> (Vec<(String, f64, f64)>, Vec<f64>, f64) {
    use penfit::fit::{calibrate, observations, refit, DepthLawOptions, SelectionRule, ShotFitOptions, DEFAULT_FORMS};
    let mut options = penfit::data::LoadOptions::default();
    options
        .targets
        .extend(penfit::TargetLibrary::from_file(targets).unwrap());
    let (set, problems) = penfit::data::load(files, &options).unwrap();
    assert!(problems.iter().all(|p| p.severity != penfit::data::Severity::Error));
    let r = refit(&set, Some("my-alloy"), &ShotFitOptions::default(), &DEFAULT_FORMS).unwrap();
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    let shots: Vec<_> = set.shots.iter().collect();
    let (obs, _) = observations(&shots, &r.shots, penfit::A0Law::Bishop);
    let cal = calibrate(
        &obs,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::DEFAULT,
    );
    let best = cal.best().unwrap();
    let per_shot = r
        .shots
        .iter()
        .map(|f| (f.shot_id.clone(), f.b0.value, f.b0.se))
        .collect();
    (per_shot, best.fit.theta.clone(), best.model_error[0].tau)
}

#[test]
fn the_same_shots_in_si_and_in_imperial_units_give_the_same_fits() {
    let dir = tempfile::tempdir().unwrap();
    let data = common::own_target_data(dir.path());
    let (si, si_law, si_tau) = fits(&data.si, &data.targets_si);
    let (imperial, imperial_law, imperial_tau) = fits(&data.imperial, &data.targets_imperial);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    assert_eq!(si.len(), 9);
    for ((id, b0, se), (id2, b0_2, se_2)) in si.iter().zip(&imperial) {
        assert_eq!(id, id2);
        assert!(
            close(*b0, *b0_2) && close(*se, *se_2),
            "{id}: {b0} {se} against {b0_2} {se_2}"
        );
    }
    assert_eq!(si_law.len(), imperial_law.len());
    for (a, b) in si_law.iter().zip(&imperial_law) {
        assert!(close(*a, *b), "law {si_law:?} against {imperial_law:?}");
    }
    assert!(close(si_tau, imperial_tau) || (si_tau - imperial_tau).abs() < 1e-12);
}

#[test]
fn a_report_on_a_target_of_its_own_in_imperial_units() {
    let dir = tempfile::tempdir().unwrap();
    let data = common::own_target_data(dir.path());
    let config = dir.path().join("report.toml");
    std::fs::write(&config, IMPERIAL_CONFIG).unwrap();
    let out_dir = dir.path().join("reports");
    let targets = data.targets_imperial.to_str().unwrap();
    let out = report(
        &data.imperial,
        &out_dir,
        &["--targets", targets, "--config", config.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(out_dir.join("my-alloy-report.md")).unwrap();
    assert!(
        md.contains("9 shots on my-alloy from 2 file(s): 5 with a depth-time history, 9 with a measured final depth.")
    );
    // SI, and beside it the unit the shots table gave where that is not metric.
    let header = md.lines().find(|l| l.starts_with("| shot | source |")).unwrap();
    for column in [
        "mass (g) | mass (gr, as given)",
        "D0 (mm) | D0 (in, as given)",
        "v0 (km/s) | v0 (ft/s, as given)",
        "Lf (mm) | Lf (in, as given)",
    ] {
        assert!(header.contains(column), "{column} not in {header}");
    }
    let first = md.lines().find(|l| l.contains("| syn-aluminium-1-v0600 |")).unwrap();
    assert!(first.contains("| 0.600 | 1968.5 |"), "600 m/s is 1968.5 ft/s: {first}");
    // The histories section draws exactly the shots that have one.
    let histories = md
        .split("## Depth-time fits")
        .nth(1)
        .unwrap()
        .split("\n## ")
        .next()
        .unwrap();
    assert!(histories.contains("5 histories"), "{histories}");
    // The bands: the config's projectile and scatter, the compared laws.
    let bands = md
        .split("## Final depth with")
        .nth(1)
        .unwrap()
        .split("\n## ")
        .next()
        .unwrap();
    assert!(bands.contains("55.6 gr flat: drawn in the prediction band: mass = normal(55.556gr, 0.3gr)."));
    assert!(bands.contains("v0_scatter = normal(0ft/s, 30ft/s); yield_stress = normal(58ksi, 1.5ksi)"));
    for model in [
        "(calibrated here, in-sample) | 9 |",
        "| forrestal1988 | 9 |",
        "| masri-durban | 9 |",
    ] {
        assert!(bands.contains(model), "{model} not in\n{bands}");
    }
    // One nose: holding a nose out cannot be done, and the report says so.
    assert!(md.contains("Not held out one nose at a time: the data hold one nose (flat)."));
    let svg = std::fs::read_to_string(out_dir.join("plots/my-alloy-lf-bands-1.svg")).unwrap();
    assert!(svg.contains("forrestal1988") && svg.contains("masri-durban") && svg.contains("95% prediction band"));

    // Without the histories, the depth-time section says why it is absent.
    let out_dir = dir.path().join("reports-no-histories");
    let out = report(&data.imperial[..1], &out_dir, &["--targets", targets]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(out_dir.join("my-alloy-report.md")).unwrap();
    assert!(md.contains("Not made: no shot of the data has a fitted depth-time history."));
    assert!(md.contains("No published model is compared"));
}

/// With many shots, holding each out in turn would refit the chain once per
/// shot: the report holds out ten folds instead, says so, and the page stays
/// small (every history drawn, six to a chart, the fits and residuals thinned).
#[test]
fn a_report_on_many_shots_holds_out_ten_folds_and_stays_small() {
    let dir = tempfile::tempdir().unwrap();
    let files = common::synthetic_data(
        dir.path(),
        &[
            "--seed",
            "7",
            "--speeds",
            "0.5:2.46:0.04km/s",
            "--samples",
            "200",
            "--truth",
            "aluminium-1=quartic-0.4gpa",
        ],
    );
    let out_dir = dir.path().join("reports");
    let out = report(&files, &out_dir, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(out_dir.join("aluminium-1-report.md")).unwrap();
    assert!(md.contains("50 shots on aluminium-1"));
    assert!(
        md.contains("Held out ten folds of shots, every tenth by speed"),
        "folds"
    );
    assert!(md.contains(" of 50 fall inside") && md.contains("--folds 10`"));
    assert!(!md.contains("Held out one shot at a time"));
    // Every history is drawn, six to a chart.
    assert_eq!(md.matches("](plots/aluminium-1-histories-").count(), 9);
    assert!(md.contains("50 histories") && !md.contains("are drawn;"));
    // A quarter of the 5 MB allowed for 200 shots.
    let html = std::fs::metadata(out_dir.join("aluminium-1-report.html"))
        .unwrap()
        .len();
    assert!(html < 1_250_000, "{html} bytes");
}
