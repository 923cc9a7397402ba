//! Host tests of the ABI: rates, the library equivalence, bad input, null pointers.
//! The ABI's state is global, so every test holds [`LOCK`] and starts from
//! [`app::reset_all`].

use crate::abi::*;
use crate::app::{self, RfrParams};
use crate::ffi::*;
use crate::tolerances::ABI_VS_LIBRARY;
use control::{Config, LeeController, LeeGains, Params, Reference, Setpoint, VehicleState};
use core::ptr::{null, null_mut};
use linalg::{Quaternion, Vector3};
use std::sync::{Mutex, MutexGuard};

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

fn level_state(z: f32) -> RfrState {
    let mut st = RfrState::default();
    st.attitude_quaternion.w = 1.0;
    st.position.z = z;
    st
}

fn step(c: &mut RfrControl, sp: &RfrSetpoint, se: &RfrSensorData, st: &RfrState, t: u32) {
    // SAFETY: valid references.
    unsafe { rfr_controller_step(c, sp, se, st, t) }
}

fn est_step(st: &mut RfrState, t: u32) {
    // SAFETY: valid reference.
    unsafe { rfr_estimator_step(st, t) }
}

#[test]
fn controller_runs_at_500_hz_and_holds_between() {
    let _g = fresh();
    let (sp, se) = (hover_setpoint(1.0), RfrSensorData::default());
    let st = level_state(0.9);
    let mut c = RfrControl::default();
    for t in 1..=100 {
        step(&mut c, &sp, &se, &st, t);
        assert_eq!(c.control_mode, CONTROL_MODE_FORCE_TORQUE);
    }
    assert_eq!(app::log().ctrl_runs, 50);
    // An odd tick repeats the last command exactly.
    let before = c;
    step(&mut c, &sp, &se, &st, 101);
    assert_eq!(c, before);
    assert!(c.thrust_si > 0.0);
}

#[test]
fn abi_equals_the_library_called_directly() {
    let _g = fresh();
    let mut sp = hover_setpoint(1.0);
    sp.velocity.x = 0.3;
    sp.acceleration.y = 0.5;
    sp.attitude.yaw = 20.0;
    let mut st = level_state(0.8);
    st.position.x = 0.1;
    st.velocity.z = -0.2;
    let q = Quaternion::from_euler(0.05_f32, -0.02, 0.3);
    st.attitude_quaternion = RfrQuaternion {
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    };
    let se = RfrSensorData {
        gyro: RfrAxis3 {
            x: 10.0,
            y: -5.0,
            z: 2.0,
        },
        ..RfrSensorData::default()
    };
    let mut lee = LeeController::new(
        LeeGains::<f32>::tuned(),
        Params::default(),
        Config::default(),
    );
    let r = Reference {
        position: Vector3::new(0.0, 0.0, 1.0),
        velocity: Vector3::new(0.3, 0.0, 0.0),
        acceleration: Vector3::new(0.0, 0.5, 0.0),
        yaw: crate::convert::rad(20.0),
        ..Reference::default()
    };
    let s = VehicleState {
        position: Vector3::new(0.1, 0.0, 0.8),
        velocity: Vector3::new(0.0, 0.0, -0.2),
        attitude: q,
        angular_velocity: crate::convert::gyro(&se.gyro),
    };
    let mut c = RfrControl::default();
    for t in 2..40u32 {
        step(&mut c, &sp, &se, &st, t);
        if t % 2 == 0 {
            let want = lee.step(&s, &Setpoint::Position(r), 0.002).command;
            let d = (c.thrust_si - want.thrust).abs();
            assert!(d <= ABI_VS_LIBRARY.value, "{d} ({})", ABI_VS_LIBRARY.reason);
            for i in 0..3 {
                assert!((c.torque[i] - want.torque[i]).abs() <= ABI_VS_LIBRARY.value);
            }
        }
    }
}

