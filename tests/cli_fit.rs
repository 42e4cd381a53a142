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
        text.contains("target aluminium-1: 9 shot(s) fitted") && text.contains("chosen:"),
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
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--target: the data hold shots on 2 targets (aluminium-1, aluminium-2); name one of them"),
        "{err}"
    );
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

/// forrestal-ogival-1 (440 m/s, 44 mm) lies beyond the strength term's reach:
/// a clear message with the strength-only depth, and the other 20 shots fit.
#[test]
fn an_unreachable_experiment_is_named_with_its_strength_only_depth() {
    let out = common::penfit()
        .args(["fit", "shots"])
        .arg(common::repo("data/forrestal1988/shots.csv"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        text.lines().filter(|l| l.starts_with("forrestal-")).count(),
        20,
        "{text}"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("forrestal-ogival-1")
            && err.contains("44.0 mm cannot be reached with any b0 >= 0")
            && err.contains("35.5 mm"),
        "{err}"
    );
    assert!(!err.contains("optimiser"), "{err}");
}

/// fit law on final depths saves a law with its model error; mc draws it for
/// a prediction band, which is wider than the confidence band.
#[test]
fn a_law_calibrated_on_experiments_carries_its_model_error_into_mc() {
    let dir = tempfile::tempdir().unwrap();
    let fits = dir.path().join("fits");
    let out = common::penfit()
        .args(["fit", "law"])
        .arg(common::repo("data/forrestal1988/shots.csv"))
        .args(["--target", "aluminium-1", "--name", "forrestal", "--fits"])
        .arg(&fits)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("model error in ln-depth") && text.contains("chosen: bounded"),
        "{text}"
    );
    let saved = std::fs::read_to_string(fits.join("forrestal.toml")).unwrap();
    assert!(
        saved.contains("[model_error]") && saved.contains("form = \"ln-depth\""),
        "{saved}"
    );
    // `penfit mc` for a Forrestal cone at 1 km/s with the saved fit `law`.
    let mc = |law: &str, extra: &[&str]| {
        common::penfit()
            .args(["mc", "--target", "aluminium-1", "--speeds", "1km/s", "--mass", "23.7g"])
            .args(["--diameter", "7.1mm", "--nose", "cone:18.352deg", "--friction", "0.1"])
            .args(["--samples", "20000", "--b0", law])
            .args(extra)
            .arg("--fits")
            .arg(&fits)
            .output()
            .unwrap()
    };
    let band = |kind: &str| {
        let out = mc("fit:forrestal", &["--json", "--band", kind]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let d = &v["bands"][0]["depth_mm"];
        (d[0]["value"].as_f64().unwrap(), d[2]["value"].as_f64().unwrap())
    };
    let (cl, ch) = band("confidence");
    let (pl, ph) = band("prediction");
    assert!(pl < cl && ch < ph, "confidence [{cl}, {ch}] prediction [{pl}, {ph}]");
    // The prediction half-width holds tau = 0.035: at least 1.96 x 3.5% of the depth.
    assert!((ph - pl) / (ph + pl) > 1.959 * 0.0353 * 0.95, "[{pl}, {ph}]");
    // `penfit predict` with the saved fit prints both bands beside the depth;
    // with the scene's inputs fixed they are mc's bands to Monte Carlo error.
    let predict = |extra: &[&str]| {
        common::penfit()
            .current_dir(dir.path())
            .args([
                "predict",
                "--target",
                "aluminium-1",
                "--speeds",
                "1km/s",
                "--mass",
                "23.7g",
            ])
            .args(["--diameter", "7.1mm", "--nose", "cone:18.352deg", "--friction", "0.1"])
            .args(["--b0", "fit:forrestal"])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = predict(&["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &v["predictions"][0];
    let depth = p["depth_mm"].as_f64().unwrap();
    let edge = |key: &str, i: usize| p[key][i].as_f64().unwrap();
    let (qcl, qch, qpl, qph) = (
        edge("confidence_95_mm", 0),
        edge("confidence_95_mm", 1),
        edge("prediction_95_mm", 0),
        edge("prediction_95_mm", 1),
    );
    assert!(qpl < qcl && qcl < depth && depth < qch && qch < qph, "{p}");
    for (a, b) in [(qcl, cl), (qch, ch), (qpl, pl), (qph, ph)] {
        assert!((a / b - 1.0).abs() < 0.005, "predict {a} against mc {b}");
    }
    let table = String::from_utf8_lossy(&predict(&[]).stdout).to_string();
    assert!(
        table.contains("95% confidence (mm)")
            && table.contains("95% prediction (mm)")
            && table.contains("model error (0.0359 in ln Lf)"),
        "{table}"
    );
    let bad = mc("fit:forrestal", &["--band", "wide"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--band 'wide' is not prediction or confidence"));
    // A tampered model error is refused, naming the file.
    let tampered = saved.replace("form = \"ln-depth\"", "form = \"ln-speed\"");
    std::fs::write(fits.join("tampered.toml"), tampered).unwrap();
    let out = mc("fit:tampered", &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tampered.toml") && err.contains("'ln-speed' is not ln-depth or ln-b0"),
        "{err}"
    );
}

#[test]
fn validate_prints_json_with_its_scores() {
    let out = common::penfit()
        .arg("validate")
        .arg(common::repo("data/forrestal1988/shots.csv"))
        .args(["--by", "nose", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["n"], 21);
    for level in ["0.5", "0.8", "0.95"] {
        let c = v["coverage"][level].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&c), "{level}: {c}");
    }
    assert!((v["coverage"]["0.95"].as_f64().unwrap() * 21.0).round() >= 19.0);
    // By nose, the law is chosen by leave-one-nose-out unless told otherwise,
    // and its RMSE is at or below the paper's model's 5.96 mm.
    assert_eq!(v["rule"], "loo-nose");
    assert!((v["rmse_mm"].as_f64().unwrap() - 5.79).abs() < 0.01, "{}", v["rmse_mm"]);
    let out = common::penfit()
        .arg("validate")
        .arg(common::repo("data/forrestal1988/shots.csv"))
        .args(["--folds", "3", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let folds: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((folds["by"].as_str(), folds["n"].as_u64()), (Some("fold"), Some(21)));
    assert_eq!(folds["folds"].as_array().map(Vec::len), Some(3));
    for key in ["median_relative_half_width", "interval_score", "bias_mm", "rmse_mm"] {
        assert!(v[key].as_f64().unwrap().is_finite(), "{key}");
    }
    for (flag, value, message) in [
        ("--by", "barrel", "--by 'barrel' is not shot, nose, source or target"),
        ("--rule", "eyeball", "--rule 'eyeball' is not loo-nose, loo"),
        (
            "--model-error",
            "ln-speed",
            "--model-error 'ln-speed' is not ln-depth or ln-b0",
        ),
        ("--held-source", "oracle", "--held-source 'oracle' is not sph"),
        (
            "--folds",
            "1",
            "--folds 1: expected from 2 to the number of shots with final depths (21)",
        ),
        ("--folds", "22", "--folds 22: expected from 2"),
    ] {
        let out = common::penfit()
            .arg("validate")
            .arg(common::repo("data/forrestal1988/shots.csv"))
            .args([flag, value])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{flag}: {err}");
    }
}

/// A name that would leave the output folder, or name a hidden or empty file,
/// is refused before any work, and nothing is written anywhere.
#[test]
fn a_name_that_leaves_the_output_folder_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let fits = dir.path().join("out").join("fits");
    let outside = dir.path().join("out").join("evil.toml");
    for name in ["../evil", "", ".hidden"] {
        let out = common::penfit()
            .args(["fit", "law"])
            .arg(common::repo("data/forrestal1988/shots.csv"))
            .args(["--target", "aluminium-1", "--name", name, "--fits"])
            .arg(&fits)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("--name '{name}' cannot name a file inside the output folder")),
            "{err}"
        );
    }
    let absolute = dir.path().join("abs-evil");
    let out = coarse_sph_run(&dir.path().join("out"), absolute.to_str().unwrap());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot name a file inside the output folder"));
    assert!(!fits.exists() && !outside.exists());
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "nothing written"
    );
}

/// An output place that is a file where a folder belongs is refused before
/// any fit is saved or any simulation runs.
#[test]
fn an_output_folder_that_is_a_file_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let fits = dir.path().join("fits");
    let out = common::penfit()
        .arg("refit")
        .arg(common::repo("data/shaw2012/flat_sph_shots.csv"))
        .args(["--target", "aluminium-1", "--name", "al1", "--fits"])
        .arg(&fits)
        .arg("--reports")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--reports") && err.contains("exists and is not a folder"),
        "{err}"
    );
    assert!(!fits.exists(), "no fit saved by a failed run");
    let out = coarse_sph_run(&file, "s");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--out") && err.contains("exists and is not a folder"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

/// `penfit sph run` of a coarse 1 km/s flat shot into aluminium-1, writing
/// shot `name` into `out`.
fn coarse_sph_run(out: &std::path::Path, name: &str) -> std::process::Output {
    common::sph_run_al1()
        .args(["--speed", "1km/s", "--resolution", "coarse", "--name", name, "--out"])
        .arg(out)
        .output()
        .unwrap()
}

/// Runs penfit in a fresh folder: (exit code, stdout, stderr).
fn run_in_tmp(args: &[&str]) -> (Option<i32>, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = penfit().current_dir(dir.path()).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn a_fit_that_cannot_be_made_says_why_not_that_an_optimiser_failed() {
    let shots = repo("tests/data/good/shots.csv").display().to_string();
    let dir = tempfile::tempdir().unwrap();
    // One sample at the impact: it is the same for every b0.
    let at_impact = dir.path().join("at_impact.csv");
    std::fs::write(&at_impact, "shot_id,t_us,depth_mm\ns1,0,0\n").unwrap();
    // One sample so early that the depth is v0 t whatever b0 is.
    let early = dir.path().join("early.csv");
    std::fs::write(&early, "shot_id,t_us,depth_mm\ns1,0,0\ns1,1,1\n").unwrap();
    let (code, out, err) = run_in_tmp(&["fit", "shots", &shots, at_impact.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    let out = out + &err;
    assert!(
        out.contains("not fitted: s1: shot 's1': history samples after the impact (t > 0) for 1 parameter(s): 1 are needed, got 0"),
        "{out}"
    );
    let (_, out, err) = run_in_tmp(&["fit", "shots", &shots, early.to_str().unwrap()]);
    let out = out + &err;
    assert!(
        out.contains(
            "not fitted: s1: the data do not constrain b0: over these samples the model's depth hardly changes with it"
        ),
        "{out}"
    );
    assert!(!out.contains("optimiser") && !out.contains("Non-invertible"), "{out}");
    // A law from shots of which none can enter it names each shot's reason.
    for cmd in [&["fit", "law"][..], &["validate"][..]] {
        let mut a = cmd.to_vec();
        a.extend([shots.as_str(), "--target", "aluminium-1"]);
        if cmd[0] == "fit" {
            a.push("--dry-run");
        }
        let (code, _, err) = run_in_tmp(&a);
        assert_eq!(code, Some(2), "{cmd:?}: {err}");
        assert!(
            err.contains("no shot can enter the law: s1: shot 's1': the final depth has no stated uncertainty; give its _sd_<unit> or _resolution_<unit> column; s2: shot 's2'"),
            "{cmd:?}: {err}"
        );
        assert_eq!(err.matches("s1:").count(), 1, "{err}");
    }
    // A negative A0 is refused as the flag, not shot by shot.
    let forrestal = repo("data/forrestal1988/shots.csv").display().to_string();
    let (code, _, err) = run_in_tmp(&[
        "fit",
        "law",
        &forrestal,
        "--target",
        "aluminium-1",
        "--a0=-1",
        "--dry-run",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--a0: A0 = -1 must be a finite number >= 0 (dimensionless)"),
        "{err}"
    );
}
