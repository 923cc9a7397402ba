//! Faults and bad input (issue #11): the failure modes that the Crazyflie firmware's own
//! estimator met in the field, replayed on rfr's filters in f32 (the firmware's type),
//! and property tests over every entry point with NaN, ±∞, subnormal and huge inputs.
//!
//! Crazyflie-firmware issue numbers are cited per test (github.com/bitcraze/
//! crazyflie-firmware/issues/N). RELIABILITY.md lists each fault, rfr's behaviour and
//! the test here that shows it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::mekf::{MekfStats, RejectReason};
use estimators::{FilterError, Madgwick, Mahony, Mekf, MekfConfig, UpdateOutcome};
use linalg::{Quaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Tolerances of this file (each with its reason).
mod tol {
    /// Unit norm of an f32 quaternion after re-normalisation: a few f32 ε (1.2e-7).
    pub const UNIT_NORM_F32: f32 = 1e-5;
    /// Bound on one position correction relative to `gate_sigma · σ_prior`: the gate
    /// admits |y| ≤ g·√s and the correction is P_ii·y/s ≤ g·√P_ii; 1 % covers the
    /// first-order attitude term and f32 rounding.
    pub const GATE_JUMP_MARGIN: f32 = 1.01;
    /// Position error after mocap returns (m): 100 Hz positions with 1 cm std for 5 s
    /// average the error down well below the measurement std.
    pub const RECONVERGED_M: f32 = 0.01;
    /// Horizontal drift allowed on the ground under a stuck flow sensor (m): 10 cm is
    /// what a take-off position error can be without hitting anything nearby.
    pub const GROUND_DRIFT_M: f32 = 0.1;
}

const G: f32 = 9.81;

/// testkit's seeded generator with standard-normal draws (Box–Muller) for the noise.
struct Rng(testkit::XorShift);
impl Rng {
    fn new(seed: u64) -> Self {
        Self(testkit::XorShift::new(seed))
    }
    fn normal(&mut self) -> f32 {
        let (u, v) = (self.0.uniform(), self.0.uniform());
        ((-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()) as f32
    }
}

fn mekf_at(q: Quaternion<f32>, cfg: MekfConfig<f32>) -> Mekf<f32> {
    Mekf::new(cfg, Vector3::new(0.0, 0.0, 1.0), q).unwrap()
}

/// Everything the filter exposes is finite, the covariance is symmetric, its diagonal
/// within the configured bounds, and the attitude a unit quaternion.
fn assert_sane(f: &Mekf<f32>, what: &str) {
    let p = f.covariance();
    let c = f.config();
    for i in 0..9 {
        let d = p.data[i][i];
        assert!(
            d.is_finite() && d >= c.cov_min && d <= c.cov_max,
            "{what}: P[{i}][{i}] = {d} outside [{}, {}]",
            c.cov_min,
            c.cov_max
        );
        for j in 0..9 {
            assert!(p.data[i][j].is_finite(), "{what}: P[{i}][{j}] not finite");
            assert_eq!(p.data[i][j], p.data[j][i], "{what}: P not symmetric");
        }
    }
    assert!(f.state().is_finite(), "{what}: state {:?}", f.state());
    let q = f.attitude();
    assert!(
        q.is_finite() && (q.norm() - 1.0).abs() < tol::UNIT_NORM_F32,
        "{what}: attitude {q:?}"
    );
    assert!(f.rotation().is_finite(), "{what}: rotation");
}

fn hover_imu(f: &mut Mekf<f32>, n: usize) {
    for _ in 0..n {
        f.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), 0.001)
            .unwrap();
    }
}

// ------------------------------------------------------------- firmware issue #182

