//! Replays every committed fuzz input (`fuzz/corpus/<target>/` seeds and whatever the
//! fixed-budget runs added, `fuzz/regressions/<target>/` inputs that once crashed)
//! through the harness on stable: CI's corpus replay (scripts/test.sh, step `fuzz`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

fn replay(target: &str, f: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut n = 0;
    for sub in ["corpus", "regressions"] {
        let d = root.join(sub).join(target);
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        let mut paths: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
        paths.sort();
        for p in paths {
            let bytes = std::fs::read(&p).unwrap();
            let r = std::panic::catch_unwind(|| f(&bytes));
            assert!(r.is_ok(), "{target}: input {} panicked", p.display());
            n += 1;
        }
    }
    assert!(n > 0, "{target}: no corpus under {}", root.display());
    println!("{target}: {n} inputs replayed");
}

#[test]
fn flightlog_parse() {
    replay("flightlog_parse", rfr_fuzz_harness::flightlog_parse);
}

#[test]
fn trajectory_csv() {
    replay("trajectory_csv", rfr_fuzz_harness::trajectory_csv);
}

#[test]
fn params_toml() {
    replay("params_toml", rfr_fuzz_harness::params_toml);
}

#[cfg(feature = "cli")]
#[test]
fn plan_toml() {
    replay("plan_toml", rfr_fuzz_harness::plan_toml);
}

#[test]
fn firmware_measurements() {
    // The firmware's statics are shared: this is the only test of this binary that
    // touches them.
    replay(
        "firmware_measurements",
        rfr_fuzz_harness::firmware_measurements,
    );
}
