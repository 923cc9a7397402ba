//! Benchmark inputs: the synthetic ones of `bench_inputs` (the same as the host
//! benchmarks'), and the recorded figure-8 (SI units through the firmware's own
//! conversions), which only the target replays.

use firmware::abi::{RfrAxis3, RfrFlow};
use firmware::convert;
use linalg::Vector3;
use rfr_stm32f405::cases::firmware_figure8 as rec;

/// The synthetic inputs, shared with the host benches and CPU-time examples.
pub use bench_inputs::{lee_inputs, matrix9, spd9, trajectory, trajectory_time};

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
