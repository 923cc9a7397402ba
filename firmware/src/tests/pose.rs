//! Full pose, yaw-error and absolute-height entries, and the per-type ignore counters.

use super::*;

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
