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

#[cfg(feature = "replan")]
mod planner;
mod pose;
mod queue;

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
