//! Host side of the golden check (`cargo test --lib --target <host>`).
//!
//! Computes every golden case with the host's f32 arithmetic and compares the result with
//! the committed `src/golden.rs`; `RFR_BLESS=1` rewrites that file instead. Then runs the
//! whole harness on the host, which must pass too.

use crate::cases::VECTORS;
use crate::harness::{digest, run_all, Record, Sink, DIGEST_INIT};
use std::fmt::Write as _;
use std::path::Path;
use std::string::String;
use std::vec::Vec;

struct Collect(Vec<u32>);
impl Sink for Collect {
    fn push(&mut self, x: f32) {
        self.0.push(x.to_bits());
    }
}

/// The text `src/golden.rs` must have for the host's results.
fn render() -> String {
    let mut t = String::new();
    t.push_str(
        "//! Host f32 results of the golden on-target cases, as bit patterns.\n\
         //!\n\
         //! GENERATED — do not edit. Generator: `src/bless.rs`, run on the host with\n\
         //! `RFR_BLESS=1 cargo test --lib --target <host triple>` in firmware/stm32f405\n\
         //! (or `RFR_BLESS=1 bash scripts/check-drift.sh` at the root, which refreshes every\n\
         //! generated artefact). Inputs: the case functions in `src/cases/` (seeded\n\
         //! `rng::Lcg`, the recorded figure-8). `cargo test --lib --target <host triple>`\n\
         //! fails when this file is stale.\n\
         //! A case with a digest keeps only the FNV-1a digest of all its values\n\
         //! (`harness::digest`), their count, and a sample of its rows.\n\
         #![allow(clippy::unreadable_literal)]\n\n\
         use crate::harness::Golden;\n\n\
         /// The host's result of every golden case.\n\
         pub const GOLDEN: &[Golden] = &[\n",
    );
    let mut names = std::collections::BTreeSet::new();
    for group in VECTORS {
        for v in *group {
            assert!(
                names.insert(v.name),
                "duplicate golden case name {}",
                v.name
            );
            let mut c = Collect(Vec::new());
            (v.compute)(&mut c);
            let all = &c.0;
            let (digest, kept): (Option<u64>, Vec<u32>) = match v.record {
                Record::Full => (None, all.clone()),
                Record::Digest { .. } => {
                    assert_eq!(
                        v.tolerance.max_ulp, 0,
                        "{}: a digest admits no ULP; record it in full",
                        v.name
                    );
                    let d = all.iter().fold(DIGEST_INIT, |h, &b| digest(h, b));
                    let kept = (0..all.len())
                        .filter(|&n| v.record.sample_index(n).is_some())
                        .map(|n| all[n])
                        .collect();
                    (Some(d), kept)
                }
            };
            let _ = writeln!(t, "    Golden {{\n        name: \"{}\",", v.name);
            let _ = writeln!(t, "        len: {},", all.len());
            match (digest, v.record) {
                (Some(d), Record::Digest { row, every }) => {
                    let _ = writeln!(t, "        digest: Some({d:#018x}),");
                    let _ = writeln!(
                        t,
                        "        // Rows 0, {every}, {}, … of {row} values.",
                        2 * every
                    );
                }
                _ => t.push_str("        digest: None,\n"),
            }
            t.push_str("        values: &[\n");
            for chunk in kept.chunks(6) {
                t.push_str("           ");
                for b in chunk {
                    let _ = write!(t, " {b:#010x},");
                }
                t.push('\n');
            }
            t.push_str("        ],\n    },\n");
        }
    }
    t.push_str("];\n");
    t
}

#[test]
fn golden_file_is_current() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("src")
        .join("golden.rs");
    let want = render();
    if std::env::var_os("RFR_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &want).expect("write src/golden.rs");
        return;
    }
    let have = std::fs::read_to_string(&path).expect("read src/golden.rs");
    let first_diff = have
        .lines()
        .zip(want.lines())
        .position(|(a, b)| a != b)
        .map_or(have.lines().count().min(want.lines().count()) + 1, |i| {
            i + 1
        });
    assert!(
        have == want,
        "src/golden.rs is stale (first difference at line {first_diff}): the host's f32 \
         results or the case list changed. Review, then run \
         `RFR_BLESS=1 cargo test --lib --target <host triple>` in firmware/stm32f405"
    );
}

#[test]
fn every_case_passes_on_the_host() {
    if std::env::var_os("RFR_BLESS").is_some_and(|v| v == "1") {
        std::println!("blessing: the compiled-in golden table is the old one; run again to check");
        return;
    }
    let mut out = String::new();
    let s = run_all(&mut out);
    std::println!("{out}");
    assert_eq!(s.failed, 0, "{out}");
    assert!(s.passed > 0);
}
