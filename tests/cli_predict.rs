//! `penfit predict` run as a user runs it: flags, scene files, JSON, histories,
//! warnings and errors (exit code 2, nothing written).

mod common;

use common::{penfit, repo};

fn run(args: &[&str]) -> (i32, String, String) {
    let out = penfit().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

const FLAT: [&str; 7] = {
    let f = common::SHAW_FLAT_AL1;
    ["predict", f[0], f[1], f[2], f[3], f[4], f[5]]
};

#[test]
fn predict_prints_lf_tf_and_the_solver() {
    let mut args = FLAT.to_vec();
    args.extend(["--speed", "1km/s", "--b0", "quartic"]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    // Shaw (2012) Table 3/4, aluminium-1 at 1 km/s: 20.9 mm, 51.6 us (docs/physics.md, what the model reproduces).
    let row = out.lines().find(|l| l.trim_start().starts_with("1.0000")).unwrap();
    assert!(
        row.contains("20.90") && row.contains("51.61") && row.contains("closed-form"),
        "{row}"
    );
    assert!(out.contains("kA 1.000000, kB 1.000000"), "{out}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn scene_file_and_json_output() {
    let scene = repo("data/scenes/table3-aluminium-1.toml");
    let (code, out, err) = run(&["predict", "--scene", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["predictions"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    // Table 3, aluminium-1 at 2.5 km/s: 69.9 mm.
    assert!((rows[8]["depth_mm"].as_f64().unwrap() - 69.9).abs() < 0.15);
    assert_eq!(rows[8]["solver"], "closed-form");
    // 2.25 and 2.5 km/s exceed 0.4 c: warned, in the JSON and on stderr.
    assert!(rows[8]["warnings"][0].as_str().unwrap().contains("rigid"));
    assert!(
        err.contains("warning: v0 = 2.500 km/s is 0.496 of the elastic wave speed"),
        "{err}"
    );
}

#[test]
fn flags_override_the_scene_file() {
    let scene = repo("data/scenes/table3-aluminium-1.toml");
    let (code, out, _) = run(&[
        "predict",
        "--scene",
        scene.to_str().unwrap(),
        "--target",
        "aluminium-2",
        "--speed",
        "1km/s",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["b0_law"], "quartic-0.8gpa");
    // Table 3, aluminium-2 at 1 km/s: 13.5 mm.
    assert!((v["predictions"][0]["depth_mm"].as_f64().unwrap() - 13.5).abs() < 0.15);
}

#[test]
fn masri_durban_runs_quadrature_and_ode_history() {
    let dir = tempfile::tempdir().unwrap();
    let hist = dir.path().join("h.csv");
    let mut args = FLAT.to_vec();
    args.extend([
        "--speeds",
        "0.5,1km/s",
        "--b0",
        "masri-durban",
        "--history",
        hist.to_str().unwrap(),
        "--samples",
        "50",
    ]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("quadrature"), "{out}");
    let text = std::fs::read_to_string(&hist).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "shot_id,t_us,depth_mm,velocity_m_s,deceleration_m_s2");
    assert_eq!(lines.len(), 1 + 2 * 50);
    assert!(lines[1].starts_with("v500,"));
    assert!(err.contains("ode solver"), "{err}");
    // The last sample of the 1 km/s shot is at rest at Lf (docs/physics.md: 20.3 mm).
    let last: Vec<&str> = lines[100].split(',').collect();
    assert!(
        (last[2].parse::<f64>().unwrap() - 20.3).abs() < 0.2 && last[3].parse::<f64>().unwrap() == 0.0,
        "{:?}",
        last
    );
    // A second run does not overwrite without --force, and says so before
    // any work: nothing is printed.
    let (code, out, err) = run(&args);
    assert_eq!(code, 2);
    assert!(err.contains("exists; pass --force"), "{err}");
    assert!(out.is_empty(), "{out}");
    args.push("--force");
    assert_eq!(run(&args).0, 0);
}

#[test]
fn nose_forms_and_profiles() {
    let scene = repo("data/scenes/forrestal-ogive.toml");
    let (code, out, err) = run(&["predict", "--scene", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // docs/physics.md, nose factors: kA = 1.18006, kB = 0.117717.
    assert!((v["projectile"]["ka"].as_f64().unwrap() - 1.18006).abs() < 1e-5);
    let profile = repo("data/scenes/blunted-cone-profile.toml");
    let (code, out, err) = run(&["predict", "--scene", profile.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("profile of 3 points (linear)") && out.contains("exact segments"),
        "{out}"
    );
    let mut args = FLAT.to_vec();
    args.extend([
        "--speed",
        "1km/s",
        "--b0",
        "1.041",
        "--nose",
        "cone:18.352deg",
        "--friction",
        "0.1",
    ]);
    assert_eq!(run(&args).0, 0);
}

#[test]
fn no_strength_says_never_stops() {
    let mut args = FLAT.to_vec();
    args.extend(["--speed", "1km/s", "--b0", "1.041", "--a0", "0"]);
    let (code, out, _) = run(&args);
    assert_eq!(code, 0);
    assert!(out.contains("never stops"), "{out}");
    let dir = tempfile::tempdir().unwrap();
    let hist = dir.path().join("h.csv");
    args.extend(["--history", hist.to_str().unwrap()]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 2);
    assert!(err.contains("never stops") && err.contains("end time"), "{err}");
    assert!(!hist.exists());
    args.extend(["--t-end", "100us"]);
    assert_eq!(run(&args).0, 0);
    assert!(hist.exists());
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let hist = dir.path().join("h.csv");
    let h = hist.to_str().unwrap();
    for (extra, expect) in [
        (
            vec!["--speed", "1km/s", "--b0", "quartic", "--mass=-3g"],
            "--mass: expected a finite, positive mass, got -3g",
        ),
        (vec!["--speed", "1", "--b0", "quartic"], "--speeds: '1' has no unit"),
        (
            vec!["--speed", "1km/s", "--b0", "cubic"],
            "--b0: no b0 law named 'cubic'",
        ),
        (
            vec!["--speed", "1km/s", "--b0", "quartic", "--target", "steel"],
            "--target: no target named 'steel'",
        ),
        (
            vec!["--speed", "1km/s", "--b0", "quartic", "--nose", "cone:0deg"],
            "--nose: cone half-angle must be above 0 and at most 90deg, got 0deg",
        ),
        (
            vec!["--speed", "1km/s", "--b0", "quartic", "--rel-tol", "0"],
            "--rel-tol: the solver's relative tolerance must be in (0, 1), got 0",
        ),
        (
            vec!["--speed", "1km/s", "--b0", "quartic", "--friction=-0.1"],
            "--friction): friction coefficient mu must be finite and >= 0, got -0.1",
        ),
        (
            vec!["--speed", "1km/s", "--b0", "masri-durban", "--solver", "closed-form"],
            "no closed form",
        ),
        (vec!["--speed", "1km/s", "--b0", "nan"], "constant b0 must be finite"),
    ] {
        let mut args = FLAT.to_vec();
        if extra.iter().any(|a| a.starts_with("--mass")) {
            args.truncate(3); // drop the base mass, keep "predict --target aluminium-1"
            args.extend(["--diameter", "6.4mm"]);
        }
        args.extend(extra.iter().copied());
        args.extend(["--history", h]);
        let (code, out, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!hist.exists(), "{args:?} wrote a file");
    }
    let bad_scene = dir.path().join("s.toml");
    std::fs::write(&bad_scene, "[projectile]\nmass = 3.6\n").unwrap();
    let (code, _, err) = run(&["predict", "--scene", bad_scene.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("s.toml [projectile] key 'mass'") && err.contains("mass_<unit>"),
        "{err}"
    );
}

#[test]
fn outside_the_fitted_range_warns() {
    let mut args = FLAT.to_vec();
    args.extend(["--speed", "3km/s", "--b0", "quartic"]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0);
    assert!(err.contains("outside its fitted range 0.500-2.500 km/s"), "{err}");
}

#[test]
fn a_closed_stdout_ends_the_run_quietly_instead_of_panicking() {
    // `penfit predict ... | head -1`: the reader is gone before penfit writes.
    // Rust ignores SIGPIPE, so without penfit restoring its default every
    // println! would panic with "failed printing to stdout".
    let mut args = FLAT.to_vec();
    args.extend(["--speeds", "0.1:2.5:0.001km/s", "--b0", "quartic"]);
    let mut child = common::penfit()
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        // Ended by SIGPIPE like any Unix filter (or, had it finished writing
        // before the pipe closed, successfully).
        assert!(
            out.status.signal() == Some(libc::SIGPIPE) || out.status.success(),
            "{:?}",
            out.status
        );
    }
}