#[test]
fn null_pointers_are_no_ops_or_zero_thrust() {
    let _g = fresh();
    let (sp, se, st) = (
        hover_setpoint(1.0),
        RfrSensorData::default(),
        level_state(0.5),
    );
    let mut c = RfrControl::default();
    step(&mut c, &sp, &se, &st, 2);
    assert!(c.thrust_si > 0.0);
    // SAFETY: null pointers are part of the contract.
    unsafe {
        rfr_controller_step(null_mut(), &sp, &se, &st, 4);
        rfr_controller_step(&mut c, null(), &se, &st, 4);
    }
    assert_eq!(c.thrust_si, 0.0);
    assert_eq!(c.control_mode, CONTROL_MODE_FORCE_TORQUE);
    assert_eq!(app::log().ctrl_faults, 1);
    // SAFETY: as above.
    unsafe {
        rfr_controller_step(&mut c, &sp, null(), &st, 6);
        assert_eq!(c.thrust_si, 0.0);
        rfr_controller_step(&mut c, &sp, &se, null(), 8);
        assert!(!rfr_estimator_push_measurement(null()));
        rfr_estimator_step(null_mut(), 1);
    }
    assert_eq!(app::log().ctrl_faults, 3);
}

#[test]
fn before_init_nothing_is_commanded_or_written() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    app::reset_all();
    assert!(!rfr_controller_test() && !rfr_estimator_test());
    let mut c = RfrControl {
        thrust_si: 1.0,
        ..RfrControl::default()
    };
    step(
        &mut c,
        &hover_setpoint(1.0),
        &RfrSensorData::default(),
        &level_state(0.0),
        2,
    );
    assert_eq!(c.thrust_si, 0.0);
    let mut st = level_state(3.0);
    est_step(&mut st, 5);
    assert_eq!(st, level_state(3.0));
    assert!(!rfr_estimator_push_gyro(0.0, 0.0, 0.0));
}

#[test]
fn non_finite_state_holds_then_cuts_thrust() {
    let _g = fresh();
    let (sp, se) = (hover_setpoint(1.0), RfrSensorData::default());
    let mut c = RfrControl::default();
    step(&mut c, &sp, &se, &level_state(0.9), 2);
    let good = c;
    let mut bad = level_state(0.9);
    bad.position.x = f32::NAN;
    // The controller holds the last valid command for 50 rejected runs (100 ticks) …
    for t in 3..=102 {
        step(&mut c, &sp, &se, &bad, t);
        assert_eq!(c, good, "tick {t}");
    }
    // … then commands zero thrust and torque; never NaN.
    step(&mut c, &sp, &se, &bad, 104);
    assert_eq!((c.thrust_si, c.torque), (0.0, [0.0; 3]));
    assert_eq!(app::log().ctrl_faults, 51);
    let mut inf_sp = sp;
    inf_sp.velocity.y = f32::INFINITY;
    step(&mut c, &inf_sp, &se, &level_state(0.9), 106);
    assert!(c.thrust_si.is_finite() && c.torque.iter().all(|t| t.is_finite()));
}

#[test]
fn bad_sensor_values_are_counted_and_never_reach_the_estimate() {
    let _g = fresh();
    for _ in 0..50 {
        assert!(rfr_estimator_push_gyro(0.0, 0.0, 0.0));
        assert!(rfr_estimator_push_acc(0.0, 0.0, 1.0));
    }
    assert!(!rfr_estimator_push_gyro(f32::NAN, 0.0, 0.0));
    assert!(rfr_estimator_push_gyro(0.0, 0.0, 0.0));
    assert!(!rfr_estimator_push_acc(0.0, f32::INFINITY, 1.0));
    assert_eq!(app::log().est_faults, 2);
    // Absurd flow dt, NaN std, negative and huge ranges: none fused.
    assert!(!rfr_estimator_push_flow(1.0, 1.0, 2.0, 1e9));
    assert!(!rfr_estimator_push_flow(1.0, 1.0, 2.0, -0.01));
    assert!(!rfr_estimator_push_flow(1.0, 1.0, f32::NAN, 0.01));
    assert!(!rfr_estimator_push_tof(-1.0, 0.01));
    assert!(!rfr_estimator_push_tof(1e30, 0.01));
    assert!(!rfr_estimator_push_position(0.0, f32::NAN, 0.0, 0.01));
    let mut st = RfrState::default();
    est_step(&mut st, 100);
    assert!(app::log().est_rejected >= 6);
    let q = st.attitude_quaternion;
    assert!([q.x, q.y, q.z, q.w, st.position.z, st.acc.z]
        .iter()
        .all(|v| v.is_finite()));
    assert!((q.w - 1.0).abs() < 1e-3, "{q:?}");
}

