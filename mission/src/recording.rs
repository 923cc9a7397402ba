//! The recorder of the on-target replay's inputs (`firmware::figure8_replay` in
//! `firmware/stm32f405/src/cases/firmware_figure8.rs`): a simulated Crazyflie flies one
//! whole figure-8 (4 s) with rfr's Lee controller (f64, true state), and its simulated
//! sensors (`sim::sensors`, seeded) are written in the firmware's queue units — gyro
//! deg/s, accelerometer G (1 kHz), flow in raw counts after the deck driver's axis flip
//! (100 Hz), ToF in m (40 Hz), motion-capture position (100 Hz).
//!
//! Its own mode of the closed loop, unlike [`crate::flight`] and
//! [`crate::closed_loop`]: the plant steps first and the sensors sample the new state,
//! then the controller runs on even ticks from tick 2 on (the hover command holds
//! before), and its wrench is inverted exactly into motor forces clamped at zero (no
//! mixer, no PWM). The replay needs plausible sensor data of a figure-8, not a flight
//! of the firmware; the mode is kept as it is so the committed recording does not
//! change. The simulation is f64 with the host's libm: another platform's libm could
//! change the last digits (the check in `mission/tests/record_figure8.rs` would say
//! so). [`figure8_reference`] is the formula the replay evaluates in f32.

use anyhow::{anyhow, Context, Result};
use control::{Config, LeeController, LeeGains, Params, Reference, Setpoint, VehicleState};
use linalg::Vector3;
use sim::sensors::{
    FlowParams, FlowSensor, Imu, ImuParams, Mocap, MocapParams, TofParams, TofReading, TofSensor,
};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams};
use std::fmt::Write as _;

/// A recording: the Rust source of `firmware_figure8.rs` and how well the recorded
/// flight followed the figure-8.
#[derive(Clone, Debug)]
pub struct Recording {
    /// The file's text.
    pub text: String,
    /// Worst distance from the reference after the first second \[m\].
    pub worst_tracking_m: f64,
}

/// 4 s at 1 kHz: one period of the figure-8.
pub const TICKS: usize = 4000;
/// Figure-8 amplitude (m).
pub const A: f64 = 0.4;
/// Figure-8 angular frequency (rad/s: 4 s period).
pub const W: f64 = core::f64::consts::FRAC_PI_2;
/// Figure-8 height (m).
pub const Z: f64 = 0.5;

/// x = A sin ωt, y = A/2 sin 2ωt, z = Z: position, velocity, acceleration.
pub fn figure8_reference(t: f64) -> [[f64; 3]; 3] {
    let (s1, c1) = (W * t).sin_cos();
    let (s2, c2) = (2.0 * W * t).sin_cos();
    [
        [A * s1, 0.5 * A * s2, Z],
        [A * W * c1, A * W * c2, 0.0],
        [-A * W * W * s1, -2.0 * A * W * W * s2, 0.0],
    ]
}

