//! Faults and bad input (issue #11) through the firmware's C ABI functions, called on
//! the host exactly as the Crazyflie's stabilizer task calls them: bursts of 20 mixed
//! queue entries in one tick and ticks with none, all-zero packets, zero quaternions,
//! out-of-range ToF, a 60 s positioning outage, and property tests with NaN/±∞/subnormal/
//! huge values and arbitrary bytes in every entry. What must hold: every `state_t` and
//! `control_t` written is finite, the motor forces logged are within `[0, THRUST_MAX]`,
//! and every refused input is counted in the `rfr` log. RELIABILITY.md lists each fault.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware::abi::*;
use firmware::app::{self, RfrLog};
use firmware::ffi::*;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::sync::{Mutex, MutexGuard};

/// The ABI's state is global: every test holds this lock and starts from `reset_all`.
static LOCK: Mutex<()> = Mutex::new(());

fn fresh() -> MutexGuard<'static, ()> {
    let g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    app::reset_all();
    rfr_controller_init();
    rfr_estimator_init();
    g
}

fn hover_setpoint(z: f32) -> RfrSetpoint {
    let mut sp = RfrSetpoint::default();
    sp.position.z = z;
    sp.mode.x = MODE_ABS;
    sp.mode.y = MODE_ABS;
    sp.mode.z = MODE_ABS;
    sp.mode.yaw = MODE_ABS;
    sp
}

fn est_step(st: &mut RfrState, t: u32) {
    // SAFETY: a valid reference.
    unsafe { rfr_estimator_step(st, t) }
}

fn ctrl_step(c: &mut RfrControl, sp: &RfrSetpoint, se: &RfrSensorData, st: &RfrState, t: u32) {
    // SAFETY: valid references.
    unsafe { rfr_controller_step(c, sp, se, st, t) }
}

fn push(m: &RfrMeasurement) -> bool {
    // SAFETY: a valid reference.
    unsafe { rfr_estimator_push_measurement(m) }
}

fn state_finite(s: &RfrState) -> bool {
    let q = &s.attitude_quaternion;
    [
        s.attitude.roll,
        s.attitude.pitch,
        s.attitude.yaw,
        q.x,
        q.y,
        q.z,
        q.w,
        s.position.x,
        s.position.y,
        s.position.z,
        s.velocity.x,
        s.velocity.y,
        s.velocity.z,
        s.acc.x,
        s.acc.y,
        s.acc.z,
    ]
    .iter()
    .all(|v| v.is_finite())
}

fn assert_outputs_sane(st: &RfrState, c: &RfrControl, what: &str) {
    assert!(state_finite(st), "{what}: state_t {st:?}");
    assert!(
        c.thrust_si.is_finite() && c.torque.iter().all(|t| t.is_finite()),
        "{what}: control_t {c:?}"
    );
    let l = app::log();
    let max = control::power::THRUST_MAX as f32 * 1.0001;
    for m in [l.m1, l.m2, l.m3, l.m4] {
        assert!(
            m.is_finite() && (0.0..=max).contains(&m),
            "{what}: motor {m} N"
        );
    }
}

fn total_refused(l: &RfrLog) -> u32 {
    l.est_rejected + l.est_faults + l.est_gated + l.est_ignored
}

fn imu(kind: u8, x: f32, y: f32, z: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(kind);
    m.data.gyroscope = RfrAxis3 { x, y, z };
    m
}

fn tof(d: f32, std_dev: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_TOF);
    m.data.tof = RfrTof {
        timestamp: 0,
        distance: d,
        std_dev,
    };
    m
}

fn flow(dx: f32, dy: f32, std: f32, dt: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_FLOW);
    m.data.flow = RfrFlow {
        timestamp: 0,
        dpixelx: dx,
        dpixely: dy,
        std_dev_x: std,
        std_dev_y: std,
        dt,
    };
    m
}

fn position(x: f32, y: f32, z: f32, std_dev: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_POSITION);
    m.data.position = RfrPosition {
        x,
        y,
        z,
        std_dev,
        source: 0,
    };
    m
}

/// One stabilizer tick of a hovering vehicle: the queue (the given entries after one
/// level IMU pair), the estimator, the controller on the estimate.
fn tick(t: u32, queue: &[RfrMeasurement], st: &mut RfrState, c: &mut RfrControl) {
    push(&imu(MEAS_GYROSCOPE, 0.0, 0.0, 0.0));
    push(&imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0));
    for m in queue {
        push(m);
    }
    est_step(st, t);
    ctrl_step(c, &hover_setpoint(1.0), &RfrSensorData::default(), st, t);
}

