//! The identification pipeline on a simulated flight with known aerodynamic terms: the
//! fit must recover them (runs without RFR_DATA). The flight is flown by a simple
//! attitude PD loop plus excitation so that ω, v_b and rpm all vary.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use linalg::{Quaternion, Vector3};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState, Wrench};
use sysid::fit;
use sysid::flight::Flight;

const DT: f64 = 0.002;
const N: usize = 6000;

fn truth() -> QuadrotorParams {
    let mut airframe = sim::Airframe::crazyflie21_logging();
    airframe.thrust_coefficient = 2.16e-10;
    QuadrotorParams {
        airframe,
        torque_offset: [-2.5e-4, 1.2e-4, 4.0e-5],
        velocity_moment: [[1.0e-5, 3.8e-4], [-6.5e-4, 2.0e-5], [-1.0e-5, 2.0e-5]],
        linear_drag: [1.4e-2, 1.2e-2, 7.0e-3],
        ..QuadrotorParams::crazyflie21_logging()
    }
}

fn fly(p: &QuadrotorParams) -> Flight {
    let quad = Quadrotor::<f64>::new(p).unwrap();
    let mut x = QuadrotorState {
        position: Vector3::new(0.0, 0.0, 0.7),
        velocity: Vector3::new(0.6, -0.4, 0.1),
        attitude: Quaternion::identity(),
        omega: Vector3::zeros(),
        motor_rpm: [quad.hover_rpm(); 4],
    };
    let mut f = Flight {
        name: "synthetic".into(),
        t: Vec::new(),
        gyro: Vec::new(),
        acc: Vec::new(),
        rpm: Vec::new(),
        pwm: Vec::new(),
        vbat: Vec::new(),
        vel: Vec::new(),
        est_z: Vec::new(),
        airborne: Vec::new(),
        mocap_t: Vec::new(),
        mocap_p: Vec::new(),
        mocap_q: Vec::new(),
        repair: None,
    };
    for i in 0..N {
        let t = i as f64 * DT;
        // Attitude PD towards a wandering reference tilt, velocity held by tilting
        // against it; the controller does not know the offset or the velocity moment
        // (like the real one), so its rpm pattern carries them.
        let vb = x.attitude.inverse_rotate(&x.velocity);
        let tilt_ref = Vector3::new(
            0.08 * (2.1 * t).sin() - 0.05 * vb.y(),
            0.08 * (1.3 * t).cos() + 0.05 * vb.x(),
            0.0,
        );
        let err = Quaternion::from_euler(tilt_ref.x(), tilt_ref.y(), 0.3 * (0.7 * t).sin())
            .conjugate()
            * x.attitude;
        let e = err.log();
        let kp = Vector3::new(4e-3, 4e-3, 2e-3);
        let kd = Vector3::new(4e-4, 4e-4, 4e-4);
        let torque = Vector3::new(
            -kp.x() * e.x() - kd.x() * x.omega.x(),
            -kp.y() * e.y() - kd.y() * x.omega.y(),
            -kp.z() * e.z() - kd.z() * x.omega.z(),
        ) + Vector3::new(
            3e-5 * (17.0 * t).sin(),
            3e-5 * (23.0 * t).cos(),
            1e-5 * (11.0 * t).sin(),
        );
        let thrust = p.airframe.mass
            * (p.airframe.gravity - 1.5 * (x.position.z() - 0.7) - 1.0 * x.velocity.z()
                + 0.6 * (3.0 * t).sin());
        let forces = quad.forces_from_wrench(&Wrench { thrust, torque });
        let rpm: [f64; 4] = core::array::from_fn(|k| quad.force_to_rpm(forces[k]));
        let u = MotorInput::Rpm(rpm);
        f.t.push(t);
        f.gyro.push(x.omega);
        f.acc.push(quad.specific_force(&x, &u));
        f.rpm.push(rpm);
        f.pwm.push([0.0; 4]);
        f.vbat.push(3.7);
        f.vel.push(x.velocity);
        f.est_z.push(x.position.z());
        f.airborne.push(true);
        f.mocap_t.push(t);
        f.mocap_p.push(x.position);
        f.mocap_q.push(x.attitude);
        x = quad.step(&x, &u, DT, Integrator::Rk4).unwrap();
    }
    f
}

#[test]
fn fit_recovers_known_aerodynamic_terms() {
    let p = truth();
    let flight = fly(&p);
    // The flight must actually excite the regressors.
    let vmax = flight.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(vmax > 0.3, "velocity excitation {vmax}");
    let base = QuadrotorParams::crazyflie21_logging();
    let a = fit::fit_aero(&[&flight], &base).unwrap();
    eprintln!("fit: {a:?}");
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    // ω̇ from the local quadratic fit is the only approximation: tight bounds.
    assert!(
        rel(a.kf, p.airframe.thrust_coefficient) < 1e-3,
        "kf {:e}",
        a.kf
    );
    for ax in 0..3 {
        assert!(
            (a.torque_offset[ax] - p.torque_offset[ax]).abs() < 2e-6,
            "τ0[{ax}] {:e}",
            a.torque_offset[ax]
        );
        assert!(
            (a.linear_drag[ax] - p.linear_drag[ax]).abs() < 5e-4,
            "D[{ax}] {:e}",
            a.linear_drag[ax]
        );
        for c in 0..2 {
            let (got, want) = (a.velocity_moment[ax][c], p.velocity_moment[ax][c]);
            assert!(
                (got - want).abs() < 1e-5,
                "M[{ax}][{c}] {got:e} vs {want:e}"
            );
        }
    }
    // With the true terms the residual is (nearly) gone; without them it is not.
    for ax in 0..3 {
        assert!(
            a.torque_rms[ax].1 < 0.05 * a.torque_rms[ax].0,
            "τ residual {:?}",
            a.torque_rms[ax]
        );
    }
}

#[test]
fn hover_check_recovers_kf() {
    let p = truth();
    let flight = fly(&p);
    let h = fit::hover_check(&flight, &QuadrotorParams::crazyflie21_logging(), 2.3e-10);
    // m a_z = kf Σrpm² − d_z v_bz: the drag term is small, so kf within 1 %.
    assert!(
        (h.kf_flight / p.airframe.thrust_coefficient - 1.0).abs() < 0.01,
        "{:e}",
        h.kf_flight
    );
}