/// crazyflie-firmware #182: the ToF model used `acos(R22)` / `1/cos` with R22 computed
/// slightly above 1 in f32 near level flight, which gave NaN. rfr computes R22 as
/// `1 − 2(x² + y²)` (never above 1 for any f32 quaternion, checked below over random
/// near-level attitudes), clamps it before `acos` in the cone model, and refuses the
/// update when R22 ≤ `tof_min_r22` (tilt beyond ≈84°). Attitudes: exactly level, 1e-7…1e-3
/// rad off level about random axes, and 80°…90° tilts; both ToF models.
#[test]
fn tof_update_finite_at_level_and_near_90_degrees_firmware_182() {
    let mut rng = Rng::new(0x182);
    let mut attitudes = vec![
        Quaternion::identity(),
        Quaternion::new(1.0, 1e-20, -1e-20, 0.3),
    ];
    for k in 0..200 {
        let angle = 10f32.powf(-7.0 + 4.0 * (k as f32) / 200.0);
        let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        attitudes.push(Quaternion::exp(&(axis.normalize() * angle)));
    }
    for deg in [
        80.0f32, 83.0, 84.0, 84.26, 84.27, 85.0, 89.0, 89.99, 90.0, 90.01,
    ] {
        attitudes.push(Quaternion::exp(&Vector3::new(deg.to_radians(), 0.0, 0.0)));
        attitudes.push(Quaternion::exp(&Vector3::new(0.0, -deg.to_radians(), 0.0)));
    }
    let cone = MekfConfig {
        tof_cone_half_angle: 7.5f32.to_radians(),
        ..MekfConfig::default()
    };
    for cfg in [MekfConfig::default(), cone] {
        for q in &attitudes {
            let mut f = mekf_at(*q, cfg);
            let r22 = f.rotation()[(2, 2)];
            assert!(r22 <= 1.0, "R22 = {r22} > 1 for {q:?}");
            let before = *f.stats();
            let out = f.update_tof(1.0, 0.0025);
            assert_sane(&f, "tof at level/tilt");
            if r22 <= cfg.tof_min_r22 {
                assert_eq!(out, UpdateOutcome::Rejected(RejectReason::OutOfRange));
                assert_eq!(
                    f.stats().rejected_out_of_range,
                    before.rejected_out_of_range + 1
                );
            } else {
                assert_ne!(out, UpdateOutcome::Rejected(RejectReason::Numeric), "{q:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None,
 rng_seed: RngSeed::Fixed(1114113), ..ProptestConfig::default() })]
    /// #182, as a property: no f32 unit quaternion has R22 > 1 or a non-finite ToF update.
    #[test]
    fn r22_never_exceeds_one_in_f32(w in -1f32..1.0, x in -1e-3f32..1e-3, y in -1e-3f32..1e-3, z in -1f32..1.0) {
        if let Some(q) = Quaternion::new(w, x, y, z).try_normalize() {
            let mut f = mekf_at(q, MekfConfig { tof_cone_half_angle: 0.13, ..MekfConfig::default() });
            prop_assert!(f.rotation()[(2, 2)] <= 1.0);
            f.update_tof(0.7, 0.0025);
            prop_assert!(f.state().is_finite());
        }
    }
}

// ------------------------------------------------------------- firmware issue #453

/// crazyflie-firmware #453: a zero (or non-unit) quaternion as initial attitude or reset
/// value made the estimator produce NaN. rfr: `Mekf::new`, `Mahony::set_attitude` and
/// `Madgwick::set_attitude` refuse a zero, non-finite or overflowing quaternion with
/// `FilterError::InvalidQuaternion` (the filter keeps its previous attitude), and
/// normalise any other one.
#[test]
fn zero_or_non_unit_initial_quaternion_firmware_453() {
    let bad = [
        Quaternion::new(0.0f32, 0.0, 0.0, 0.0),
        Quaternion::new(-0.0, 0.0, -0.0, 0.0),
        Quaternion::new(f32::NAN, 0.0, 0.0, 0.0),
        Quaternion::new(1.0, f32::INFINITY, 0.0, 0.0),
        Quaternion::new(1e-45, 0.0, 0.0, 0.0),
        Quaternion::new(3e38, 3e38, 0.0, 0.0),
    ];
    let non_unit = [
        Quaternion::new(2.0f32, 0.0, 0.0, 0.0),
        Quaternion::new(0.1, 0.2, -0.3, 0.4),
        Quaternion::new(1e-18, 0.0, 1e-18, 0.0),
        Quaternion::new(1e18, 0.0, 0.0, -1e18),
        Quaternion::new(-1.0, 0.0, 0.0, 0.0),
    ];
    for q in bad {
        let r = Mekf::new(MekfConfig::<f32>::default(), Vector3::zeros(), q);
        match r {
            Err(FilterError::InvalidQuaternion) => {}
            Ok(f) => panic!("accepted {q:?} as attitude {:?}", f.attitude()),
            Err(e) => panic!("{q:?}: wrong error {e:?}"),
        }
        let mut m = Mahony::<f32>::default();
        let level = m.attitude();
        assert_eq!(m.set_attitude(q), Err(FilterError::InvalidQuaternion));
        assert_eq!(
            m.attitude(),
            level,
            "Mahony changed its attitude on refusal"
        );
        let mut g = Madgwick::<f32>::new(0.1);
        assert_eq!(g.set_attitude(q), Err(FilterError::InvalidQuaternion));
        assert_eq!(g.attitude(), level);
    }
    for q in non_unit {
        let mut f = Mekf::new(MekfConfig::<f32>::default(), Vector3::zeros(), q)
            .unwrap_or_else(|e| panic!("{q:?} refused: {e:?}"));
        assert_sane(&f, "non-unit initial attitude");
        hover_imu(&mut f, 100);
        f.update_tof(1.0, 0.0025);
        assert_sane(&f, "after a prediction and an update");
        let mut m = Mahony::<f32>::default();
        m.set_attitude(q).unwrap();
        assert!((m.attitude().norm() - 1.0).abs() < tol::UNIT_NORM_F32);
    }
}

// ------------------------------------------------------------- firmware issue #320

/// The #320 scenario in f32: hovering with a noisy IMU (gyro 5 mrad/s, accelerometer
/// 0.05 m/s² white noise per 1 kHz sample), 5 s of 100 Hz mocap (1 cm), then 60 s with
/// no position at all. Returns the filter at the end of the outage, the truth, the noise
/// generator and the largest `|P_ij| / √(P_ii P_jj)` seen (above 1:
/// the covariance is no longer positive semi-definite).
fn outage_60_s() -> (Mekf<f32>, Vector3<f32>, Rng, f32) {
    let truth = Vector3::new(0.3f32, -0.2, 1.0);
    let mut f = Mekf::new(MekfConfig::<f32>::default(), truth, Quaternion::identity()).unwrap();
    let mut rng = Rng::new(320);
    for ms in 0..5000 {
        noisy_hover_imu(&mut f, &mut rng);
        if ms % 10 == 0 {
            f.update_position(&mocap(truth, &mut rng), 0.01);
        }
    }
    assert!((f.position() - truth).norm() < tol::RECONVERGED_M);
    let mut worst_corr = 0.0f32;
    for ms in 0..60_000 {
        noisy_hover_imu(&mut f, &mut rng);
        if ms % 100 == 0 {
            assert_sane(&f, "while unobserved");
            let c = f.covariance();
            for i in 0..9 {
                for j in 0..i {
                    let r = c.data[i][j].abs() / (c.data[i][i] * c.data[j][j]).sqrt();
                    worst_corr = worst_corr.max(r);
                }
            }
        }
    }
    (f, truth, rng, worst_corr)
}

fn noisy_hover_imu(f: &mut Mekf<f32>, rng: &mut Rng) {
    let gyro = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 5e-3;
    let acc =
        Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.05 + Vector3::new(0.0, 0.0, G);
    f.add_imu(&gyro, &acc, 0.001).unwrap();
}

fn mocap(truth: Vector3<f32>, rng: &mut Rng) -> Vector3<f32> {
    truth + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.01
}

/// crazyflie-firmware #320 (covariance capped at its bound while positioning was lost,
/// crash on recovery), first half: 60 s without positions keep every covariance entry
/// finite and its diagonal within `[cov_min, cov_max]`, the state finite (checked every
/// 100 ms in `outage_60_s`).
#[test]
fn positioning_lost_60_s_stays_bounded_firmware_320() {
    let (f, truth, _, _) = outage_60_s();
    assert_sane(&f, "end of the outage");
    let drift = (f.position() - truth).norm();
    println!("#320: drift after 60 s without positions: {drift:.1} m");
    assert!(
        drift > 0.05,
        "the outage did not move the estimate ({drift} m): test too weak"
    );
}

/// crazyflie-firmware #320, second half: when positions return after the 60 s outage the
/// filter must re-converge, and no fused measurement may move the estimate further than the
/// gate admits (`gate_sigma · σ_prior` on every axis). Found by this suite: the entry-wise
/// covariance clamp left correlations above 1 (|P_xz| = 100 = P_zz with P_xx ≈ 1), so fused
/// z scalars moved x by ≈10 m per update, while x/y — dead-reckoned ≈110 m away with the
/// noise draws of the time, beyond the gate at the capped covariance (5 · √100 = 50 m) —
/// were gated for good (testkit's draws give 21.5 m, still gated until the supervisor steps
/// in). Fixed: the bound pass scales rows/columns (P stays positive semi-definite), and the
/// supervisor re-initialises at the measured position once position scalars keep being
/// gated. That re-initialisation is the one jump allowed: it is counted in
/// `supervisor_resets` (exactly one here) and it moves the estimate onto the measurement
/// rather than by a fused innovation.
#[test]
fn positioning_restored_after_60_s_reconverges_firmware_320() {
    let (mut f, truth, mut rng, worst_corr) = outage_60_s();
    assert!(
        worst_corr <= 1.0 + 1e-3,
        "covariance not positive semi-definite during the outage: correlation {worst_corr}"
    );
    let gate = f.config().gate_sigma;
    let resets_before = f.stats().supervisor_resets;
    for ms in 0..5000 {
        noisy_hover_imu(&mut f, &mut rng);
        if ms % 10 == 0 {
            let sigma: Vec<f32> = (0..3).map(|i| f.covariance().data[i][i].sqrt()).collect();
            let before = f.position();
            let resets = f.stats().supervisor_resets;
            let out = f.update_position(&mocap(truth, &mut rng), 0.01);
            if f.stats().supervisor_resets != resets {
                continue; // the counted re-initialisation onto the measurement
            }
            let jump = f.position() - before;
            for i in 0..3 {
                assert!(
                    jump[i].abs() <= gate * sigma[i] * tol::GATE_JUMP_MARGIN,
                    "{ms} ms after return, axis {i}: jump {} m > gate {gate} × σ {} m ({out:?})",
                    jump[i],
                    sigma[i]
                );
            }
        }
    }
    assert_eq!(
        f.stats().supervisor_resets - resets_before,
        1,
        "expected exactly one supervisor re-initialisation after the outage"
    );
    let err = (f.position() - truth).norm();
    assert!(
        err < tol::RECONVERGED_M,
        "not re-converged 5 s after positions returned: {err} m"
    );
}

/// #320, the edge rfr does not cover: positions that return further from the estimate
/// than the gate admits at the capped covariance (`gate_sigma · √cov_max` = 50 m with the
/// firmware's values) are gated forever, so the filter never re-converges by itself —
/// the firmware's `est_reset` (or `Mekf::new`) is needed. This test pins the behaviour
/// so that a change to it is a decision, not an accident.
#[test]
fn positions_beyond_the_capped_gate_are_refused_not_fused() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    let mut p = *f.covariance();
    for i in 0..3 {
        p.data[i][i] = 100.0;
    }
    f.set_covariance(&p);
    let before = f.position();
    let out = f.update_position(&Vector3::new(60.0, 0.0, 0.0), 0.01);
    assert_eq!(out[0], UpdateOutcome::Gated);
    assert_eq!(f.position()[0], before[0]);
    let out = f.update_position(&Vector3::new(40.0, 0.0, 0.0), 0.01);
    assert_eq!(out[0], UpdateOutcome::Fused);
    assert_sane(&f, "capped covariance, 40 m correction");
}

