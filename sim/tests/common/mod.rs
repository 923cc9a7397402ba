//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use linalg::{Quaternion, Real, Vector3};
use sim::{Quadrotor, QuadrotorParams, QuadrotorState};

/// Crazyflie logging configuration with every aerodynamic and motor term switched on
/// (values of plausible magnitude, so the full model is exercised).
pub fn full_params() -> QuadrotorParams {
    QuadrotorParams {
        motor_time_constant: 0.03,
        linear_drag: [0.01, 0.012, 0.02],
        velocity_moment: [[0.0, -2e-4], [2e-4, 0.0], [1e-5, -1e-5]],
        torque_offset: [1e-6, -2e-6, 5e-7],
        ..QuadrotorParams::crazyflie21_logging()
    }
}

/// A torque-free rigid body: gravity 0, motors off.
pub fn torque_free(inertia_diag: [f64; 3]) -> QuadrotorParams {
    QuadrotorParams::with_airframe(vehicle::Airframe {
        inertia: [
            [inertia_diag[0], 0.0, 0.0],
            [0.0, inertia_diag[1], 0.0],
            [0.0, 0.0, inertia_diag[2]],
        ],
        gravity: 0.0,
        ..vehicle::Airframe::crazyflie21_logging()
    })
}

/// `|a − b| ≤ ALGEBRA_REL · max(|a|, |b|)`.
pub fn rel_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= sim::tolerances::ALGEBRA_REL * a.abs().max(b.abs())
}

/// Rotation angle between two attitudes [rad], accurate for tiny angles (through the
/// quaternion log / atan2; `Quaternion::angle_to` uses acos and reads 0 below ≈1e-8).
pub fn angle_between<T: Real>(a: &Quaternion<T>, b: &Quaternion<T>) -> f64 {
    (a.conjugate() * *b).log().norm().to_f64()
}

/// Combined error between two states: position + velocity + rotation angle + ω [SI].
pub fn state_error<T: Real>(a: &QuadrotorState<T>, b: &QuadrotorState<T>) -> f64 {
    let dp = (a.position - b.position).norm().to_f64();
    let dv = (a.velocity - b.velocity).norm().to_f64();
    let dq = angle_between(&a.attitude, &b.attitude);
    let dw = (a.omega - b.omega).norm().to_f64();
    dp + dv + dq + dw
}

/// A smooth, non-trivial initial state: tilted, moving, spinning, motors away from
/// their command.
pub fn smooth_initial<T: Real>(quad: &Quadrotor<T>) -> QuadrotorState<T> {
    let h = quad.hover_rpm();
    QuadrotorState {
        position: Vector3::new(T::from_f64(0.1), T::from_f64(-0.2), T::ONE),
        velocity: Vector3::new(T::from_f64(0.5), T::from_f64(-0.3), T::from_f64(0.2)),
        attitude: Quaternion::from_euler(T::from_f64(0.2), T::from_f64(-0.1), T::from_f64(0.7)),
        omega: Vector3::new(T::from_f64(1.0), T::from_f64(-0.5), T::from_f64(2.0)),
        motor_rpm: [
            h * T::from_f64(0.95),
            h * T::from_f64(1.02),
            h * T::from_f64(1.01),
            h * T::from_f64(0.99),
        ],
    }
}

/// A constant command near hover with small differential torques.
pub fn smooth_command<T: Real>(quad: &Quadrotor<T>) -> sim::MotorInput<T> {
    let h = quad.hover_rpm();
    sim::MotorInput::Rpm([
        h * T::from_f64(1.01),
        h * T::from_f64(0.995),
        h * T::from_f64(1.003),
        h * T::from_f64(0.999),
    ])
}