// ---------------------------------------------------------------------------- bursts

/// Bursts: 20 queued entries of mixed types (IMU, flow, ToF, position, types rfr does
/// not use) drained in one tick, alternating with ticks where the queue is empty (no IMU
/// either: the estimator just writes its last state). The estimate and the command stay
/// finite, the unused types are counted as ignored, and a sensible burst is fused.
#[test]
fn bursts_of_20_mixed_entries_and_empty_ticks() {
    let _g = fresh();
    rfr_estimator_push_position(0.0, 0.0, 1.0, 0.01);
    let (mut st, mut c) = (RfrState::default(), RfrControl::default());
    let burst: Vec<RfrMeasurement> = (0..20)
        .map(|i| match i % 6 {
            0 => imu(MEAS_GYROSCOPE, 1.0, -2.0, 0.5),
            1 => imu(MEAS_ACCELERATION, 0.01, 0.0, 1.0),
            2 => tof(1.0, 0.0025),
            3 => flow(0.5, -0.5, 2.0, 0.01),
            4 => position(0.0, 0.0, 1.0, 0.01),
            _ => RfrMeasurement::zeroed([MEAS_TDOA, MEAS_DISTANCE, MEAS_SWEEP_ANGLE][i / 6]), // unused
        })
        .collect();
    let fused0 = app::log().est_fused;
    for t in 1..=2000u32 {
        if t % 2 == 0 {
            tick(t, &burst, &mut st, &mut c);
        } else {
            let before = st;
            est_step(&mut st, t);
            ctrl_step(
                &mut c,
                &hover_setpoint(1.0),
                &RfrSensorData::default(),
                &st,
                t,
            );
            if t > 1 {
                let (a, b) = (before.position, st.position);
                assert_eq!(
                    (a.x, a.y, a.z),
                    (b.x, b.y, b.z),
                    "an empty tick moved the estimate"
                );
            }
        }
        assert_outputs_sane(&st, &c, "bursts");
    }
    let l = app::log();
    assert!(l.est_fused > fused0, "bursts never fused");
    assert_eq!(l.est_ignored, 1000 * 3, "unused entry types not counted");
    assert!(
        (st.position.z - 1.0).abs() < 0.05,
        "height {}",
        st.position.z
    );
}

// -------------------------------------------------------------- zero packets (#635)

/// crazyflie-firmware #635 through the queue: all-zero `measurement_t` of every type for
/// 2 s (a driver enqueueing zeroed structs). Zero-std flow/position entries are refused
/// (return false, counted); outputs stay finite.
#[test]
fn all_zero_queue_entries_firmware_635() {
    let _g = fresh();
    let (mut st, mut c) = (RfrState::default(), RfrControl::default());
    for t in 1..=2000u32 {
        for kind in 0u8..=16 {
            let accepted = push(&RfrMeasurement::zeroed(kind));
            if kind == MEAS_FLOW || kind == MEAS_POSITION {
                assert!(!accepted, "all-zero entry of type {kind} accepted");
            }
        }
        est_step(&mut st, t);
        ctrl_step(
            &mut c,
            &hover_setpoint(1.0),
            &RfrSensorData::default(),
            &st,
            t,
        );
        assert_outputs_sane(&st, &c, "all-zero entries");
    }
    assert!(app::log().est_rejected >= 2 * 2000);
}

// ---------------------------------------------------------- zero quaternion (#453)