// ------------------------------------------------------------- firmware issue #635

/// crazyflie-firmware #635: all-zero sensor packets (a sensor that stopped, a driver that
/// enqueued zeroed structs). rfr: an all-zero IMU sample is a valid "free fall" reading
/// and is integrated (finite, bounded); all-zero flow/position packets carry a zero std
/// and are refused as non-finite noise (counted, state untouched); a zero ToF range is in
/// range and used. Constant plausible packets afterwards are fused.
#[test]
fn all_zero_and_constant_packets_firmware_635() {
    let mut f = mekf_at(Quaternion::identity(), MekfConfig::default());
    let before: MekfStats = *f.stats();
    for k in 0..2000 {
        f.add_imu(&Vector3::zeros(), &Vector3::zeros(), 0.001)
            .unwrap();
        if k % 10 == 0 {
            let x = *f.state();
            assert_eq!(
                f.update_flow(0.0, 0.0, 0.0, 0.0),
                [UpdateOutcome::Rejected(RejectReason::NonFinite); 2]
            );
            assert_eq!(
                f.update_position(&Vector3::zeros(), 0.0),
                [UpdateOutcome::Rejected(RejectReason::NonFinite); 3]
            );
            assert_eq!(*f.state(), x);
            f.update_tof(0.0, 0.0025);
            assert_sane(&f, "all-zero packets");
        }
    }
    assert_eq!(
        f.stats().rejected_non_finite,
        before.rejected_non_finite + 400
    );
    let fused = f.stats().fused;
    for k in 0..1000 {
        f.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), 0.001)
            .unwrap();
        if k % 10 == 0 {
            f.update_flow(0.0, 0.0, 0.2, 0.01);
            f.update_tof(1.0, 0.0025);
        }
    }
    assert_sane(&f, "constant packets");
    assert!(f.stats().fused > fused, "constant packets never fused");
}

