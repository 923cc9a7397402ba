//! Measurement queues: IMU range, mixed bursts, tick jumps, absurd setpoints, re-init.

use super::*;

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
