//! `rfr fly --meshcat` against a real `meshcat-server` on loopback, looked at in headless
//! Chromium: the streamed scene differs from the empty one, and deleting the vehicle
//! changes the picture again (so the vehicle itself is drawn, not only the paths).
//!
//! Needs `.venv/bin/meshcat-server` (PyPI `meshcat`, pinned in codegen/requirements.txt;
//! `scripts/test.sh` installs it) and `chromium`. Without them the test fails under CI
//! (`CI` set) and is skipped with a message elsewhere. `RFR_MESHCAT_SERVER` overrides
//! the server's path.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is a failed test

mod common;

use common::browser::{chromium, pixels, screenshot};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn server_path() -> PathBuf {
    std::env::var_os("RFR_MESHCAT_SERVER").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/meshcat-server"),
        PathBuf::from,
    )
}

/// Kills the server when the test ends, however it ends.
struct Server(std::process::Child);
impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Screenshots the viewer at `url` (800×600, 4 s of virtual time so that it loads,
/// connects its websocket and renders a few frames) and returns its pixels.
fn shot(browser: &str, url: &str, dir: &Path, name: &str) -> Vec<[u8; 3]> {
    let (png, _) = screenshot(
        browser,
        url,
        dir,
        name,
        &["--window-size=800,600", "--virtual-time-budget=4000"],
    );
    pixels(&png)
}

/// Pixels whose colour differs by more than 24 (of 255) in some channel.
fn differing(a: &[[u8; 3]], b: &[[u8; 3]]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 24))
        .count()
}

#[test]
fn a_streamed_flight_shows_in_the_meshcat_viewer() {
    let server = server_path();
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium missing under CI"
        );
        eprintln!("skipped: chromium not installed");
        return;
    };
    if !server.is_file() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} missing under CI (scripts/test.sh installs codegen/requirements.txt)",
            server.display()
        );
        eprintln!(
            "skipped: {} not found (pip install -r codegen/requirements.txt into .venv)",
            server.display()
        );
        return;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let zmq = format!("tcp://127.0.0.1:{port}");
    let mut child = Command::new(&server)
        .args(["--zmq-url", &zmq])
        .env("PYTHONUNBUFFERED", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start meshcat-server");
    let stdout = child.stdout.take().unwrap();
    let _guard = Server(child);
    let mut web = None;
    for line in std::io::BufReader::new(stdout).lines() {
        let line = line.unwrap();
        if let Some(u) = line.strip_prefix("web_url=") {
            web = Some(u.trim().to_string());
            break;
        }
    }
    let web = web.expect("meshcat-server printed no web_url");
    assert!(web.starts_with("http://127.0.0.1:"), "{web}");

    let dir = tempfile::tempdir().unwrap();
    let empty = shot(browser, &web, dir.path(), "empty");

    let out = dir.path().join("fly");
    let r = Command::new(env!("CARGO_BIN_EXE_rfr"))
        .args([
            "fly",
            "--scenario",
            "hover",
            "--duration",
            "1",
            "--estimator",
            "truth",
            "--meshcat",
            &zmq,
            "--meshcat-scale",
            "3",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(stdout.contains(&format!("open {web}")), "{stdout}");
    let flight = shot(browser, &web, dir.path(), "flight");
    let n = empty.len();
    let changed = differing(&empty, &flight);
    assert!(
        changed > n / 200,
        "scene looks empty: {changed} of {n} pixels changed"
    );

    // Remove only the vehicle: the picture must change where it was.
    let mut c = rfr::meshcat::Client::connect(&zmq).unwrap();
    let quad = "/meshcat/rfr/quad";
    c.command(
        "delete",
        quad,
        &rfr::meshcat::Mp::map([
            ("type", rfr::meshcat::Mp::s("delete")),
            ("path", rfr::meshcat::Mp::s(quad)),
        ]),
    )
    .unwrap();
    let no_quad = shot(browser, &web, dir.path(), "no-quad");
    let vehicle = differing(&flight, &no_quad);
    assert!(
        vehicle > 200,
        "the vehicle covers only {vehicle} pixels (changed by the flight: {changed})"
    );
    eprintln!("scene: {changed} px changed, vehicle: {vehicle} px of {n}");
}
