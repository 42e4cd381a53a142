//! The reports, on the shipped data and on a user's own target, open in
//! headless Chromium (Debian's `chromium` package) without errors and render
//! to a PNG. They need a browser, so `cargo test` skips them (ignored);
//! `.ci/run` installs Chromium and runs them with
//! `cargo test --test report_browser -- --ignored`. Run that way on a
//! machine without Chromium, they fail and say how to get it, rather than
//! passing without looking.

mod common;

use common::{penfit, repo};

fn chromium() -> Option<std::path::PathBuf> {
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .iter()
    .map(std::path::PathBuf::from)
    .find(|p| p.exists())
}

/// Opens `page` in headless Chromium: it must render to a real picture
/// with no script or resource error. Returns the DOM the browser built.
fn render(browser: &std::path::Path, page: &std::path::Path, dir: &std::path::Path) -> String {
    let page = format!("file://{}", page.display());
    let profile = dir.join("chromium-profile");
    let flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ];
    let png = dir.join("report.png");
    let shot = std::process::Command::new(browser)
        .args(flags)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--window-size=1100,3000"])
        .arg(format!("--screenshot={}", png.display()))
        .arg(&page)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&shot.stderr);
    assert!(shot.status.success(), "chromium failed: {log}");
    // No script or resource errors on the page (D-Bus noise from the sandbox is not the page's).
    for bad in ["Uncaught", "Failed to load resource", "net::ERR_"] {
        assert!(!log.contains(bad), "the page logged '{bad}':\n{log}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000,
        "a real picture ({} bytes)",
        bytes.len()
    );
    let dom = std::process::Command::new(browser)
        .args(flags)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&page)
        .output()
        .unwrap();
    String::from_utf8_lossy(&dom.stdout).into_owned()
}

#[test]
#[ignore = "needs Chromium: apt-get install chromium, then cargo test --test report_browser -- --ignored"]
fn the_report_renders_in_headless_chromium() {
    let browser =
        chromium().expect("this test needs Chromium: `apt-get install chromium` (Debian); .ci/run installs it");
    let dir = tempfile::tempdir().unwrap();
    let out = penfit()
        .arg("report")
        .arg("--data")
        .arg(repo("data"))
        .arg("--out")
        .arg(dir.path())
        .args(["--samples", "4096"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let dom = render(&browser, &dir.path().join("penfit-report.html"), dir.path());
    // The DOM the browser built holds every plot.
    assert_eq!(dom.matches("<svg").count(), 13, "every plot is in the rendered page");
    assert!(dom.contains("Calibration against experiments"));
    assert!(dom.contains("Speed against error"));
    assert!(dom.contains("from penfit's own SPH"));
}

#[test]
#[ignore = "needs Chromium: apt-get install chromium, then cargo test --test report_browser -- --ignored"]
fn the_report_on_a_users_own_target_renders_in_headless_chromium() {
    let browser =
        chromium().expect("this test needs Chromium: `apt-get install chromium` (Debian); .ci/run installs it");
    let dir = tempfile::tempdir().unwrap();
    let data = common::own_target_data(dir.path());
    let out_dir = dir.path().join("reports");
    let out = penfit()
        .arg("report")
        .args(&data.imperial)
        .arg("--targets")
        .arg(&data.targets_imperial)
        .arg("--out")
        .arg(&out_dir)
        .args(["--samples", "4096"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(out_dir.join("my-alloy-report.md")).unwrap();
    let plots = md.matches("](plots/my-alloy-").count();
    assert!(plots >= 6, "{plots} plots");
    let dom = render(&browser, &out_dir.join("my-alloy-report.html"), dir.path());
    // Every plot of the Markdown twin is drawn in the page, none broken.
    assert_eq!(dom.matches("<svg").count(), plots, "every plot is in the rendered page");
    assert!(!dom.contains("<img"), "no image outside the page");
    for heading in [
        "The data: my-alloy",
        "b0 per shot and across speeds: my-alloy",
        "Final depth with confidence and prediction bands",
        "Depth-time fits and their residuals",
        "Coverage on shots the fit did not see",
        "Speed against error",
        "Provenance and notes",
    ] {
        assert!(dom.contains(heading), "{heading} is not in the rendered page");
    }
    // The section the data cannot give says why.
    assert!(dom.contains("Not held out one nose at a time: the data hold one nose (flat)."));
}
