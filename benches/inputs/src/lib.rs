//! The inputs of rfr's benchmarks, one definition for every consumer: the host criterion
//! benches (`benches/benches`), the CPU-time examples of `control`, `sim` and
//! `estimators`, and the Cortex-M4 benchmark firmware (`firmware/stm32f405`, which adds
//! the recorded figure-8 for the estimators). `no_std`, no heap.
//!
//! The target benchmark's instruction counts are the reference: these are the inputs it
//! has always used (the single-precision sine and cosine of [`linalg::Real`], not the
//! host's `std` ones), so its counts do not move.
#![no_std]
#![deny(missing_docs)]

use control::{
    Config, FeedForward, LeeController, LeeGains, Params, Reference, Setpoint, VehicleState,
};
use estimators::{Mekf, MekfConfig};
use linalg::{Matrix, Matrix9, Quaternion, Real, Vector3};
use planning::{Piece, Trajectory};
use sim::{MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};
pub use testkit::XorShift;

/// The matrix entries' generator: a 32-bit LCG (Numerical Recipes' constants), each
/// draw mapped to [−1, 1) from its top 24 bits.
#[derive(Clone, Copy, Debug)]
pub struct Lcg(u32);

impl Lcg {
    /// A generator with state `seed`.
    pub const fn new(seed: u32) -> Self {
        Self(seed)
    }
}