/// Zero-IMU bursts of increasing length while hovering at 1 m with ToF and mocap, then
/// normal data for 10 s: returns the final position error (m).
fn zero_imu_burst(burst_ms: usize) -> f32 {
    let truth = Vector3::new(0.0f32, 0.0, 1.0);
    let mut f = mekf_at(Quaternion::identity(), MekfConfig::default());
    for k in 0..(burst_ms + 10_000) {
        let acc = if k < burst_ms {
            Vector3::zeros()
        } else {
            Vector3::new(0.0, 0.0, G)
        };
        f.add_imu(&Vector3::zeros(), &acc, 0.001).unwrap();
        if k % 10 == 0 {
            f.update_tof(1.0, 0.0025);
            f.update_position(&truth, 0.01);
        }
    }
    assert_sane(&f, "after a zero-IMU burst");
    println!(
        "zero-IMU burst of {burst_ms} ms, 10 s later: position {:?}, velocity {:?}, {:?}",
        f.position(),
        f.velocity_body(),
        f.stats()
    );
    (f.position() - truth).norm()
}

/// #635 with position and ToF present: a 100 ms burst of all-zero IMU packets (the
/// filter sees free fall) is corrected by the measurements.
#[test]
fn short_zero_imu_burst_recovers_firmware_635() {
    let err = zero_imu_burst(100);
    assert!(
        err < tol::RECONVERGED_M,
        "100 ms burst: still {err} m off after 10 s"
    );
}

