//! The flight report, opened in a real browser (headless Chromium): the page renders
//! its plots (the screenshot is far from blank) and logs no console messages.
//!
//! Needs `chromium` (Debian package; `scripts/test.sh` installs it). Without it the
//! test fails under CI (`CI` set) and is skipped with a message elsewhere.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is a failed test

mod common;

use common::browser::{chromium, pixels};
use std::path::Path;
use std::process::Command;

/// Screenshots `page` (an 800×3000 window, console logged to stderr) and returns
/// (PNG path, browser stderr).
fn screenshot(browser: &str, page: &Path, dir: &Path, name: &str) -> (std::path::PathBuf, String) {
    common::browser::screenshot(
        browser,
        &format!("file://{}", page.display()),
        dir,
        name,
        &["--enable-logging=stderr", "--v=0", "--window-size=800,3000"],
    )
}

/// Fraction of pixels that are not (near) white.
fn ink(png: &Path) -> f64 {
    let px = pixels(png);
    let dark = px.iter().filter(|p| p.iter().any(|&c| c < 200)).count();
    dark as f64 / px.len() as f64
}

#[test]
fn report_renders_plots_without_console_errors() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium missing under CI"
        );
        eprintln!("skipped: chromium not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fly");
    let st = Command::new(env!("CARGO_BIN_EXE_rfr"))
        .args(["fly", "--scenario", "step", "--estimator", "truth", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.matches("<svg").count() >= 10, "report lacks its plots");

    let (png, log) = screenshot(browser, &page, dir.path(), "fly");
    let consoles: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(consoles.is_empty(), "console messages: {consoles:?}");
    let f = ink(&png);
    // A blank page has ~0 ink; the table and plots (grid, axes, lines) cover several %.
    assert!(f > 0.02, "screenshot looks blank: {f:.4} of pixels inked");

    // The sweep report, too (few short runs: the page, not the statistics, is tested).
    let sw = dir.path().join("sweep");
    let st = Command::new(env!("CARGO_BIN_EXE_rfr"))
        .args([
            "sweep",
            "--scenario",
            "hover",
            "--duration",
            "2",
            "-n",
            "8",
            "--out",
        ])
        .arg(&sw)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let (png, log) = screenshot(browser, &sw.join("report.html"), dir.path(), "sweep");
    let consoles: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(consoles.is_empty(), "sweep report console: {consoles:?}");
    let f = ink(&png);
    assert!(f > 0.02, "sweep report looks blank: {f:.4} of pixels inked");

    // The detectors work: a page that logs an error is caught, a blank page is blank.
    let bad = dir.path().join("bad.html");
    std::fs::write(
        &bad,
        "<html><body><script>console.error('x')</script></body></html>",
    )
    .unwrap();
    let (blank_png, log) = screenshot(browser, &bad, dir.path(), "bad");
    assert!(log.contains(":CONSOLE"), "console detector is blind");
    assert!(ink(&blank_png) < 0.001, "blank detector is blind");
}