#[test]
fn queue_burst_predicts_at_the_configured_rate() {
    let _g = fresh();
    // 20 queue entries = 10 IMU pairs = 10 ms → exactly one 100 Hz prediction; then a
    // burst of 1000 pairs (1 s of samples drained at once) → 100 more.
    let m = |kind, v: RfrAxis3| {
        let mut m = RfrMeasurement::zeroed(kind);
        m.data.gyroscope = v;
        m
    };
    let g = m(MEAS_GYROSCOPE, RfrAxis3::default());
    let a = m(
        MEAS_ACCELERATION,
        RfrAxis3 {
            x: 0.0,
            y: 0.0,
            z: 1.0,
        },
    );
    let push = |m: &RfrMeasurement| {
        // SAFETY: valid reference.
        unsafe { rfr_estimator_push_measurement(m) }
    };
    for _ in 0..10 {
        assert!(push(&g) && push(&a));
    }
    let mut st = RfrState::default();
    est_step(&mut st, 10);
    assert_eq!(app::log().est_predictions, 1);
    for _ in 0..1000 {
        assert!(push(&g) && push(&a));
    }
    est_step(&mut st, 11);
    assert_eq!(app::log().est_predictions, 101);
    // At rest: no acceleration in state_t (G, gravity removed), level, timestamps set.
    assert!(st.acc.z.abs() < 1e-3 && st.attitude.roll.abs() < 1e-3);
    assert_eq!(st.position.timestamp, 11);
    // Unused types are ignored and counted.
    assert!(!push(&RfrMeasurement::zeroed(0)));
    assert_eq!(app::log().est_ignored, 1);
}

#[test]
fn tof_and_position_move_the_estimate_in_firmware_units() {
    let _g = fresh();
    let mut st = RfrState::default();
    for t in 1..=500u32 {
        assert!(rfr_estimator_push_gyro(0.0, 0.0, 0.0));
        assert!(rfr_estimator_push_acc(0.0, 0.0, 1.0));
        if t % 25 == 0 {
            let mut m = RfrMeasurement::zeroed(MEAS_TOF);
            m.data.tof = RfrTof {
                timestamp: t,
                distance: 0.5,
                std_dev: 0.01,
            };
            // SAFETY: valid reference.
            assert!(unsafe { rfr_estimator_push_measurement(&m) });
        }
        if t % 10 == 0 {
            assert!(rfr_estimator_push_position(0.3, -0.2, 0.5, 0.01));
        }
        est_step(&mut st, t);
    }
    assert!((st.position.z - 0.5).abs() < 0.02, "{st:?}");
    assert!((st.position.x - 0.3).abs() < 0.02 && (st.position.y + 0.2).abs() < 0.02);
}

