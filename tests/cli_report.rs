//! `penfit report`: the main job on the shipped data, and the page it writes.

mod common;

use common::{penfit, repo};

fn run_report(dir: &std::path::Path) -> std::process::Output {
    penfit()
        .arg("report")
        .arg("--data")
        .arg(repo("data"))
        .arg("--out")
        .arg(dir)
        .args(["--samples", "4096"])
        .output()
        .unwrap()
}

#[test]
fn the_main_job_writes_html_markdown_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_report(dir.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.path().join("penfit-report.html")).unwrap();
    let md = std::fs::read_to_string(dir.path().join("penfit-report.md")).unwrap();
    // Self-contained: no external resource is referenced.
    assert!(
        !html.contains("http://")
            || html.matches("http://").count() == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
    );
    assert!(!html.contains("https://") && !html.contains("<script"));
    // Every plot has axes with units, a legend and data.
    let svgs: Vec<&str> = html.split("<svg").skip(1).collect();
    assert_eq!(svgs.len(), 13);
    for s in &svgs {
        assert!(
            s.contains("(km/s)")
                || s.contains("(us)")
                || s.contains("relative error")
                || s.contains("radius r (mm)")
                || s.contains("(dimensionless)"),
            "an axis with a unit"
        );
        assert!(s.contains("<polyline") || s.contains("<circle"), "data");
        assert!(s.matches("<text").count() >= 6, "ticks, labels and a legend");
    }
    for heading in [
        "b0 refitted for aluminium-1",
        "Bands from the law's coefficients and the inputs' scatter on the final depth, aluminium-2",
        "Depth-time fits and their residuals",
        "Constant against velocity-dependent models",
        "Speed against error",
        "Confidence and prediction bands against the experiments",
        "Calibration against experiments",
        "Provenance and notes",
        "A target not in the paper: copper-ofhc, from penfit's own SPH",
    ] {
        assert!(html.contains(heading) && md.contains(heading), "{heading}");
    }
    // The SPH bands draw the inputs' scatter but no model error: named as
    // neither a confidence nor a prediction band, and said so.
    assert!(html.contains("95% band: coefficients and input scatter"));
    assert!(
        md.contains("Not a prediction band for the next shot: SPH shots at exact inputs have no shot-to-shot scatter")
    );
    // Held-out calibration on the experiments, and the copper law chosen on
    // its final depths with how sure the choice is.
    assert!(md.contains("19 of 21 held-out shots fall inside"), "calibration");
    assert!(md.contains("| one nose at a time | 21 |"), "calibration table");
    assert!(
        md.contains("bounded (chosen)") && md.contains("its weight among the forms is 93%"),
        "copper"
    );
    assert!(
        html.contains("95% prediction band") && html.contains("95% confidence band"),
        "both bands in the legends"
    );
    assert!(
        md.contains("the confidence band (the mean law") && md.contains("the prediction band (the next shot"),
        "both bands named in the text"
    );
    // Provenance: seed, version and the input files' hashes.
    assert!(md.contains("seed 20120322") && md.contains(env!("CARGO_PKG_VERSION")));
    for file in ["data/forrestal1988/shots.csv", "data/sph/copper-ofhc_histories.csv"] {
        let sha: String = {
            use sha2::Digest;
            sha2::Sha256::digest(std::fs::read(repo(file)).unwrap())
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect()
        };
        assert!(md.contains(&sha), "{file}");
    }
    for f in [
        "b0-aluminium-1.svg",
        "lf-aluminium-1.svg",
        "depth-time-residuals.svg",
        "speed-error.svg",
        "b0-copper-ofhc-sph.svg",
        "crater-copper-ofhc-2500ms.svg",
        "pit-by-nose.svg",
        "lf-experiments-ogival.svg",
    ] {
        assert!(dir.path().join("plots").join(f).exists(), "{f}");
        assert!(md.contains(&format!("plots/{f}")));
    }
    // The model table covers every model on every data set.
    for m in [
        "constant b0 = 1.041",
        "linear",
        "quartic",
        "bounded (fitted here)",
        "masri-durban",
    ] {
        assert!(md.matches(&format!("| {m} |")).count() >= 5, "{m}");
    }
}

#[test]
fn the_same_seed_gives_the_same_report_numbers() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(run_report(a.path()).status.success() && run_report(b.path()).status.success());
    let strip = |p: &std::path::Path| {
        let md = std::fs::read_to_string(p.join("penfit-report.md")).unwrap();
        // Timings differ from run to run; everything before the speed section must not.
        md.split("## Speed against error").next().unwrap().to_string()
    };
    assert_eq!(strip(a.path()), strip(b.path()));
}

/// `penfit report --data DATA --out OUT` with 1024 samples.
fn shipped_report(data: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    penfit()
        .arg("report")
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(out)
        .args(["--samples", "1024"])
        .output()
        .unwrap()
}

/// `from` copied into `to`, folders and all.
fn copy_tree(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn a_broken_snapshot_stops_the_report_naming_its_row_and_column_and_writes_nothing() {
    // The copper section draws the crater from data/sph's snapshot; a value
    // there that is not a number is an error with its place, not a silent gap.
    let data = tempfile::tempdir().unwrap();
    copy_tree(&repo("data"), data.path());
    let snapshot = data.path().join("sph/copper-ofhc-2500ms_snapshot.csv");
    let text = std::fs::read_to_string(&snapshot).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[2].split(',').map(String::from).collect();
    fields[1] = "deep".into();
    lines[2] = fields.join(",");
    std::fs::write(&snapshot, lines.join("\n")).unwrap();
    let out_dir = tempfile::tempdir().unwrap();
    let out = shipped_report(data.path(), out_dir.path());
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("copper-ofhc-2500ms_snapshot.csv")
            && err.contains("row 3")
            && err.contains("z_mm")
            && err.contains("an axial position in mm, got 'deep'"),
        "{err}"
    );
    assert!(
        std::fs::read_dir(out_dir.path()).unwrap().next().is_none(),
        "nothing written"
    );
}

/// The shipped report reads data/report.toml: a data folder without it, or
/// with a config penfit cannot read, stops the report before it writes.
#[test]
fn the_shipped_report_needs_its_config_and_refuses_a_bad_one() {
    let data = tempfile::tempdir().unwrap();
    copy_tree(&repo("data"), data.path());
    let config = data.path().join("report.toml");
    let run = || {
        let out_dir = tempfile::tempdir().unwrap();
        let out = shipped_report(data.path(), out_dir.path());
        assert_eq!(out.status.code(), Some(2));
        assert!(
            std::fs::read_dir(out_dir.path()).unwrap().next().is_none(),
            "nothing written"
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    std::fs::write(&config, "[scatter]\nyield_stress_factor = \"lognormal(-1, 0.03)\"\n").unwrap();
    let err = run();
    assert!(
        err.contains("report.toml: [scatter] key 'yield_stress_factor': 'lognormal(-1, 0.03)': ")
            && err.contains("spreads > 0")
            && !err.contains("has no report.toml"),
        "{err}"
    );
    std::fs::remove_file(&config).unwrap();
    let err = run();
    assert!(
        err.contains("--data: ")
            && err.contains("has no report.toml; expected the shipped data folder, whose report.toml configures the report (or pass --config FILE)"),
        "{err}"
    );
}
