//! The MEKF in f32 against f64 over a long simulated run with the same inputs (the
//! analytic truth and sensors of `mission::estimator_loop`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::tolerances as tol;
use estimators::{Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};
use mission::estimator_loop::*;

fn to_f32(c: &MekfConfig<f64>) -> MekfConfig<f32> {
    let f = |v: f64| v as f32;
    MekfConfig {
        predict_rate_hz: f(c.predict_rate_hz),
        proc_noise_acc_xy: f(c.proc_noise_acc_xy),
        proc_noise_acc_z: f(c.proc_noise_acc_z),
        proc_noise_vel: f(c.proc_noise_vel),
        proc_noise_pos: f(c.proc_noise_pos),
        proc_noise_att: f(c.proc_noise_att),
        meas_noise_gyro_roll_pitch: f(c.meas_noise_gyro_roll_pitch),
        meas_noise_gyro_yaw: f(c.meas_noise_gyro_yaw),
        init_std_xy: f(c.init_std_xy),
        init_std_z: f(c.init_std_z),
        init_std_vel: f(c.init_std_vel),
        init_std_roll_pitch: f(c.init_std_roll_pitch),
        init_std_yaw: f(c.init_std_yaw),
        attitude_reversion: f(c.attitude_reversion),
        thrust_only_when_flying: c.thrust_only_when_flying,
        gate_sigma: f(c.gate_sigma),
        cov_min: f(c.cov_min),
        cov_max: f(c.cov_max),
        tof_cone_half_angle: f(c.tof_cone_half_angle),
        tof_max_range: f(c.tof_max_range),
        tof_min_r22: f(c.tof_min_r22),
        tof_reacquire_after: c.tof_reacquire_after,
        flow_min_height: f(c.flow_min_height),
        flow_max_pixels: f(c.flow_max_pixels),
        max_abs_position: f(c.max_abs_position),
        supervisor_max_position: f(c.supervisor_max_position),
        supervisor_max_velocity: f(c.supervisor_max_velocity),
        supervisor_gated_positions: c.supervisor_gated_positions,
        supervisor_tof_relosses: c.supervisor_tof_relosses,
    }
}

fn v32(v: &Vector3<f64>) -> Vector3<f32> {
    Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// 60 s of figure-8 laps (1 kHz IMU, 100 Hz flow, 40 Hz ToF, 1 Hz yaw from mocap): the
/// f32 filter stays within the stated bound of the f64 filter throughout.
#[test]
fn f32_tracks_f64_over_a_minute() {
    use sim::sensors::{FlowParams, FlowSensor, Imu, ImuParams, TofParams, TofReading, TofSensor};
    let mut imu = Imu::<f64>::new(&ImuParams::default(), 11).unwrap();
    let mut flow = FlowSensor::<f64>::new(
        &FlowParams {
            noise_std: FLOW_NOISE_PX,
            ..FlowParams::default()
        },
        12,
    )
    .unwrap();
    let mut tof = TofSensor::<f64>::new(&TofParams::default(), 13).unwrap();
    let cfg = sim_config();
    let t0 = truth(Trajectory::Figure8, 0.0);
    let mut a = Mekf::new(cfg, t0.p, t0.q).unwrap();
    let q32 = Quaternion::new(t0.q.w as f32, t0.q.x as f32, t0.q.y as f32, t0.q.z as f32);
    let mut b = Mekf::new(to_f32(&cfg), v32(&t0.p), q32).unwrap();
    let (mut max_p, mut max_a) = (0.0f64, 0.0f64);
    for k in 1..=60_000 {
        let t = k as f64 * 1e-3;
        let tr = truth(Trajectory::Figure8, t);
        let s = imu.sample(&tr.specific_force(), &tr.omega);
        a.add_imu(&s.gyro, &s.accel, 1e-3).unwrap();
        b.add_imu(&v32(&s.gyro), &v32(&s.accel), 1e-3).unwrap();
        let st = tr.sim_state();
        if let Some(r) = flow.poll(t, &st) {
            a.update_flow(r.dpixel[0], r.dpixel[1], FLOW_NOISE_PX, r.dt);
            b.update_flow(
                r.dpixel[0] as f32,
                r.dpixel[1] as f32,
                FLOW_NOISE_PX as f32,
                r.dt as f32,
            );
        }
        if let Some(TofReading::Range { distance, std }) = tof.poll(t, &st) {
            a.update_tof(distance, std);
            b.update_tof(distance as f32, std as f32);
        }
        if k % 1000 == 0 {
            let yaw = tr.q.to_euler().2;
            a.update_yaw(yaw, 0.01);
            b.update_yaw(yaw as f32, 0.01);
        }
        if k % 10 == 0 {
            // the estimate with this step's attitude error applied (the next prediction
            // would apply it first, so the run itself is unchanged)
            a.finalize();
            b.finalize();
            let (pa, pb) = (a.position(), b.position());
            let d = (0..3)
                .map(|i| (pa[i] - pb[i] as f64).abs())
                .fold(0.0, f64::max);
            max_p = max_p.max(d);
            let qb = b.attitude();
            let qb = Quaternion::new(qb.w as f64, qb.x as f64, qb.y as f64, qb.z as f64);
            max_a = max_a.max((a.attitude().conjugate() * qb).log().norm());
        }
    }
    println!("f32 vs f64 over 60 s: max position difference {max_p:.2e} m, max attitude difference {max_a:.2e} rad");
    assert!(
        max_p < tol::F32_F64_POSITION_M,
        "position differs by {max_p}"
    );
    assert!(
        max_a < tol::F32_F64_ATTITUDE_RAD,
        "attitude differs by {max_a}"
    );
    assert!(a.stats().fused > 10_000 && a.stats().fused == b.stats().fused);
}