impl Iterator for Lcg {
    type Item = f32;
    fn next(&mut self) -> Option<f32> {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        Some((self.0 >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0)
    }
}

/// An N×N matrix of [`Lcg`] draws from `seed`, row by row.
pub fn matrix<const N: usize>(seed: u32) -> Matrix<f32, N, N> {
    let mut g = Lcg::new(seed);
    Matrix::from_fn(|_, _| g.next().unwrap_or(0.0))
}

/// The 9×9 of [`matrix`].
pub fn matrix9(seed: u32) -> Matrix9<f32> {
    matrix::<9>(seed)
}

/// A symmetric positive definite 9×9 (a covariance-like innovation matrix): Bᵀ B + I
/// with B = [`matrix9`]`(seed)`.
pub fn spd9(seed: u32) -> Matrix9<f32> {
    let b = matrix9(seed);
    b.transpose() * b + Matrix9::identity()
}

/// The host benchmarks' controller: `gains`, the 34.7 g Crazyflie, feed-forward `ff`.
pub fn lee_controller(gains: LeeGains<f32>, ff: FeedForward) -> LeeController<f32> {
    LeeController::new(
        gains,
        Params::crazyflie(0.0347),
        Config {
            feed_forward: ff,
            ..Config::default()
        },
    )
}

/// The controller's input at phase `k` (2 ms apart): an aggressive figure-8-like
/// reference with jerk and snap, and a state 1–2 cm, 5 cm/s and a few degrees off it.
pub fn lee_inputs(k: u32) -> (VehicleState<f32>, Setpoint<f32>) {
    let t = k as f32 * 0.002;
    let (s, c) = Real::sin_cos(1.7 * t);
    let r = Reference {
        position: Vector3::new(0.8 * s, 0.5 * c, 1.0),
        velocity: Vector3::new(1.36 * c, -0.85 * s, 0.0),
        acceleration: Vector3::new(-2.3 * s, -1.4 * c, 0.1),
        jerk: Vector3::new(-3.9 * c, 2.4 * s, 0.0),
        snap: Some(Vector3::new(6.7 * s, 4.1 * c, 0.0)),
        yaw: 0.3 * s,
        yaw_rate: 0.5 * c,
        yaw_acceleration: -0.85 * s,
        angular_velocity: None,
        angular_acceleration: None,
    };
    let x = VehicleState {
        position: r.position + Vector3::new(0.01, -0.02, 0.015),
        velocity: r.velocity + Vector3::new(-0.05, 0.02, 0.0),
        attitude: Quaternion::from_euler(0.1 * s - 0.05, 0.2 * c, 0.3 * s + 0.02),
        angular_velocity: Vector3::new(0.4 * c, -0.3 * s, 0.2),
    };
    (x, Setpoint::Position(r))
}

/// The torque of the mixer-only benchmark's call `i` (N·m): small roll/pitch, a yaw
/// torque stepping through 8 values.
pub fn mixer_torque(i: usize) -> Vector3<f32> {
    Vector3::new(1e-3, -5e-4, (i & 7) as f32 * 1e-4)
}

/// A ten-piece degree-7 trajectory shaped like the figure-8: 0.7 s pieces with
/// [`XorShift`] coefficients decaying with the power (|a| of a few m/s²), z around 0.7 m.
pub fn trajectory<T: Real>() -> Trajectory<T, 31> {
    let mut rng = XorShift::new(0x9e37_79b9);
    let mut t = Trajectory::new();
    for _ in 0..10 {
        let mut p = Piece::<T>::default();
        for a in 0..4 {
            for i in 0..8 {
                let scale = [1.0, 1.0, 0.2, 0.5][a] / (1 + i) as f64;
                p.p[a][i] = T::from_f64(rng.symmetric() * scale);
            }
        }
        p.p[2][0] = T::from_f64(0.7);
        p.duration = T::from_f64(0.7);
        if t.push(p).is_err() {
            break;
        }
    }
    t
}

/// The times (s) the trajectory benchmarks evaluate at, `i` in 0..64: spread over all
/// ten pieces (computed in `T`, as the target benchmark always has).
pub fn trajectory_time<T: Real>(i: usize) -> T {
    T::from_f64(i as f64) * T::from_f64(0.1093)
}

/// The host MEKF benchmarks' gyro input (rad/s).
pub const GYRO: Vector3<f32> = Vector3::new(0.01, -0.02, 0.03);
/// The host MEKF benchmarks' specific force (m/s², level).
pub const ACC: Vector3<f32> = Vector3::new(0.0, 0.0, 9.81);
/// The host complementary-filter benchmarks' specific force (m/s², slightly tilted).
pub const ACC_TILTED: Vector3<f32> = Vector3::new(0.1, -0.2, 9.81);
/// The host MEKF benchmarks' position measurement (m).
pub const POSITION: Vector3<f32> = Vector3::new(0.1, -0.2, 1.0);

/// The host MEKF benchmarks' filter: 200 IMU samples at 1 kHz with flow and ToF at
/// 100 Hz, so that P has its cross-correlations. `None` if the filter rejects its
/// configuration.
pub fn mekf_filter() -> Option<Mekf<f32>> {
    let mut f = Mekf::new(
        MekfConfig::default(),
        POSITION,
        Quaternion::from_euler(0.05, -0.03, 0.4),
    )
    .ok()?;
    for k in 0..200 {
        let _ = f.add_imu(&GYRO, &ACC, 0.001);
        if k % 10 == 0 {
            let _ = f.update_flow(0.1, -0.1, 0.2, 0.01);
            let _ = f.update_tof(1.0, 0.0025);
        }
    }
    Some(f)
}

/// The simulator benchmarks' model, state and command: `full` switches every model term
/// on (first-order motors, drag, velocity moment, torque offset), otherwise the shipped
/// logging parameter set. The state is tilted, translating and spinning near hover, the
/// motors slightly unequal. `None` if the parameters are rejected.
pub fn sim_model<T: Real>(full: bool) -> Option<(Quadrotor<T>, QuadrotorState<T>, MotorInput<T>)> {
    let p = if full {
        QuadrotorParams {
            motor_time_constant: 0.03,
            linear_drag: [0.01, 0.012, 0.02],
            velocity_moment: [[0.0, -2e-4], [2e-4, 0.0], [1e-5, -1e-5]],
            torque_offset: [1e-6, -2e-6, 5e-7],
            ..QuadrotorParams::crazyflie21_logging()
        }
    } else {
        QuadrotorParams::crazyflie21_logging()
    };
    let quad = Quadrotor::<T>::new(&p).ok()?;
    let mut x = quad.hover_state(Vector3::new(T::ZERO, T::ZERO, T::ONE));
    x.velocity = Vector3::new(T::from_f64(0.3), T::from_f64(-0.2), T::from_f64(0.1));
    x.attitude = Quaternion::from_euler(T::from_f64(0.1), T::from_f64(-0.05), T::from_f64(0.5));
    x.omega = Vector3::new(T::from_f64(0.5), T::from_f64(-0.3), T::from_f64(1.0));
    let h = quad.hover_rpm();
    let u = MotorInput::Rpm([
        h * T::from_f64(1.001),
        h * T::from_f64(0.999),
        h * T::from_f64(1.0005),
        h * T::from_f64(0.9995),
    ]);
    Some((quad, x, u))
}