#[test]
fn parameters_apply_when_valid_and_are_rejected_otherwise() {
    let _g = fresh();
    let (sp, se, st) = (
        hover_setpoint(0.0),
        RfrSensorData::default(),
        level_state(0.0),
    );
    let mut c = RfrControl::default();
    step(&mut c, &sp, &se, &st, 2);
    let hover = c.thrust_si;
    assert!((hover - 0.029 * 9.81).abs() < 1e-4, "{hover}");
    let p = app::params();
    app::set_params(&RfrParams { mass: 0.035, ..p });
    step(&mut c, &sp, &se, &st, 4);
    assert!((c.thrust_si - 0.035 * 9.81).abs() < 1e-4);
    app::set_params(&RfrParams {
        mass: 0.035,
        kp_xy: f32::NAN,
        ..p
    });
    step(&mut c, &sp, &se, &st, 6);
    assert_eq!(app::log().param_rejects, 1);
    assert!((c.thrust_si - 0.035 * 9.81).abs() < 1e-4, "old gains kept");
    // Invalid estimator noise on reset: the firmware defaults are used, counted.
    app::set_params(&RfrParams {
        est_acc_xy: -1.0,
        est_reset: 1,
        ..p
    });
    let mut s = RfrState::default();
    est_step(&mut s, 1);
    assert!(rfr_estimator_test());
    assert_eq!(app::log().param_rejects, 2);
    assert_eq!(app::params().est_reset, 0);
}

#[test]
fn legacy_and_rate_setpoints_and_idle() {
    let _g = fresh();
    let (se, st) = (RfrSensorData::default(), level_state(0.5));
    let mut c = RfrControl::default();
    // Nothing commanded → zero.
    step(&mut c, &RfrSetpoint::default(), &se, &st, 2);
    assert_eq!(c.thrust_si, 0.0);
    // Legacy attitude: pitch −10 (nose down; right-handed +10° about body y) with
    // thrust 32767.5 ≙ 0.24 N → a positive body-y torque from level.
    let mut sp = RfrSetpoint::default();
    sp.mode.roll = MODE_ABS;
    sp.mode.pitch = MODE_ABS;
    sp.attitude.pitch = -10.0;
    sp.thrust = 32767.5;
    step(&mut c, &sp, &se, &st, 4);
    assert!((c.thrust_si - 0.24).abs() < 1e-4);
    assert!(c.torque[1] > 0.0, "{:?}", c.torque);
    // Rate mode: a positive legacy pitch rate is a negative body-y rate.
    let mut sp = RfrSetpoint::default();
    sp.mode.roll = MODE_VELOCITY;
    sp.mode.pitch = MODE_VELOCITY;
    sp.mode.yaw = MODE_VELOCITY;
    sp.attitude_rate.pitch = 30.0;
    sp.thrust = 30000.0;
    step(&mut c, &sp, &se, &st, 6);
    assert!(c.torque[1] < 0.0);
}

fn push(m: &RfrMeasurement) -> bool {
    // SAFETY: valid reference.
    unsafe { rfr_estimator_push_measurement(m) }
}

fn imu(kind: u8, x: f32, y: f32, z: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(kind);
    m.data.gyroscope = RfrAxis3 { x, y, z };
    m
}

fn finite_state(s: &RfrState) -> bool {
    let q = s.attitude_quaternion;
    let v = |v: &RfrVec3| [v.x, v.y, v.z];
    [
        s.attitude.roll,
        s.attitude.pitch,
        s.attitude.yaw,
        q.x,
        q.y,
        q.z,
        q.w,
    ]
    .iter()
    .chain(&v(&s.position))
    .chain(&v(&s.velocity))
    .chain(&v(&s.acc))
    .all(|x| x.is_finite())
}

#[test]
fn imu_entries_beyond_the_sensor_range_are_refused() {
    let _g = fresh();
    // The BMI088's full scale plus 25 %: inside is a measurement, beyond is not.
    assert!(rfr_estimator_push_gyro(2499.0, -2499.0, 0.0));
    assert!(rfr_estimator_push_acc(0.0, 29.0, -29.0));
    for v in [2501.0, -1e9, f32::MAX] {
        assert!(!rfr_estimator_push_gyro(0.0, v, 0.0), "{v}");
    }
    for v in [30.5, -1e9, f32::MIN] {
        assert!(!rfr_estimator_push_acc(v, 0.0, 1.0), "{v}");
    }
    assert_eq!(app::log().est_faults, 6);
}

