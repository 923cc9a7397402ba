//! Where the real-data tests find the shared Crazyflie logs, and what they do when they
//! cannot.
//!
//! `RFR_DATA` names the data folder, absolute or relative to the workspace root. Then:
//!
//! - `RFR_DATA` unset: the test prints why it is skipped and returns (`None`), so a
//!   plain `cargo test` on a machine without the data passes;
//! - `RFR_DATA` unset but `CI` set (any non-empty value): the test **fails** — CI must
//!   never pass a real-data test by skipping it;
//! - `RFR_DATA` set but a file the test needs missing: the test fails.

use std::path::{Path, PathBuf};

/// The environment variable that names the data folder.
pub const VAR: &str = "RFR_DATA";

/// Whether the `CI` environment variable is set to a non-empty value.
pub fn in_ci() -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty())
}

/// The data folder for the real-data test (or example) `what`: `None`, after printing a
/// skip reason, when `RFR_DATA` is unset; panics — failing the test — when `RFR_DATA` is
/// unset and `CI` is set.
pub fn data_dir(what: &str) -> Option<PathBuf> {
    let Some(v) = std::env::var_os(VAR) else {
        assert!(
            !in_ci(),
            "{what}: CI is set but RFR_DATA is not: a real-data test must not pass by \
             skipping in CI (set RFR_DATA to the shared data folder)"
        );
        eprintln!("skip {what}: RFR_DATA is not set");
        return None;
    };
    let p = PathBuf::from(v);
    Some(if p.is_absolute() {
        p
    } else {
        // This crate lives one folder below the workspace root, as the tests' crates do.
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
    })
}

/// `$RFR_DATA/<rel>` for the real-data test `what`: as [`data_dir`], and panics when
/// `RFR_DATA` is set but the file is missing.
pub fn data_file(what: &str, rel: &str) -> Option<PathBuf> {
    let p = data_dir(what)?.join(rel);
    assert!(
        p.is_file(),
        "RFR_DATA is set but {} is missing",
        p.display()
    );
    Some(p)
}

/// As [`data_dir`], and panics when `RFR_DATA` is set but any of the files `rels`
/// (relative to it) is missing.
pub fn data_dir_with(what: &str, rels: &[&str]) -> Option<PathBuf> {
    let d = data_dir(what)?;
    for rel in rels {
        let p = d.join(rel);
        assert!(
            p.is_file(),
            "RFR_DATA is set but {} is missing",
            p.display()
        );
    }
    Some(d)
}
