//! The flight report, opened in a real browser (headless Chromium): the page renders
//! its plots (the screenshot is far from blank) and logs no console messages.
//!
//! Needs `chromium` (Debian package; `scripts/test.sh` installs it). Without it the
//! test fails under CI (`CI` set) and is skipped with a message elsewhere.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is a failed test

use std::path::Path;
use std::process::Command;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// Screenshots `page` and returns (PNG path, browser stderr).
fn screenshot(browser: &str, page: &Path, dir: &Path) -> (std::path::PathBuf, String) {
    let png = dir.join("shot.png");
    let out = Command::new("timeout")
        .arg("90")
        .arg(browser)
        .args([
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
            "--window-size=800,3000",
        ])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    (png, String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Fraction of pixels that are not (near) white.
fn ink(png: &Path) -> f64 {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let n = px.len() / ch;
    let dark = px
        .chunks(ch)
        .filter(|p| p.iter().take(3).any(|&c| c < 200))
        .count();
    dark as f64 / n as f64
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

    let (png, log) = screenshot(browser, &page, dir.path());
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
    let (png, log) = screenshot(browser, &sw.join("report.html"), dir.path());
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
    let (blank_png, log) = screenshot(browser, &bad, dir.path());
    assert!(log.contains(":CONSOLE"), "console detector is blind");
    assert!(ink(&blank_png) < 0.001, "blank detector is blind");
}
