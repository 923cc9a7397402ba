//! Headless Chromium for the browser tests: finding the binary, one screenshot with the
//! flags this machine's closed network needs, and the screenshot's pixels.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is a failed test
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::Command;

/// The first Chromium-like browser on PATH.
pub fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// Screenshots `url` into `dir/<name>.png` with a fresh profile (`extra`: window size,
/// logging, virtual time). Returns the PNG path and the browser's stderr; panics if no
/// screenshot was written.
pub fn screenshot(
    browser: &str,
    url: &str,
    dir: &Path,
    name: &str,
    extra: &[&str],
) -> (PathBuf, String) {
    let png = dir.join(format!("{name}.png"));
    let profile = dir.join(format!("profile-{name}"));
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
        ])
        .args(extra)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg(url)
        .output()
        .expect("run chromium");
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(png.is_file(), "no screenshot: {log}");
    (png, log)
}

/// The RGB pixels of a PNG (alpha dropped).
pub fn pixels(png: &Path) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    buf[..info.buffer_size()]
        .chunks(ch)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}
