//! The report opens in headless Chromium (Debian's `chromium` package) without
//! errors and renders to a PNG. It needs a browser, so `cargo test` skips it
//! (ignored); `.ci/run` installs Chromium and runs it with
//! `cargo test --test report_browser -- --ignored`. Run that way on a machine
//! without Chromium, it fails and says how to get it, rather than passing
//! without looking.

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
    let page = format!("file://{}", dir.path().join("penfit-report.html").display());
    let profile = dir.path().join("chromium-profile");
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
    let png = dir.path().join("report.png");
    let shot = std::process::Command::new(&browser)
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
    // The DOM the browser built holds every plot.
    let dom = std::process::Command::new(&browser)
        .args(flags)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&page)
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert_eq!(dom.matches("<svg").count(), 13, "every plot is in the rendered page");
    assert!(dom.contains("Calibration against experiments"));
    assert!(dom.contains("Speed against error"));
    assert!(dom.contains("from penfit's own SPH"));
}
