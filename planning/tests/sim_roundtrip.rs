//! Round trip through the simulator's dynamics: the `sim` 3D model's derivative at the
//! flatness state under the nominal motor forces equals the reference's derivatives
//! (v̇ = a, ω̇ = the map's ω̇, q̇ = d/dt of the reference attitude).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::openloop::{sim_state, vehicle_for};
use common::tolerances::*;
use linalg::{Quaternion, Vector3};
use planning::{flat_state, FlatOutput, Vehicle};
use sim::{Dynamics, MotorInput, Quadrotor, QuadrotorParams};

fn rel(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (*a - *b).amax() / (1.0 + b.amax())
}

fn q_vec(q: &Quaternion<f64>) -> [f64; 4] {
    [q.w, q.x, q.y, q.z]
}

/// Checks one flat output; returns false if it was skipped (fallback or saturation).
fn check(
    quad: &Quadrotor<f64>,
    vehicle: &Vehicle<f64>,
    at: &dyn Fn(f64) -> FlatOutput<f64>,
    t: f64,
    smooth_around_t: bool,
) -> bool {
    let fs = flat_state(vehicle, &at(t));
    if fs.flags.degenerate() || fs.flags.motor_limit {
        return false;
    }
    let x = sim_state(quad, &fs);
    let d = quad.derivative(&x, &MotorInput::Force(fs.motor_forces));
    assert_eq!(d.velocity, fs.output.vel);
    assert!(
        rel(&d.acceleration, &fs.output.acc) < SIM_DERIV_REL_F64,
        "t={t} v̇ {:?} a {:?}",
        d.acceleration,
        fs.output.acc
    );
    assert!(
        rel(&d.angular_acceleration, &fs.omega_dot) < SIM_DERIV_REL_F64,
        "t={t} ω̇"
    );
    assert_eq!(d.body_rate, fs.omega);
    // The ideal accelerometer reads the thrust only: Rᵀ(a + g e₃) = (0, 0, T/m).
    let sf = quad.specific_force(&x, &MotorInput::Force(fs.motor_forces));
    let expect = Vector3::new(0.0, 0.0, fs.thrust / vehicle.mass());
    assert!(rel(&sf, &expect) < SIM_DERIV_REL_F64);
    // q̇ against central differences of the reference attitude (same hemisphere), where
    // the reference is smooth over [t − h, t + h] (not across a piece boundary).
    let h = 1e-5;
    if !smooth_around_t {
        return true;
    }
    let qm = flat_state(vehicle, &at(t - h)).attitude();
    let qp = flat_state(vehicle, &at(t + h)).attitude();
    let q0 = x.attitude;
    let align = |q: Quaternion<f64>| if q.dot(&q0) < 0.0 { -q } else { q };
    let (qm, qp) = (q_vec(&align(qm)), q_vec(&align(qp)));
    let qd = q_vec(&d.attitude_rate);
    for i in 0..4 {
        let fd = (qp[i] - qm[i]) / (2.0 * h);
        assert!(
            (qd[i] - fd).abs() < SIM_QDOT_FD,
            "t={t} q̇[{i}] {} vs {fd}",
            qd[i]
        );
    }
    true
}

#[test]
fn presets_match_the_simulator_parameters() {
    let p = QuadrotorParams::crazyflie21_logging();
    assert_eq!(vehicle_for::<f64>(&p), Vehicle::crazyflie21_logging());
    let p = QuadrotorParams::crazyflie21_stock();
    assert_eq!(
        vehicle_for::<f64>(&p),
        Vehicle::crazyflie21(p.airframe.mass).unwrap()
    );
}

#[test]
fn simulator_derivative_equals_reference_derivatives_on_aggressive_pieces() {
    // Motor limit raised so the simulator does not clamp the aggressive references.
    let mut params = QuadrotorParams::crazyflie21_logging();
    params.airframe.motor_max_thrust = 1.0;
    let quad = Quadrotor::<f64>::new(&params).unwrap();
    let vehicle = vehicle_for::<f64>(&params);
    let mut n = 0;
    for p in common::test_pieces() {
        for k in 1..20 {
            n += check(&quad, &vehicle, &|t| p.eval(t), k as f64 * 0.05, true) as usize;
        }
    }
    assert!(n > 100, "only {n} samples checked");
}

#[test]
fn simulator_derivative_equals_reference_derivatives_on_figure8() {
    let Some(path) = common::data_file("trajectories/figure8.csv") else {
        return;
    };
    #[cfg(feature = "std")]
    {
        let params = QuadrotorParams::crazyflie21_logging();
        let quad = Quadrotor::<f64>::new(&params).unwrap();
        let vehicle = vehicle_for::<f64>(&params);
        let fig8: planning::CfTrajectory<f64> = planning::csv::read_csv_file(&path).unwrap();
        for s in [1.0, 0.6] {
            let traj = fig8.time_scaled(s).unwrap();
            let mut n = 0;
            let steps = (traj.duration() / 0.01) as usize;
            for k in 1..steps {
                let t = k as f64 * 0.01;
                let piece = |t| traj.locate(t).map(|(i, _)| i);
                let smooth = piece(t - 1e-5) == piece(t + 1e-5);
                n += check(&quad, &vehicle, &|t| traj.eval(t), t, smooth) as usize;
            }
            // Figure-8 needs no fallback and no saturation anywhere.
            assert_eq!(n, steps - 1, "×{s}");
        }
    }
    #[cfg(not(feature = "std"))]
    {
        let _ = path;
        eprintln!("skipped: the figure-8 CSV needs feature std");
    }
}
