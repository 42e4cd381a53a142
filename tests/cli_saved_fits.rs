//! A saved fit is checked as strictly as a data file: a tampered one is refused
//! with its file and key named, and a fit brings its own A0 law to
//! predictions. Scene files name the key at fault in the unit they use.

mod common;

use common::{penfit, repo};

/// Runs penfit in `dir`: (exit code, stdout, stderr).
fn run(dir: &std::path::Path, args: &[&str]) -> (Option<i32>, String, String) {
    let out = penfit().current_dir(dir).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

const SHIPPED: &str = "fits/aluminium-1-b0.toml";

/// The shipped fit with `from` replaced by `to` (which must occur), written
/// to `dir/tampered.toml`.
fn tampered(dir: &std::path::Path, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo(SHIPPED)).unwrap();
    assert!(text.contains(from), "{from}");
    let path = dir.join("tampered.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

fn predict_with(dir: &std::path::Path, fit: &std::path::Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let mut a = vec!["predict"];
    a.extend(common::SHAW_FLAT_AL1);
    a.extend(["--speeds", "1km/s", "--json", "--b0", fit.to_str().unwrap()]);
    a.extend(extra);
    run(dir, &a)
}

#[test]
fn the_shipped_fit_loads() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = predict_with(dir.path(), &repo(SHIPPED), &[]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn every_tampered_field_is_refused_with_the_file_and_key() {
    let cases = [
        (
            "form = \"poly2\"",
            "form = \"poly3\"",
            "parameters has 3 entries; the form 'poly3' has 4 parameters",
        ),
        (
            "parameter_names = [\"c0\", \"c1\", \"c2\"]",
            "parameter_names = [\"c0\", \"c1\"]",
            "parameter_names has 2 entries; the form 'poly2' has 3 parameters",
        ),
        (
            "velocity_unit = \"m/s\"",
            "velocity_unit = \"km/s\"",
            "velocity_unit = 'km/s'; penfit writes every velocity of a fit in m/s and reads only 'm/s'",
        ),
        (
            "a0_law = \"bishop\"",
            "a0_law = \"bishopp\"",
            "a0_law: A0 law 'bishopp' is not 'bishop', 'tate' or a number",
        ),
        (
            "parameters = [0.8710740517904445,",
            "parameters = [-0.8710740517904445,",
            "the law gives b0 = -0.",
        ),
        (
            "covariance = [[0.00015712615877300418, -0.0002218671114275486,",
            "covariance = [[0.00015712615877300418, -0.0003,",
            "covariance is not symmetric: [1][0] = -0.0002218671114275486, [0][1] = -0.0003",
        ),
        (
            "level = 0.95",
            "level = 95.0",
            "level = 95; expected a confidence level in (0, 1)",
        ),
        (
            "valid_range_m_s = [500.0, 2500.0]",
            "valid_range_m_s = [2500.0, 500.0]",
            "valid_range_m_s = [2500, 500]; expected two finite speeds >= 0, low to high",
        ),
    ];
    for (from, to, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        let path = tampered(dir.path(), from, to);
        let (code, out, err) = predict_with(dir.path(), &path, &[]);
        assert_eq!(code, Some(2), "{to}: {out}{err}");
        assert!(
            err.contains(&format!("{}: {expected}", path.display())),
            "{to}: expected '{expected}' after the file's name, got\n{err}"
        );
    }
}

fn depth_mm(json: &str) -> f64 {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["predictions"][0]["depth_mm"].as_f64().unwrap()
}

#[test]
fn a_fit_brings_its_a0_law_unless_one_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let tate = tampered(dir.path(), "a0_law = \"bishop\"", "a0_law = \"tate\"");
    let (code, by_fit, err) = predict_with(dir.path(), &tate, &[]);
    assert_eq!(code, Some(0), "{err}");
    let (_, by_flag, _) = predict_with(dir.path(), &repo(SHIPPED), &["--a0", "tate"]);
    let (_, bishop, _) = predict_with(dir.path(), &repo(SHIPPED), &[]);
    let (_, overridden, _) = predict_with(dir.path(), &tate, &["--a0", "bishop"]);
    assert_eq!(depth_mm(&by_fit), depth_mm(&by_flag));
    assert_eq!(depth_mm(&overridden), depth_mm(&bishop));
    // Tate's A0 differs from Bishop's, so the check above can tell them apart.
    assert!(
        (depth_mm(&by_fit) - depth_mm(&bishop)).abs() > 0.1,
        "{by_fit}\n{bishop}"
    );
    assert!(by_fit.contains("\"a0_law\": \"tate\""), "{by_fit}");
}

fn scene_error(text: &str) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let (code, _, err) = run(dir.path(), &["predict", "--scene", path.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    (path.display().to_string(), err)
}

const SCENE: &str = "[target]\npreset = \"aluminium-1\"\n[impact]\nvelocity_km_s = 1.0\n[model]\nb0 = \"quartic\"\n";

#[test]
fn a_scene_with_two_keys_for_one_quantity_is_refused() {
    let (path, err) = scene_error(&format!(
        "{SCENE}[projectile]\nmass_g = 3.6\nmass_kg = 0.0036\ndiameter_mm = 6.4\n"
    ));
    assert!(
        err.contains(&format!(
            "{path} [projectile] key 'mass_kg': sets the same quantity as key 'mass_g'; give each quantity once"
        )),
        "{err}"
    );
}

#[test]
fn a_scene_value_out_of_range_is_named_in_the_files_unit() {
    let (path, err) = scene_error(&format!("{SCENE}[projectile]\nmass_g = -3.6\ndiameter_mm = 6.4\n"));
    assert!(
        err.contains(&format!(
            "{path} [projectile] key 'mass_g': expected a positive mass, got -3.6 g"
        )),
        "{err}"
    );
    let (path, err) = scene_error(&format!("{SCENE}[projectile]\nmass_g = 3.6\ndiameter_mm = 0\n"));
    assert!(
        err.contains(&format!(
            "{path} [projectile] key 'diameter_mm': expected a positive diameter, got 0 mm"
        )),
        "{err}"
    );
    let (path, err) = scene_error(
        "[target]\npreset = \"aluminium-1\"\nyield_stress_gpa = 1e308\n[impact]\nvelocity_km_s = 1.0\n[model]\nb0 = \"quartic\"\n[projectile]\nmass_g = 3.6\ndiameter_mm = 6.4\n",
    );
    assert!(
        err.contains(&format!(
            "{path} [target] key 'yield_stress_gpa': 1e308 GPa is not a finite value in SI units"
        )),
        "{err}"
    );
}

#[test]
fn the_monte_carlo_also_takes_the_fits_a0_law() {
    let dir = tempfile::tempdir().unwrap();
    let tate = tampered(dir.path(), "a0_law = \"bishop\"", "a0_law = \"tate\"");
    let mc = |fit: &std::path::Path, extra: &[&str]| {
        let mut a = vec!["mc", "--quiet", "--json"];
        a.extend(common::SHAW_FLAT_AL1);
        a.extend(["--speeds", "1km/s", "--samples", "4096", "--b0", fit.to_str().unwrap()]);
        a.extend(extra);
        let (code, out, err) = run(dir.path(), &a);
        assert_eq!(code, Some(0), "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["bands"][0]["depth_mm"].to_string()
    };
    let by_fit = mc(&tate, &[]);
    assert_eq!(by_fit, mc(&repo(SHIPPED), &["--a0", "tate"]));
    assert_ne!(by_fit, mc(&repo(SHIPPED), &[]));
}
