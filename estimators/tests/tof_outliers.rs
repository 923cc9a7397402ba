//! ToF outliers against the MEKF's innovation gate (issue #6 gating, issue #11 "ToF
//! outliers"). A hovering filter at 1 m, exact IMU (no motion), ToF at the VL53L1x's
//! 40 Hz with outlier sequences chosen by hand. Found by `rfr sweep --perturb
//! tof-outliers` (seeds 6 and 7 hit the floor): an outlier as the very first reading,
//! while the height prior is still 1 m wide, passed the 5σ gate, collapsed the height
//! variance, and every true reading after it was gated for the rest of the flight.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::mekf::tof_std;
use estimators::tolerances as tol;
use estimators::{Mekf, MekfConfig, UpdateOutcome};
use linalg::{Quaternion, Vector3};

const G: f64 = 9.81;
const TRUE_HEIGHT: f64 = 1.0;
/// IMU samples (1 kHz) per ToF reading (40 Hz).
const IMU_PER_TOF: usize = 25;

fn hovering_filter() -> Mekf<f64> {
    Mekf::new(
        MekfConfig::default(),
        Vector3::new(0.0, 0.0, TRUE_HEIGHT),
        Quaternion::identity(),
    )
    .unwrap()
}

/// 25 ms of exact hover IMU, then one ToF reading `range`.
fn step(f: &mut Mekf<f64>, range: f64) -> UpdateOutcome {
    for _ in 0..IMU_PER_TOF {
        f.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), 1e-3)
            .unwrap();
    }
    f.update_tof(range, tof_std(TRUE_HEIGHT))
}

fn height(f: &Mekf<f64>) -> f64 {
    f.position()[2]
}

/// The sweep's failure: the first reading is an outlier 1.34 m above the truth. It is
/// fused (the prior says 1 m std); the truth is then gated — until the filter takes the
/// height as lost after `tof_reacquire_after` gated readings in a row and re-acquires it.
#[test]
fn an_outlier_fused_at_start_does_not_lock_the_truth_out() {
    let mut f = hovering_filter();
    let n = f.config().tof_reacquire_after as usize;
    assert!(n > 0);
    assert_eq!(step(&mut f, 2.34), UpdateOutcome::Fused, "wide prior");
    assert!((height(&f) - 2.34).abs() < tol::FUSED_PULL_M);
    for i in 0..(n - 1) {
        assert_eq!(
            step(&mut f, TRUE_HEIGHT),
            UpdateOutcome::Gated,
            "reading {i}"
        );
    }
    // The n-th gated reading in a row re-acquires the height.
    assert_eq!(step(&mut f, TRUE_HEIGHT), UpdateOutcome::Fused);
    assert_eq!(f.stats().tof_reacquired, 1);
    let err = (height(&f) - TRUE_HEIGHT).abs();
    assert!(
        err < tol::FUSED_PULL_M,
        "height error {err} m after re-acquisition"
    );
    // And it stays: 2 s of true readings are all fused.
    for _ in 0..80 {
        assert_eq!(step(&mut f, TRUE_HEIGHT), UpdateOutcome::Fused);
    }
    assert!((height(&f) - TRUE_HEIGHT).abs() < tol::FUSED_PULL_M);
    assert_eq!(f.stats().tof_reacquired, 1);
}

/// After convergence, isolated outliers and runs of up to `tof_reacquire_after − 1`
/// outliers (below the truth as well as above, down to 0 and up to the 4 m limit) are
/// all gated, and never trigger a re-acquisition: a fused true reading ends each run.
#[test]
fn outlier_runs_shorter_than_the_threshold_are_all_gated() {
    let mut f = hovering_filter();
    for _ in 0..40 {
        assert_eq!(step(&mut f, TRUE_HEIGHT), UpdateOutcome::Fused);
    }
    let n = f.config().tof_reacquire_after as usize;
    let outliers = [0.0, 0.3, 0.9, 1.1, 2.34, 3.2, 4.0];
    let mut gated = 0;
    for run in 1..n {
        for k in 0..run {
            let o = outliers[(run + k) % outliers.len()];
            assert_eq!(step(&mut f, o), UpdateOutcome::Gated, "run {run}, {o} m");
            gated += 1;
        }
        assert_eq!(step(&mut f, TRUE_HEIGHT), UpdateOutcome::Fused, "run {run}");
        let err = (height(&f) - TRUE_HEIGHT).abs();
        assert!(
            err < tol::TOF_OUTLIER_HOLD_M,
            "run {run}: height error {err} m"
        );
    }
    assert_eq!(f.stats().gated, gated);
    assert_eq!(f.stats().tof_reacquired, 0);
}

/// Out-of-range readings (beyond 4 m, negative) are rejected, not gated: they neither
/// count towards nor reset the run of gated readings.
#[test]
fn rejected_readings_do_not_count_as_gated() {
    let mut f = hovering_filter();
    for _ in 0..40 {
        step(&mut f, TRUE_HEIGHT);
    }
    let n = f.config().tof_reacquire_after as usize;
    for _ in 0..(n - 1) {
        assert_eq!(step(&mut f, 3.0), UpdateOutcome::Gated);
        assert!(matches!(step(&mut f, 9.0), UpdateOutcome::Rejected(_)));
    }
    assert_eq!(f.stats().tof_reacquired, 0);
    // One more gated reading completes the run: a persistent 2 m step is taken as the
    // new floor distance (the filter cannot tell a table from a lost estimate).
    assert_eq!(step(&mut f, 3.0), UpdateOutcome::Fused);
    assert_eq!(f.stats().tof_reacquired, 1);
    assert!((height(&f) - 3.0).abs() < tol::FUSED_PULL_M);
}

/// `tof_reacquire_after = 0` keeps the bare gate: the lock-out the sweep found. Only the
/// process noise lets the truth back in, once the height variance has grown to
/// (1.34 m / 5)²: here after 2.75 s of hover (measured: 110 gated readings), while seed 6 of
/// the sweep hit the floor 0.75 s after take-off.
#[test]
fn without_reacquisition_the_gate_locks_the_truth_out() {
    let c = MekfConfig {
        tof_reacquire_after: 0,
        ..MekfConfig::default()
    };
    let mut f = Mekf::new(
        c,
        Vector3::new(0.0, 0.0, TRUE_HEIGHT),
        Quaternion::identity(),
    )
    .unwrap();
    assert_eq!(step(&mut f, 2.34), UpdateOutcome::Fused);
    // 1 s: longer than the sweep's vehicle survived.
    for i in 0..40 {
        assert_eq!(
            step(&mut f, TRUE_HEIGHT),
            UpdateOutcome::Gated,
            "reading {i}"
        );
    }
    assert!((height(&f) - 2.34).abs() < tol::FUSED_PULL_M);
    assert_eq!(f.stats().tof_reacquired, 0);
}