/// crazyflie-firmware #453 through the ABI: an all-zero `state_t` quaternion (an
/// estimator that lost its attitude) and an attitude setpoint with a zero quaternion are
/// controller faults, counted in `rfr.ctrl_faults`; the command is finite (held, then
/// zero thrust after 50 rejected runs). `est_reset` (the reset value of the estimator's
/// attitude) re-initialises level at the current position.
#[test]
fn zero_quaternions_are_counted_faults_firmware_453() {
    let _g = fresh();
    let se = RfrSensorData::default();
    let mut c = RfrControl::default();
    let mut st = RfrState::default();
    st.attitude_quaternion.w = 1.0;
    st.position.z = 0.9;
    for t in 0..10 {
        ctrl_step(&mut c, &hover_setpoint(1.0), &se, &st, t);
    }
    assert!(c.thrust_si > 0.0);
    let faults0 = app::log().ctrl_faults;
    st.attitude_quaternion = RfrQuaternion::default();
    for t in 10..210 {
        ctrl_step(&mut c, &hover_setpoint(1.0), &se, &st, t);
        assert!(c.thrust_si.is_finite() && c.torque.iter().all(|v| v.is_finite()));
    }
    assert_eq!(
        app::log().ctrl_faults - faults0,
        100,
        "one fault per controller run"
    );
    assert_eq!(c.thrust_si, 0.0, "thrust not cut after the hold time");
    // Attitude setpoint with a zero quaternion.
    st.attitude_quaternion.w = 1.0;
    let mut sp = RfrSetpoint::default();
    sp.mode.quat = MODE_ABS;
    sp.thrust = 30000.0;
    let f1 = app::log().ctrl_faults;
    ctrl_step(&mut c, &sp, &se, &st, 220);
    assert_eq!(app::log().ctrl_faults, f1 + 1);
    assert!(c.thrust_si.is_finite());
    // est_reset: level attitude at the current position.
    let mut est = RfrState::default();
    for t in 0..100 {
        rfr_estimator_push_gyro(20.0, 0.0, 0.0);
        rfr_estimator_push_acc(0.0, 0.0, 1.0);
        est_step(&mut est, t);
    }
    assert!(
        est.attitude.roll.abs() > 1.0,
        "the gyro did not rotate the estimate"
    );
    let mut p = app::params();
    p.est_reset = 1;
    app::set_params(&p);
    est_step(&mut est, 100);
    assert_eq!(app::params().est_reset, 0);
    let q = est.attitude_quaternion;
    assert_eq!((q.x, q.y, q.z, q.w), (0.0, 0.0, 0.0, 1.0));
    assert!(state_finite(&est));
}

// ------------------------------------------------------------- ToF (#182, range)

/// crazyflie-firmware #182 through the ABI, and ToF out of range: with the estimate at
/// level (R22 = 1 exactly) and tilted to ≈90° (R22 < 0.1), every ToF entry leaves the
/// state finite; 8.19 m (VL53L1x without target), negative and NaN ranges are refused
/// (return false) and counted.
#[test]
fn tof_at_level_tilted_and_out_of_range_firmware_182() {
    let _g = fresh();
    let (mut st, mut c) = (RfrState::default(), RfrControl::default());
    rfr_estimator_set_flying(true);
    for t in 1..=200 {
        tick(t, &[tof(1.0, 0.0025)], &mut st, &mut c);
        assert_outputs_sane(&st, &c, "ToF at level");
    }
    let r0 = app::log().est_rejected;
    for d in [8.19f32, 4.5, -0.01, f32::NAN, f32::INFINITY, f32::MAX] {
        assert!(!push(&tof(d, 0.0025)), "ToF {d} m fused");
    }
    est_step(&mut st, 201);
    assert_eq!(
        app::log().est_rejected - r0,
        6,
        "out-of-range ToF not counted"
    );
    // Tilt the estimate by ≈ 90° (gyro 900 deg/s for 0.1 s about x), then more ToF.
    for t in 0..100 {
        rfr_estimator_push_gyro(900.0, 0.0, 0.0);
        rfr_estimator_push_acc(0.0, 0.0, 1.0);
        push(&tof(1.0, 0.0025));
        est_step(&mut st, 300 + t);
        assert!(state_finite(&st), "ToF while tilting: {st:?}");
    }
}

// -------------------------------------------------------- positioning lost (#320)

/// crazyflie-firmware #320 through the ABI (flying, 100 Hz positions, then 60 s without,
/// then positions again): the state written stays finite and the estimator is never
/// re-initialised for a non-finite estimate (`est_faults` stays 0). The re-convergence
/// itself is the MEKF's (estimators/tests/faults.rs, which shows where it falls short).
#[test]
fn positioning_lost_60_s_through_the_abi_firmware_320() {
    let _g = fresh();
    rfr_estimator_set_flying(true);
    let (mut st, mut c) = (RfrState::default(), RfrControl::default());
    let mut t = 0u32;
    for phase in [5_000u32, 60_000, 5_000] {
        let with_positions = phase == 5_000;
        for k in 0..phase {
            t += 1;
            let q: &[RfrMeasurement] = if with_positions && k % 10 == 0 {
                &[position(0.0, 0.0, 1.0, 0.01)]
            } else {
                &[]
            };
            tick(t, q, &mut st, &mut c);
            if k % 1000 == 0 {
                assert_outputs_sane(&st, &c, "positioning outage");
            }
        }
    }
    assert_eq!(app::log().est_faults, 0);
}

// ------------------------------------------------------------------ property tests

fn nasty() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -3f32..3.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => prop_oneof![Just(1e-40f32), Just(-1e-45f32)],
        1 => prop_oneof![Just(3e38f32), Just(-3e38f32), Just(1e20f32)],
        1 => any::<f32>(),
    ]
}

