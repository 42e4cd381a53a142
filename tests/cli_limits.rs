//! Requests too large or meaningless to run are refused up front with a clear
//! error (exit 1, never a signal or a panic's 101), and a large speed grid
//! gives a few grouped warnings, not one per speed.

mod common;

use common::{penfit, repo};

/// Runs penfit in an empty folder: (exit code, stderr, whether the folder is
/// still empty).
fn run(args: &[&str]) -> (Option<i32>, String, bool) {
    let dir = tempfile::tempdir().unwrap();
    let out = penfit().current_dir(dir.path()).args(args).output().unwrap();
    let empty = std::fs::read_dir(dir.path()).unwrap().next().is_none();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into(), empty)
}

/// Shaw's projectile and target with the quartic law.
const SCENE: [&str; 8] = {
    let f = common::SHAW_FLAT_AL1;
    [f[0], f[1], f[2], f[3], f[4], f[5], "--b0", "quartic"]
};

fn mc(extra: &[&str]) -> (Option<i32>, String, bool) {
    let mut a = vec!["mc", "--quiet"];
    a.extend(SCENE);
    a.extend(extra);
    run(&a)
}

#[test]
fn a_monte_carlo_too_large_for_memory_is_refused_with_the_estimate() {
    let (code, err, empty) = mc(&["--speeds", "0.001:1000:0.001km/s"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(
            "20480 samples at each of 1000000 speeds would need about 305 GB of memory, above penfit's limit of 8.0 GB"
        ),
        "{err}"
    );
    assert!(empty);
    let (code, err, _) = mc(&["--speeds", "1km/s", "--samples", "100000000000"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("100000002048 samples at each of 1 speeds would need about 2980 GB"),
        "{err}"
    );
}

#[test]
fn sobol_indices_too_large_for_memory_are_refused_before_the_monte_carlo() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = vec!["mc", "--quiet", "--speeds", "1km/s", "--sobol", "100000000000"];
    a.extend(SCENE);
    let out = penfit().current_dir(dir.path()).args(&a).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--sobol: Sobol indices from 100000000000 base samples would need about 23842 GB"),
        "{err}"
    );
    // Refused before any sampling: no bands were printed.
    assert!(out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn a_precision_that_is_not_positive_is_refused_before_sampling() {
    for p in ["--precision=0mm", "--precision=-1mm"] {
        let (code, err, _) = mc(&["--speeds", "1km/s", p]);
        assert_eq!(code, Some(2), "{err}");
        let given = p.trim_start_matches("--precision=");
        assert!(
            err.contains(&format!("--precision '{given}' must be a positive length, e.g. 0.01mm")),
            "{err}"
        );
    }
}

#[test]
fn a_history_too_large_for_memory_is_refused_and_nothing_is_written() {
    let mut a = vec![
        "predict",
        "--speeds",
        "1km/s",
        "--history",
        "h.csv",
        "--samples",
        "10000000000",
    ];
    a.extend(SCENE);
    let (code, err, empty) = run(&a);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("a history of 10000000000 samples would need about 1229 GB"),
        "{err}"
    );
    assert!(empty, "a file was written");
}

#[test]
fn a_polynomial_degree_past_the_maximum_is_a_clear_error() {
    let shots = repo("data/forrestal1988/shots.csv").display().to_string();
    let fit = |form: &str| {
        run(&[
            "fit",
            "law",
            &shots,
            "--target",
            "aluminium-1",
            "--forms",
            form,
            "--name",
            "x",
        ])
    };
    let (code, err, empty) = fit("poly18446744073709551615");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--forms: law form 'poly18446744073709551615' has degree 18446744073709551615; expected a polynomial degree of at most 10"),
        "{err}"
    );
    assert!(empty);
    let (code, err, _) = fit("poly11");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("law form 'poly11' has degree 11; expected a polynomial degree of at most 10"),
        "{err}"
    );
}

#[test]
fn a_large_speed_grid_gives_grouped_warnings() {
    let mut a = vec!["predict", "--speeds", "0:100000:1m/s"];
    a.extend(SCENE);
    let dir = tempfile::tempdir().unwrap();
    let out = penfit().current_dir(dir.path()).args(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with(
            "warning: b0 law 'quartic-0.4gpa' used outside its fitted range 0.500-2.500 km/s at 98,000 of 100,001 speeds, from 0 to 100 km/s"
        ),
        "{err}"
    );
    assert!(lines[1].contains("of 100,001 speeds, from 2.017 to 100 km/s"), "{err}");
    // One table row per speed, and the header lines.
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 100_001 + 4);
}