/// Flies the recording's figure-8 and returns the recording.
///
/// # Errors
/// A sensor model refused its parameters, or the simulation failed.
pub fn figure8() -> Result<Recording> {
    let p = QuadrotorParams::crazyflie21_stock();
    let quad = Quadrotor::<f64>::new(&p).context("invalid plant")?;
    let mut x = quad.hover_state(Vector3::new(0.0, 0.0, Z));
    let mut lee = LeeController::new(
        LeeGains::<f64>::tuned(),
        Params::crazyflie(p.airframe.mass),
        Config::default(),
    );
    let mut imu = Imu::<f64>::new(
        &ImuParams {
            rate_hz: 1000.0,
            ..ImuParams::default()
        },
        1,
    )?;
    let mut flow = FlowSensor::<f64>::new(&FlowParams::default(), 2)?;
    let mut tof = TofSensor::<f64>::new(&TofParams::default(), 3)?;
    let mut mocap = Mocap::<f64>::new(&MocapParams::default(), 4)?;
    let (mut imu_rows, mut flow_rows, mut tof_rows, mut pos_rows) =
        (String::new(), String::new(), String::new(), String::new());
    let mut u = quad.hover_command();
    let dt = 1e-3;
    let mut worst = 0.0f64;
    for tick in 1..=TICKS {
        let t = tick as f64 * dt;
        x = quad
            .step(&x, &u, dt, Integrator::Rk4)
            .map_err(|e| anyhow!("simulation failed at t = {t} s: {e:?}"))?;
        if t >= 1.0 {
            let [pr, _, _] = figure8_reference(t);
            worst = worst.max((x.position - Vector3::new(pr[0], pr[1], pr[2])).norm());
        }
        let sf = quad.specific_force(&x, &u);
        let s = imu
            .poll(t, &sf, &x.omega)
            .ok_or_else(|| anyhow!("no IMU sample at t = {t} s"))?;
        let d = 180.0 / core::f64::consts::PI;
        let g = 9.81;
        writeln!(
            imu_rows,
            "    [{:?}, {:?}, {:?}, {:?}, {:?}, {:?}],",
            (s.gyro[0] * d) as f32,
            (s.gyro[1] * d) as f32,
            (s.gyro[2] * d) as f32,
            (s.accel[0] / g) as f32,
            (s.accel[1] / g) as f32,
            (s.accel[2] / g) as f32
        )?;
        if let Some(f) = flow.poll(t, &x) {
            // The deck's raw counts, then the driver's flip (accpx = −ΔY, accpy = −ΔX).
            let raw = f.to_deck_raw();
            let (px, py) = (-(raw[1] as f32), -(raw[0] as f32));
            writeln!(
                flow_rows,
                "    ({tick}, {px:?}, {py:?}, {:?}),",
                f.dt as f32
            )?;
        }
        if let Some(TofReading::Range { distance, .. }) = tof.poll(t, &x) {
            writeln!(tof_rows, "    ({tick}, {:?}),", distance as f32)?;
        }
        if let Some(m) = mocap.poll(t, &x) {
            let q = m.position;
            writeln!(
                pos_rows,
                "    ({tick}, {:?}, {:?}, {:?}),",
                q[0] as f32, q[1] as f32, q[2] as f32
            )?;
        }
        if tick % 2 == 0 {
            let [pr, vr, ar] = figure8_reference(t);
            let r = Reference {
                position: Vector3::new(pr[0], pr[1], pr[2]),
                velocity: Vector3::new(vr[0], vr[1], vr[2]),
                acceleration: Vector3::new(ar[0], ar[1], ar[2]),
                ..Reference::default()
            };
            let st = VehicleState {
                position: x.position,
                velocity: x.velocity,
                attitude: x.attitude,
                angular_velocity: x.omega,
            };
            let c = lee.step(&st, &Setpoint::Position(r), 2e-3).command;
            let f = quad.forces_from_wrench(&sim::Wrench {
                thrust: c.thrust,
                torque: c.torque,
            });
            u = MotorInput::Force(f.map(|v| v.max(0.0)));
        }
    }
    let n = |s: &str| s.lines().count();
    let text = format!(
        "//! Recorded inputs of `firmware::figure8_replay`: {secs} s (one period) of a simulated\n\
         //! figure-8 (x = {A} sin({W:.6} t), y = {A}/2 sin(2·{W:.6} t), z = {Z} m; sim\n\
         //! crazyflie21_stock flown by rfr's Lee controller, tuned gains, true state), sensors\n\
         //! from sim::sensors with seeds 1 (IMU), 2 (flow), 3 (ToF), 4 (mocap).\n\
         //!\n\
         //! GENERATED — do not edit. Generator: `mission::recording::figure8`, checked by\n\
         //! `mission/tests/record_figure8.rs`, which fails when this file is stale\n\
         //! (`RFR_BLESS=1 cargo test -p mission --test record_figure8` rewrites it).\n\
         //! Units as the firmware's queue: gyro deg/s, acc G, flow raw counts in body\n\
         //! axes, ToF m, position m.\n\
         #![allow(clippy::approx_constant, clippy::excessive_precision)]\n\n\
         /// Figure-8 amplitude (m).\npub const A: f32 = {A:?};\n\
         /// Angular frequency (rad/s).\npub const W: f32 = {W:?};\n\
         /// Height (m).\npub const Z: f32 = {Z:?};\n\n\
         /// Per 1 kHz tick (tick = index + 1): gyro x, y, z (deg/s), acc x, y, z (G).\n\
         pub static IMU: [[f32; 6]; {TICKS}] = [\n{imu_rows}];\n\n\
         /// (tick, dpixelx, dpixely, dt): flow entries.\n\
         pub static FLOW: [(u32, f32, f32, f32); {}] = [\n{flow_rows}];\n\n\
         /// (tick, range m): ToF entries.\n\
         pub static TOF: [(u32, f32); {}] = [\n{tof_rows}];\n\n\
         /// (tick, x, y, z): motion-capture position entries.\n\
         pub static POSITION: [(u32, f32, f32, f32); {}] = [\n{pos_rows}];\n",
        n(&flow_rows),
        n(&tof_rows),
        n(&pos_rows),
        secs = TICKS / 1000,
    );
    Ok(Recording {
        text,
        worst_tracking_m: worst,
    })
}