#[test]
fn full_queue_of_mixed_entries_then_an_empty_tick() {
    let _g = fresh();
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let mut st = RfrState::default();
    for t in 1..=100 {
        assert!(push(&imu(MEAS_GYROSCOPE, 0.0, 0.0, 0.0)));
        assert!(push(&imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0)));
        est_step(&mut st, t);
    }
    let tof = |d: f32| {
        let mut m = RfrMeasurement::zeroed(MEAS_TOF);
        m.data.tof = RfrTof {
            timestamp: 101,
            distance: d,
            std_dev: 0.01,
        };
        m
    };
    let pos = |z: f32, std_dev: f32| {
        let mut m = RfrMeasurement::zeroed(MEAS_POSITION);
        m.data.position = RfrPosition {
            x: 0.0,
            y: 0.0,
            z,
            std_dev,
            source: 0,
        };
        m
    };
    let flow = |dpx: f32, dt: f32| {
        let mut m = RfrMeasurement::zeroed(MEAS_FLOW);
        m.data.flow = RfrFlow {
            timestamp: 101,
            dpixelx: dpx,
            dpixely: 0.0,
            std_dev_x: 2.0,
            std_dev_y: 2.0,
            dt,
        };
        m
    };
    // 20 entries as the firmware's queue holds at most: 4 good IMU pairs, good and bad
    // ToF / position / flow entries, NaN and out-of-range IMU entries, unused types.
    let queue = [
        imu(MEAS_GYROSCOPE, 0.0, 0.0, 0.0),
        imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0),
        tof(0.3),
        pos(0.3, 0.01),
        imu(MEAS_GYROSCOPE, nan, 0.0, 0.0),
        imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0),
        flow(0.0, 0.01),
        tof(-inf),
        pos(0.3, nan),
        imu(MEAS_GYROSCOPE, 0.0, 1e6, 0.0),
        imu(MEAS_ACCELERATION, 0.0, inf, 1.0),
        flow(nan, 0.01),
        flow(0.0, -0.01),
        RfrMeasurement::zeroed(11), // barometer
        RfrMeasurement::zeroed(0),  // TDOA
        RfrMeasurement::zeroed(255),
        imu(MEAS_GYROSCOPE, 0.0, 0.0, 0.0),
        imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0),
        imu(MEAS_GYROSCOPE, 0.0, 0.0, 0.0),
        imu(MEAS_ACCELERATION, 0.0, 0.0, 1.0),
    ];
    let before = app::log();
    let accepted: Vec<bool> = queue.iter().map(push).collect();
    est_step(&mut st, 101);
    let after = app::log();
    // Exactly the good entries were taken.
    let want = [
        true, true, true, true, false, true, true, false, false, false, false, false, false, false,
        false, false, true, true, true, true,
    ];
    assert_eq!(accepted, want);
    assert_eq!(after.est_faults, before.est_faults + 3, "NaN, 1e6 °/s, ∞ G");
    assert_eq!(after.est_ignored, before.est_ignored + 3);
    assert!(after.est_rejected >= before.est_rejected + 4);
    assert!(finite_state(&st));
    assert!((st.position.z - 0.3).abs() < 0.02, "{:?}", st.position);
    // No entry at all in the next tick: the same estimate again, new timestamps.
    let held = st;
    est_step(&mut st, 102);
    assert_eq!(app::log().est_predictions, after.est_predictions);
    assert_eq!(
        (st.position.z, st.attitude_quaternion),
        (held.position.z, held.attitude_quaternion)
    );
    assert_eq!(st.position.timestamp, 102);
}

