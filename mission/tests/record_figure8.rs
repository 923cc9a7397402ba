//! The recording of the on-target replay's inputs (`mission::recording::figure8`) is
//! reproducible: this test regenerates it and fails when the committed
//! `firmware/stm32f405/src/cases/firmware_figure8.rs` differs (a change in `sim`,
//! `control` or the recorder). To accept a change on purpose:
//! `RFR_BLESS=1 cargo test -p mission --test record_figure8`, then re-bless the
//! runner's golden file (`RFR_BLESS=1 cargo test --lib --target <host>` in
//! firmware/stm32f405; `RFR_BLESS=1 bash scripts/check-drift.sh recording golden` does
//! both).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

#[test]
fn committed_recording_is_reproduced() {
    let rec = mission::recording::figure8().unwrap();
    let tol = mission::tolerances::RECORDED_FIGURE8_TRACKING_M;
    let worst = rec.worst_tracking_m;
    println!("recorded flight: worst tracking error after 1 s {worst:.4} m");
    assert!(
        worst <= tol,
        "the recorded flight leaves the figure-8 ({worst:.3} m > {tol} m)"
    );
    let text = rec.text;
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("firmware")
        .join("stm32f405")
        .join("src")
        .join("cases")
        .join("firmware_figure8.rs");
    if std::env::var_os("RFR_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&out, text).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&out).unwrap_or_default();
    let first_diff = have
        .lines()
        .zip(text.lines())
        .position(|(a, b)| a != b)
        .map_or(have.lines().count().min(text.lines().count()) + 1, |i| {
            i + 1
        });
    assert!(
        have == text,
        "{} differs from a fresh recording (first difference at line {first_diff}): sim, \
         control or the recorder changed. Review, then run `RFR_BLESS=1 cargo test -p \
         mission --test record_figure8` and re-bless the runner's golden file",
        out.display()
    );
}