/// #635: a 2 s burst of all-zero IMU packets drives the estimate to ≈ −20 m/s, beyond
/// the innovation gate of the mocap and ToF scalars. Found by this suite (the height
/// saw-toothed between ToF re-acquisitions for good); fixed by the MEKF's state
/// supervisor (`supervisor_max_velocity`, the firmware's kalman supervisor, plus the
/// gated-position and ToF re-loss triggers; `estimators/tests/supervisor.rs`).
#[test]
fn long_zero_imu_burst_recovers_firmware_635() {
    let err = zero_imu_burst(2000);
    assert!(
        err < tol::RECONVERGED_M,
        "2 s burst: still {err} m off after 10 s"
    );
}

// ------------------------------------------------------------- firmware issue #617

/// crazyflie-firmware #617: the flow sensor reports motion while the vehicle stands on a
/// dark floor (ToF ≈ 1 cm, below the flow model's 0.1 m height clamp). rfr has no
/// on-ground flow check: the stuck 3 px/10 ms readings are gated at first, then — as the
/// unobserved velocity variance grows — partly fused, and the position drifts. What is
/// asserted: the filter stays finite and bounded and the refusals are counted; the drift
/// after 10 s is printed (RELIABILITY.md records it as a limitation).
#[test]
fn stuck_flow_on_the_ground_firmware_617() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::new(0.0, 0.0, 0.01),
        Quaternion::identity(),
    )
    .unwrap();
    f.set_flying(false);
    let mut rng = Rng::new(617);
    for k in 0..10_000 {
        let acc = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.02
            + Vector3::new(0.0, 0.0, G);
        f.add_imu(&Vector3::zeros(), &acc, 0.001).unwrap();
        if k % 10 == 0 {
            f.update_flow(3.0, -3.0, 0.2, 0.01);
            f.update_tof(0.01, 0.0025);
        }
        if k % 500 == 0 {
            assert_sane(&f, "stuck flow on the ground");
        }
    }
    let s = f.stats();
    let p = f.position();
    let drift = (p[0] * p[0] + p[1] * p[1]).sqrt();
    println!(
        "#617: stuck flow 3 px per 10 ms on the ground for 10 s: fused {}, gated {}, \
         horizontal drift {drift:.3} m",
        s.fused, s.gated
    );
    // Counted as gated today; a fix that refuses flow on the ground counts it as
    // out of range instead — either way the fault is counted.
    assert!(
        s.gated + s.rejected_out_of_range > 0,
        "stuck flow never gated or refused"
    );
    assert_sane(&f, "after 10 s of stuck flow");
}