#[test]
fn tick_jumps_reset_the_integrators_and_stay_finite() {
    let _g = fresh();
    let (sp, se) = (hover_setpoint(1.0), RfrSensorData::default());
    // 5 cm below the setpoint (inside the integrator's 10 cm zone) for 1 s: the
    // position integral grows.
    let st = level_state(0.95);
    let mut c = RfrControl::default();
    for t in (2..=1000).step_by(2) {
        step(&mut c, &sp, &se, &st, t);
    }
    let wound = c.thrust_si;
    step(&mut c, &sp, &se, &st, 1002);
    let first_fresh = {
        let mut f = RfrControl::default();
        app::reset_all();
        rfr_controller_init();
        step(&mut f, &sp, &se, &st, 2);
        f.thrust_si
    };
    assert!(wound > first_fresh + 1e-3, "{wound} vs {first_fresh}");
    // Backwards, far forward, across the wrap: each is a gap, integrators start at 0.
    for t in [u32::MAX - 1, 10, 4_000_000_000, 0] {
        let mut c2 = RfrControl::default();
        for k in 0..500u32 {
            step(&mut c2, &sp, &se, &st, t.wrapping_add(2 * k));
        }
        step(&mut c2, &sp, &se, &st, t.wrapping_sub(1_000_000) & !1);
        assert!(c2.thrust_si.is_finite() && c2.torque.iter().all(|x| x.is_finite()));
        assert_eq!(c2.thrust_si, first_fresh, "tick {t}: integrators not reset");
    }
}

#[test]
fn absurd_setpoint_angles_are_refused_and_counted() {
    let _g = fresh();
    let (se, st) = (RfrSensorData::default(), level_state(0.5));
    let mut c = RfrControl::default();
    let mut sp = RfrSetpoint::default();
    sp.mode.roll = MODE_ABS;
    sp.mode.pitch = MODE_ABS;
    sp.mode.yaw = MODE_ABS;
    sp.thrust = 30000.0;
    sp.attitude.yaw = 90.0;
    let first_torque = |yaw: f32| {
        app::reset_all();
        rfr_controller_init();
        let mut c = RfrControl::default();
        let mut s = sp;
        s.attitude.yaw = yaw;
        step(&mut c, &s, &se, &st, 2);
        c.torque
    };
    // Wrapped: 90° plus 3 turns commands the same attitude (to the wrap's rounding).
    let (a, b) = (first_torque(90.0), first_torque(90.0 + 3.0 * 360.0));
    assert!(
        a[2].abs() > 1e-4 && (a[2] - b[2]).abs() < 1e-6 * a[2].abs(),
        "{a:?} {b:?}"
    );
    for v in [1.1e6, -1e30, f32::INFINITY, f32::NAN] {
        let f0 = app::log().ctrl_faults;
        sp.attitude.yaw = v;
        step(&mut c, &sp, &se, &st, 6);
        assert_eq!(app::log().ctrl_faults, f0 + 1, "{v}");
        assert!(c.thrust_si.is_finite() && c.torque.iter().all(|x| x.is_finite()));
    }
    // Position mode: an absurd yaw setpoint is refused too.
    let mut p = hover_setpoint(0.5);
    p.attitude.yaw = 3e9;
    let f0 = app::log().ctrl_faults;
    step(&mut c, &p, &se, &st, 8);
    assert_eq!(app::log().ctrl_faults, f0 + 1);
}

#[test]
fn estimator_reinit_in_place_equals_the_first_init() {
    let _g = fresh();
    let run = |st: &mut RfrState| {
        for t in 1..=300u32 {
            assert!(rfr_estimator_push_gyro(3.0, -2.0, 1.0));
            assert!(rfr_estimator_push_acc(0.01, -0.02, 1.0));
            if t % 10 == 0 {
                assert!(rfr_estimator_push_position(0.1, 0.2, 0.3, 0.01));
            }
            est_step(st, t);
        }
    };
    let mut a = RfrState::default();
    run(&mut a);
    // A second init reuses the filter in place (Mekf::reinit): bit for bit the same run.
    rfr_estimator_init();
    let mut b = RfrState::default();
    run(&mut b);
    assert_eq!(a, b);
}

// ------------------------------------------------ pose, yaw error, height (issue 16)

