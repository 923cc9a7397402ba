//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod openloop;
pub mod tolerances;

use planning::Piece;
use std::path::PathBuf;

/// `$RFR_DATA/<rel>` under the shared policy of [`testkit::data`]: `None` (after printing
/// the skip reason) when `RFR_DATA` is unset, a failure when it is set but the file is
/// missing or when `CI` is set without it.
pub fn data_file(rel: &str) -> Option<PathBuf> {
    testkit::data_file(rel, rel)
}

/// Aggressive smooth test pieces (1 s, |a| up to ≈ 10 m/s², yaw turning), from a
/// deterministic pseudo-random sequence.
pub fn test_pieces() -> Vec<Piece<f64>> {
    let mut rng = testkit::XorShift::new(0x2545_f491);
    let mut rnd = move || rng.symmetric();
    (0..8)
        .map(|_| {
            let mut p = Piece::<f64>::default();
            for a in 0..4 {
                for i in 1..8 {
                    p.p[a][i] = rnd() * [2.0, 2.0, 1.0, 1.5][a] / (i as f64);
                }
            }
            p.duration = 1.0;
            p
        })
        .collect()
}