/// #617: standing on the ground (not flying, ToF 1 cm), 10 s of a stuck flow sensor
/// moved the horizontal estimate ≈8 m (measured 8.3 m) when rfr fused flow on the
/// ground, so the vehicle would have taken off chasing it. Fixed: flow is refused while
/// not flying (counted as out of range).
#[test]
fn stuck_flow_on_the_ground_does_not_move_the_estimate_firmware_617() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::new(0.0, 0.0, 0.01),
        Quaternion::identity(),
    )
    .unwrap();
    f.set_flying(false);
    for k in 0..10_000 {
        f.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), 0.001)
            .unwrap();
        if k % 10 == 0 {
            f.update_flow(3.0, -3.0, 0.2, 0.01);
            f.update_tof(0.01, 0.0025);
        }
    }
    let p = f.position();
    let drift = (p[0] * p[0] + p[1] * p[1]).sqrt();
    assert!(
        drift < tol::GROUND_DRIFT_M,
        "stuck flow moved the estimate {drift} m on the ground"
    );
}

// ------------------------------------------------------------------ ToF out of range

/// ToF out of range: the VL53L1x reports 8.19 m (or garbage) without a target, negative
/// values come from a bad offset calibration. Refused (`OutOfRange` or `NonFinite`),
/// counted, state untouched; 4 m (the configured limit) is still used.
#[test]
fn tof_out_of_range_is_refused_and_counted() {
    let mut f = mekf_at(Quaternion::identity(), MekfConfig::default());
    hover_imu(&mut f, 100);
    for (range, std, want) in [
        (8.19f32, 0.2, RejectReason::OutOfRange),
        (4.0001, 0.2, RejectReason::OutOfRange),
        (-0.01, 0.0025, RejectReason::OutOfRange),
        (-1e30, 0.0025, RejectReason::OutOfRange),
        (f32::MAX, 0.0025, RejectReason::OutOfRange),
        (f32::NAN, 0.0025, RejectReason::NonFinite),
        (f32::INFINITY, 0.0025, RejectReason::NonFinite),
        (1.0, 0.0, RejectReason::NonFinite),
        (1.0, -0.1, RejectReason::NonFinite),
        (1.0, f32::NAN, RejectReason::NonFinite),
    ] {
        let (x, s) = (*f.state(), *f.stats());
        assert_eq!(
            f.update_tof(range, std),
            UpdateOutcome::Rejected(want),
            "{range} ± {std}"
        );
        assert_eq!(*f.state(), x);
        let counted = match want {
            RejectReason::OutOfRange => f.stats().rejected_out_of_range - s.rejected_out_of_range,
            _ => f.stats().rejected_non_finite - s.rejected_non_finite,
        };
        assert_eq!(counted, 1, "{range}: not counted");
    }
    assert_ne!(
        f.update_tof(4.0, 0.2),
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_sane(&f, "after ToF faults");
}

// ------------------------------------------------------------------- property tests

/// A value drawn from what a broken sensor or bus can deliver.
fn nasty() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10f32..10.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => prop_oneof![Just(1e-40f32), Just(-1e-45f32), Just(f32::MIN_POSITIVE)],
        1 => prop_oneof![Just(3e38f32), Just(-3e38f32), Just(1e20f32), Just(f32::MAX)],
        1 => any::<f32>(),
    ]
}