fn push_m(m: &RfrMeasurement) -> bool {
    // SAFETY: valid reference.
    unsafe { rfr_estimator_push_measurement(m) }
}

fn pose_entry(p: [f32; 3], yaw: f32, std_pos: f32, std_quat: f32) -> RfrMeasurement {
    let q = Quaternion::<f32>::from_euler(0.0, 0.0, yaw);
    let mut m = RfrMeasurement::zeroed(MEAS_POSE);
    m.data.pose = RfrPose {
        x: p[0],
        y: p[1],
        z: p[2],
        quat: RfrQuaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
        std_dev_pos: std_pos,
        std_dev_quat: std_quat,
    };
    m
}

/// One second at rest (level IMU pairs at 1 kHz), `extra` pushed every 10 ms; returns
/// the last `state_t` and how many `extra` entries were accepted.
fn at_rest_with(extra: &dyn Fn(u32) -> RfrMeasurement) -> (RfrState, u32) {
    let mut st = RfrState::default();
    let mut accepted = 0;
    for t in 1..=1000u32 {
        assert!(rfr_estimator_push_gyro(0.0, 0.0, 0.0));
        assert!(rfr_estimator_push_acc(0.0, 0.0, 1.0));
        if t % 10 == 0 && push_m(&extra(t)) {
            accepted += 1;
        }
        est_step(&mut st, t);
    }
    (st, accepted)
}

#[test]
fn pose_pulls_position_and_attitude() {
    let _g = fresh();
    // Near the initial attitude (fused from the start) and away from the origin.
    let (st, n) = at_rest_with(&|_| pose_entry([1.0, -0.5, 0.8], 0.04, 0.01, 0.01));
    assert_eq!(n, 100, "every pose fused");
    assert!((st.position.x - 1.0).abs() < 0.01, "{:?}", st.position);
    assert!((st.position.y + 0.5).abs() < 0.01, "{:?}", st.position);
    assert!((st.position.z - 0.8).abs() < 0.01, "{:?}", st.position);
    // state_t yaw is degrees (legacy convention keeps yaw's sign).
    let want = 0.04_f32.to_degrees();
    assert!(
        (st.attitude.yaw - want).abs() < 0.1,
        "yaw {} deg",
        st.attitude.yaw
    );
    assert!(st.attitude.roll.abs() < 0.1 && st.attitude.pitch.abs() < 0.1);
    let l = app::log();
    assert_eq!(l.est_ignored, 0);
    assert!(
        l.est_fused >= 600,
        "3 position + 3 attitude scalars per pose: {}",
        l.est_fused
    );
}

#[test]
fn pose_far_from_the_estimate_is_reacquired() {
    let _g = fresh();
    // 90° of yaw against the initial 0.01 rad prior: gated at first, then re-acquired.
    let (st, _) =
        at_rest_with(&|_| pose_entry([0.0, 0.0, 0.5], core::f32::consts::FRAC_PI_2, 0.01, 0.01));
    assert!(
        (st.attitude.yaw - 90.0).abs() < 0.5,
        "yaw {} deg",
        st.attitude.yaw
    );
}