#[derive(Clone, Debug)]
enum Op {
    Gyro([f32; 3]),
    Acc([f32; 3]),
    Flow([f32; 4]),
    Tof([f32; 2]),
    Position([f32; 4]),
    Raw(u8, [u32; 11]),
    Step,
    Control([f32; 6], u8, [f32; 3]),
    Flying(bool),
}

fn op() -> impl Strategy<Value = Op> {
    let a3 = || [nasty(), nasty(), nasty()];
    prop_oneof![
        3 => a3().prop_map(Op::Gyro),
        3 => a3().prop_map(Op::Acc),
        1 => [nasty(), nasty(), nasty(), nasty()].prop_map(Op::Flow),
        1 => [nasty(), nasty()].prop_map(Op::Tof),
        1 => [nasty(), nasty(), nasty(), nasty()].prop_map(Op::Position),
        1 => (0u8..16, any::<[u32; 11]>()).prop_map(|(k, r)| Op::Raw(k, r)),
        2 => Just(Op::Step),
        2 => ([nasty(), nasty(), nasty(), nasty(), nasty(), nasty()], 0u8..4, a3())
            .prop_map(|(v, m, g)| Op::Control(v, m, g)),
        1 => any::<bool>().prop_map(Op::Flying),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None,
 rng_seed: RngSeed::Fixed(1114113), ..ProptestConfig::default() })]

    /// Every ABI entry point with arbitrary values, in arbitrary order (bursts of up to 80
    /// entries between steps, steps with no entries): every refused entry returns false
    /// and is counted; the state and command written are finite; motor forces in range.
    #[test]
    fn abi_entry_points_survive_any_input(ops in prop::collection::vec(op(), 1..80)) {
        let _g = fresh();
        let (mut st, mut c) = (RfrState::default(), RfrControl::default());
        let mut t = 0u32;
        for op in ops {
            let l0 = app::log();
            let (accepted, finite) = match op {
                Op::Gyro(v) => (rfr_estimator_push_gyro(v[0], v[1], v[2]), v.iter().all(|x| x.is_finite())),
                Op::Acc(v) => (rfr_estimator_push_acc(v[0], v[1], v[2]), v.iter().all(|x| x.is_finite())),
                Op::Flow(v) => (rfr_estimator_push_flow(v[0], v[1], v[2], v[3]), v[..3].iter().all(|x| x.is_finite())),
                Op::Tof(v) => (rfr_estimator_push_tof(v[0], v[1]), v.iter().all(|x| x.is_finite())),
                Op::Position(v) => (rfr_estimator_push_position(v[0], v[1], v[2], v[3]), v.iter().all(|x| x.is_finite())),
                Op::Raw(kind, raw) => {
                    let m = RfrMeasurement { kind, data: RfrMeasurementData { raw } };
                    (push(&m), true)
                }
                Op::Step => {
                    t += 1;
                    est_step(&mut st, t);
                    prop_assert!(state_finite(&st), "state_t {:?}", st);
                    (true, true)
                }
                Op::Control(v, mode, gyro) => {
                    t += 1;
                    let mut sp = hover_setpoint(v[0]);
                    sp.position.x = v[1];
                    sp.velocity.y = v[2];
                    sp.acceleration.z = v[3];
                    sp.attitude.yaw = v[4];
                    sp.thrust = v[5];
                    sp.mode.quat = mode;
                    sp.mode.roll = mode;
                    let se = RfrSensorData { gyro: RfrAxis3 { x: gyro[0], y: gyro[1], z: gyro[2] }, ..RfrSensorData::default() };
                    est_step(&mut st, t);
                    ctrl_step(&mut c, &sp, &se, &st, t);
                    prop_assert!(c.thrust_si.is_finite() && c.torque.iter().all(|x| x.is_finite()), "control_t {:?}", c);
                    let l = app::log();
                    for m in [l.m1, l.m2, l.m3, l.m4] {
                        prop_assert!(m.is_finite() && (0.0..=0.12001).contains(&m), "motor {} N", m);
                    }
                    (true, true)
                }
                Op::Flying(b) => {
                    rfr_estimator_set_flying(b);
                    (true, true)
                }
            };
            if !finite {
                prop_assert!(!accepted, "a non-finite entry was accepted: {:?}", op);
            }
            if !accepted {
                // Counted somewhere in the log now or at the next estimator step (the
                // MEKF's counters are copied into the log by rfr_estimator_step).
                t += 1;
                est_step(&mut st, t);
                let l = app::log();
                prop_assert!(total_refused(&l) > total_refused(&l0), "refused entry not counted: {:?}", op);
            }
        }
    }
}