fn v3() -> impl Strategy<Value = Vector3<f32>> {
    (nasty(), nasty(), nasty()).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

#[derive(Clone, Debug)]
enum Op {
    Imu(Vector3<f32>, Vector3<f32>, f32),
    Position(Vector3<f32>, f32),
    PositionVector(Vector3<f32>, f32),
    Tof(f32, f32),
    Flow(f32, f32, f32, f32),
    Yaw(f32, f32),
    Flying(bool),
}

fn op() -> impl Strategy<Value = Op> {
    let dt = prop_oneof![4 => Just(0.001f32), 1 => nasty()];
    prop_oneof![
        4 => (v3(), v3(), dt).prop_map(|(g, a, dt)| Op::Imu(g, a, dt)),
        1 => (v3(), nasty()).prop_map(|(p, s)| Op::Position(p, s)),
        1 => (v3(), nasty()).prop_map(|(p, s)| Op::PositionVector(p, s)),
        1 => (nasty(), nasty()).prop_map(|(r, s)| Op::Tof(r, s)),
        1 => (nasty(), nasty(), nasty(), nasty()).prop_map(|(a, b, s, dt)| Op::Flow(a, b, s, dt)),
        1 => (nasty(), nasty()).prop_map(|(y, s)| Op::Yaw(y, s)),
        1 => any::<bool>().prop_map(Op::Flying),
    ]
}

fn rejected_total(s: &MekfStats) -> u32 {
    s.rejected_non_finite + s.rejected_out_of_range + s.rejected_numeric + s.gated + s.fused
}

fn has_non_finite(v: &[f32]) -> bool {
    v.iter().any(|x| !x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None,
 rng_seed: RngSeed::Fixed(1114114), ..ProptestConfig::default() })]

    /// Every MEKF entry point, any sequence, any values: the filter stays sane, a
    /// non-finite input never changes the state and is counted, and every measurement
    /// call ends in exactly one counter per scalar (or one rejection per call).
    #[test]
    fn mekf_survives_any_input(ops in prop::collection::vec(op(), 1..60)) {
        let mut f = mekf_at(Quaternion::identity(), MekfConfig::default());
        for op in ops {
            let s0 = *f.stats();
            let x0 = *f.state();
            let q0 = f.attitude();
            let nonfinite = match &op {
                Op::Imu(g, a, dt) => {
                    let r = f.add_imu(g, a, *dt);
                    let bad = has_non_finite(&[g[0], g[1], g[2], a[0], a[1], a[2]]);
                    if bad && r.is_ok() {
                        prop_assert!(false, "non-finite IMU accepted");
                    }
                    bad
                }
                Op::Position(p, s) => {
                    let out = f.update_position(p, *s);
                    let d = rejected_total(f.stats()) - rejected_total(&s0);
                    prop_assert!(d == 1 || d == 3, "{d} counts for {out:?}");
                    has_non_finite(&[p[0], p[1], p[2], *s])
                }
                Op::PositionVector(p, s) => {
                    f.update_position_vector(p, *s);
                    has_non_finite(&[p[0], p[1], p[2], *s])
                }
                Op::Tof(r, s) => {
                    f.update_tof(*r, *s);
                    prop_assert_eq!(rejected_total(f.stats()) - rejected_total(&s0), 1);
                    has_non_finite(&[*r, *s])
                }
                Op::Flow(a, b, s, dt) => {
                    f.update_flow(*a, *b, *s, *dt);
                    let d = rejected_total(f.stats()) - rejected_total(&s0);
                    prop_assert!(d == 1 || d == 2);
                    has_non_finite(&[*a, *b, *s])
                }
                Op::Yaw(y, s) => {
                    f.update_yaw(*y, *s);
                    prop_assert_eq!(rejected_total(f.stats()) - rejected_total(&s0), 1);
                    has_non_finite(&[*y, *s])
                }
                Op::Flying(b) => {
                    f.set_flying(*b);
                    false
                }
            };
            if nonfinite {
                prop_assert_eq!(*f.state(), x0, "non-finite input changed the state");
                prop_assert_eq!(f.attitude(), q0);
                prop_assert!(
                    f.stats().rejected_non_finite == s0.rejected_non_finite + 1
                        || matches!(op, Op::Imu(_, _, dt) if !(dt.is_finite() && dt > 0.0 && dt <= 1.0)),
                    "non-finite input not counted: {:?}", op
                );
            }
            assert_sane(&f, "after an arbitrary input");
        }
    }

    /// Mahony and Madgwick: any gyro/acc/dt gives `Ok` with a unit attitude, or an error
    /// with the state unchanged; non-finite input is always an error.
    #[test]
    fn complementary_filters_survive_any_input(
        steps in prop::collection::vec((v3(), v3(), prop_oneof![3 => Just(0.002f32), 1 => nasty()]), 1..40),
        two_kp in prop_oneof![Just(0.8f32), nasty()],
    ) {
        let mut m = Mahony::new(two_kp, 0.002);
        let mut g = Madgwick::new(0.1f32);
        for (w, a, dt) in steps {
            let bad = has_non_finite(&[w[0], w[1], w[2], a[0], a[1], a[2], dt]);
            let (qm, qg, im) = (m.attitude(), g.attitude(), m.integral());
            match m.update(&w, &a, dt) {
                Ok(()) => {
                    prop_assert!(!bad, "Mahony accepted non-finite input");
                    let q = m.attitude();
                    prop_assert!(q.is_finite() && (q.norm() - 1.0).abs() < tol::UNIT_NORM_F32,
                        "Mahony attitude {:?} (gain {two_kp})", q);
                    prop_assert!(m.integral().is_finite());
                }
                Err(_) => {
                    prop_assert_eq!(m.attitude(), qm);
                    prop_assert_eq!(m.integral(), im);
                }
            }
            match g.update(&w, &a, dt) {
                Ok(()) => {
                    prop_assert!(!bad, "Madgwick accepted non-finite input");
                    let q = g.attitude();
                    prop_assert!(q.is_finite() && (q.norm() - 1.0).abs() < tol::UNIT_NORM_F32,
                        "Madgwick attitude {:?}", q);
                }
                Err(_) => prop_assert_eq!(g.attitude(), qg),
            }
        }
    }

    /// Invalid configurations are refused, never half-built (any single field nasty).
    #[test]
    fn mekf_config_with_nasty_field_is_refused_or_sane(field in 0usize..12, v in nasty()) {
        let mut c = MekfConfig::<f32>::default();
        match field {
            0 => c.predict_rate_hz = v,
            1 => c.proc_noise_acc_xy = v,
            2 => c.proc_noise_acc_z = v,
            3 => c.meas_noise_gyro_roll_pitch = v,
            4 => c.init_std_xy = v,
            5 => c.init_std_z = v,
            6 => c.cov_min = v,
            7 => c.cov_max = v,
            8 => c.gate_sigma = v,
            9 => c.tof_max_range = v,
            10 => c.attitude_reversion = v,
            _ => c.flow_max_pixels = v,
        }
        match Mekf::new(c, Vector3::new(0.0, 0.0, 1.0), Quaternion::identity()) {
            Err(e) => prop_assert_eq!(e, FilterError::InvalidConfig),
            Ok(mut f) => {
                prop_assert!(!v.is_nan(), "NaN config field {field} accepted");
                hover_imu(&mut f, 30);
                f.update_tof(1.0, 0.0025);
                f.update_flow(0.5, 0.5, 0.2, 0.01);
                prop_assert!(f.state().is_finite() && f.covariance().is_finite(),
                    "field {field} = {v}: state {:?}", f.state());
            }
        }
    }
}
