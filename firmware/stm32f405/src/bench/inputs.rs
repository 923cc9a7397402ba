//! Benchmark inputs, generated deterministically on the target (the host benchmarks'
//! generators) or taken from the recorded figure-8 (SI units through the firmware's own
//! conversions).

use control::{Reference, Setpoint, VehicleState};
use firmware::abi::{RfrAxis3, RfrFlow};
use firmware::convert;
use linalg::{Matrix9, Quaternion, Real, Vector3};
use planning::{Piece, Trajectory};
use rfr_stm32f405::cases::firmware_figure8 as rec;

/// The host benchmarks' LCG entries in [−1, 1) (benches/benches/linalg.rs).
pub fn matrix9(seed: u32) -> Matrix9<f32> {
    let mut s = seed;
    Matrix9::from_fn(|_, _| {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
    })
}

/// A symmetric positive definite 9×9: Bᵀ B + I.
pub fn spd9(seed: u32) -> Matrix9<f32> {
    let b = matrix9(seed);
    b.transpose() * b + Matrix9::identity()
}

/// The host control benchmark's reference and state at phase `k` (benches/benches/control.rs):
/// an aggressive figure-8-like reference, the state 1–2 cm / a few degrees off it.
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

/// The host planning benchmark's 10-piece trajectory (benches/benches/planning.rs).
pub fn trajectory() -> Trajectory<f32, 31> {
    let mut seed = 0x9e37_79b9_u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 20001) as f64 / 10000.0 - 1.0
    };
    let mut t = Trajectory::new();
    for _ in 0..10 {
        let mut p = Piece::<f32>::default();
        for a in 0..4 {
            for i in 0..8 {
                let scale = [1.0, 1.0, 0.2, 0.5][a] / (1 + i) as f64;
                p.p[a][i] = (rnd() * scale) as f32;
            }
        }
        p.p[2][0] = 0.7;
        p.duration = 0.7;
        if t.push(p).is_err() {
            break;
        }
    }
    t
}

fn axis(v: &[f32]) -> RfrAxis3 {
    RfrAxis3 {
        x: v.first().copied().unwrap_or(0.0),
        y: v.get(1).copied().unwrap_or(0.0),
        z: v.get(2).copied().unwrap_or(0.0),
    }
}

/// Recorded IMU sample `i` (1 kHz) in SI units: (gyro rad/s, specific force m/s²).
pub fn imu(i: usize) -> (Vector3<f32>, Vector3<f32>) {
    let row = &rec::IMU[i % rec::IMU.len()];
    let (g, a) = row.split_at(3);
    (convert::gyro(&axis(g)), convert::acc(&axis(a)))
}

/// Number of recorded IMU samples.
pub fn imu_len() -> usize {
    rec::IMU.len()
}

/// A measurement of the recording, at its 1 kHz tick.
#[derive(Clone, Copy, Debug)]
pub enum Meas {
    /// Flow: model pixels x, y, std (px), dt (s).
    Flow(f32, f32, f32, f32),
    /// ToF range and std (m).
    Tof(f32, f32),
    /// Motion-capture position (m).
    Position(Vector3<f32>),
}

/// The measurements arriving at tick `tick` (1-based), in the firmware's order.
pub fn measurements(tick: u32, f: &mut dyn FnMut(Meas)) {
    if let Some(&(_, dpx, dpy, dt)) = rec::FLOW.iter().find(|m| m.0 == tick) {
        let (x, y, std) = convert::flow(&RfrFlow {
            timestamp: tick,
            dpixelx: dpx,
            dpixely: dpy,
            std_dev_x: 2.0,
            std_dev_y: 2.0,
            dt,
        });
        f(Meas::Flow(x, y, std, dt));
    }
    if let Some(&(_, d)) = rec::TOF.iter().find(|m| m.0 == tick) {
        f(Meas::Tof(d, convert::tof_std(d)));
    }
    if let Some(&(_, x, y, z)) = rec::POSITION.iter().find(|m| m.0 == tick) {
        f(Meas::Position(Vector3::new(x, y, z)));
    }
}

/// Start of the recording: position (m).
pub fn start_position() -> Vector3<f32> {
    let p = rec::POSITION[0];
    Vector3::new(p.1, p.2, p.3)
}