#[test]
fn bad_poses_are_refused_counted_and_never_fused() {
    let _g = fresh();
    let nan = f32::NAN;
    let mut zero_q = pose_entry([0.0, 0.0, 0.5], 0.0, 0.01, 0.01);
    let mut scaled_q = zero_q;
    zero_q.data.pose.quat = RfrQuaternion::default();
    scaled_q.data.pose.quat.w = 2.0;
    let bad = [
        pose_entry([nan, 0.0, 0.5], 0.0, 0.01, 0.01),
        pose_entry([0.0, 0.0, f32::INFINITY], 0.0, 0.01, 0.01),
        pose_entry([0.0, 0.0, 0.5], nan, 0.01, 0.01),
        pose_entry([0.0, 0.0, 0.5], 0.0, -0.01, 0.01),
        pose_entry([0.0, 0.0, 0.5], 0.0, 0.01, -0.01),
        pose_entry([0.0, 0.0, 0.5], 0.0, 0.0, 0.01),
        pose_entry([0.0, 0.0, 0.5], 0.0, 0.01, nan),
        pose_entry([1e9, 0.0, 0.5], 0.0, 0.01, 0.01),
        zero_q,
        scaled_q,
    ];
    let mut st = RfrState::default();
    est_step(&mut st, 1);
    let (before, log0) = (st, app::log());
    for m in &bad {
        assert!(!push_m(m));
    }
    est_step(&mut st, 2);
    let l = app::log();
    assert_eq!(l.est_rejected, log0.est_rejected + bad.len() as u32);
    assert_eq!(l.est_fused, log0.est_fused);
    let (a, b) = (before, st);
    assert_eq!(
        (
            a.position.x,
            a.position.y,
            a.position.z,
            a.attitude_quaternion
        ),
        (
            b.position.x,
            b.position.y,
            b.position.z,
            b.attitude_quaternion
        )
    );
    // A pose just inside the unit-norm tolerance is taken.
    let mut near = pose_entry([0.0, 0.0, 0.5], 0.0, 0.01, 0.01);
    near.data.pose.quat.w = 1.005;
    assert!(push_m(&near));
}

#[test]
fn yaw_error_and_absolute_height_are_fused_bad_ones_refused() {
    let _g = fresh();
    let yaw_err = |e: f32, std: f32| {
        let mut m = RfrMeasurement::zeroed(MEAS_YAW_ERROR);
        m.data.yaw_error = RfrYawError {
            timestamp: 0,
            yaw_error: e,
            std_dev: std,
        };
        m
    };
    let height = |h: f32, std: f32| {
        let mut m = RfrMeasurement::zeroed(MEAS_ABSOLUTE_HEIGHT);
        m.data.height = RfrHeight {
            timestamp: 0,
            height: h,
            std_dev: std,
        };
        m
    };
    // Estimated − true yaw = −0.05 rad each time, i.e. the true yaw is 0.05 rad ahead:
    // the estimate follows the measurements (they are relative to the estimate).
    let (st, n) = at_rest_with(&|t| {
        if t % 20 == 0 {
            yaw_err(-0.05, 0.05)
        } else {
            height(0.7, 0.05)
        }
    });
    assert_eq!(n, 100);
    assert!((st.position.z - 0.7).abs() < 0.02, "z {}", st.position.z);
    assert!(st.attitude.yaw > 1.0, "yaw moved {} deg", st.attitude.yaw);
    let l0 = app::log();
    for m in [
        yaw_err(f32::NAN, 0.01),
        yaw_err(0.01, -0.01),
        yaw_err(0.01, 0.0),
        yaw_err(100.0, 0.01),
        height(f32::INFINITY, 0.05),
        height(0.5, -0.05),
        height(0.5, f32::NAN),
    ] {
        assert!(!push_m(&m));
    }
    let mut st2 = st;
    est_step(&mut st2, 2000);
    let l = app::log();
    assert_eq!(l.est_rejected, l0.est_rejected + 7);
    assert_eq!(l.est_fused, l0.est_fused);
}

#[test]
fn unused_types_are_counted_by_type() {
    let _g = fresh();
    for (kind, n) in [
        (MEAS_TDOA, 1),
        (MEAS_DISTANCE, 2),
        (MEAS_SWEEP_ANGLE, 3),
        (MEAS_BAROMETER, 4),
        (200, 5),
    ] {
        for _ in 0..n {
            assert!(!push_m(&RfrMeasurement::zeroed(kind)));
        }
    }
    let l = app::log();
    assert_eq!(
        (
            l.est_ign_tdoa,
            l.est_ign_dist,
            l.est_ign_sweep,
            l.est_ign_baro
        ),
        (1, 2, 3, 4)
    );
    assert_eq!(l.est_ignored, 15);
}
