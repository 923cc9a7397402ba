//! Records the input sequence of the on-target replay `firmware::figure8_replay`
//! (`firmware/stm32f405/src/cases/firmware_figure8.rs`): a simulated Crazyflie flies one
//! whole figure-8 (4 s) with rfr's Lee controller (f64, true state), and its simulated
//! sensors (sim::sensors, seeded) are written in the firmware's queue units — gyro
//! deg/s, accelerometer G (1 kHz), flow in raw counts after the deck driver's axis flip
//! (100 Hz), ToF in m (40 Hz), motion-capture position (100 Hz).
//!
//! The recording is reproducible: this test regenerates it and fails when the committed
//! file differs (a change in `sim`, `control` or here). To accept a change on purpose:
//! `RFR_BLESS=1 cargo test -p firmware --test record_figure8`, then re-bless the
//! runner's golden file (`RFR_BLESS=1 cargo test --lib --target <host>` in
//! firmware/stm32f405). The simulation is f64 with the host's libm: another platform's
//! libm could change the last digits (this check would say so). The reference
//! (`figure8_reference`) is the same formula as the one the replay evaluates in f32.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use control::{Config, LeeController, LeeGains, Params, Reference, Setpoint, VehicleState};
use linalg::Vector3;
use sim::sensors::{
    FlowParams, FlowSensor, Imu, ImuParams, Mocap, MocapParams, TofParams, TofReading, TofSensor,
};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams};
use std::fmt::Write as _;
use std::path::Path;

/// 4 s at 1 kHz: one period of the figure-8.
const TICKS: usize = 4000;
/// Figure-8 amplitude (m), angular frequency (rad/s: 4 s period), height (m).
const A: f64 = 0.4;
const W: f64 = core::f64::consts::FRAC_PI_2;
const Z: f64 = 0.5;

/// x = A sin ωt, y = A/2 sin 2ωt, z = Z: position, velocity, acceleration.
fn figure8_reference(t: f64) -> [[f64; 3]; 3] {
    let (s1, c1) = (W * t).sin_cos();
    let (s2, c2) = (2.0 * W * t).sin_cos();
    [
        [A * s1, 0.5 * A * s2, Z],
        [A * W * c1, A * W * c2, 0.0],
        [-A * W * W * s1, -2.0 * A * W * W * s2, 0.0],
    ]
}

#[test]
fn committed_recording_is_reproduced() {
    let text = record();
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("stm32f405")
        .join("src")
        .join("cases")
        .join("firmware_figure8.rs");
    if std::env::var_os("RFR_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&out, text).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&out).unwrap_or_default();
    let first_diff = have
        .lines()
        .zip(text.lines())
        .position(|(a, b)| a != b)
        .map_or(have.lines().count().min(text.lines().count()) + 1, |i| {
            i + 1
        });
    assert!(
        have == text,
        "{} differs from a fresh recording (first difference at line {first_diff}): sim, \
         control or the recorder changed. Review, then run `RFR_BLESS=1 cargo test -p \
         firmware --test record_figure8` and re-bless the runner's golden file",
        out.display()
    );
}

/// The recording's text.
fn record() -> String {
    let p = QuadrotorParams::crazyflie21_stock();
    let quad = Quadrotor::<f64>::new(&p).unwrap();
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
    )
    .unwrap();
    let mut flow = FlowSensor::<f64>::new(&FlowParams::default(), 2).unwrap();
    let mut tof = TofSensor::<f64>::new(&TofParams::default(), 3).unwrap();
    let mut mocap = Mocap::<f64>::new(&MocapParams::default(), 4).unwrap();
    let (mut imu_rows, mut flow_rows, mut tof_rows, mut pos_rows) =
        (String::new(), String::new(), String::new(), String::new());
    let mut u = quad.hover_command();
    let dt = 1e-3;
    let mut worst = 0.0f64;
    for tick in 1..=TICKS {
        let t = tick as f64 * dt;
        x = quad.step(&x, &u, dt, Integrator::Rk4).unwrap();
        if t >= 1.0 {
            let [pr, _, _] = figure8_reference(t);
            worst = worst.max((x.position - Vector3::new(pr[0], pr[1], pr[2])).norm());
        }
        let sf = quad.specific_force(&x, &u);
        let s = imu.poll(t, &sf, &x.omega).expect("IMU due every tick");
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
        )
        .unwrap();
        if let Some(f) = flow.poll(t, &x) {
            // The deck's raw counts, then the driver's flip (accpx = −ΔY, accpy = −ΔX).
            let raw = f.to_deck_raw();
            let (px, py) = (-(raw[1] as f32), -(raw[0] as f32));
            writeln!(
                flow_rows,
                "    ({tick}, {px:?}, {py:?}, {:?}),",
                f.dt as f32
            )
            .unwrap();
        }
        if let Some(TofReading::Range { distance, .. }) = tof.poll(t, &x) {
            writeln!(tof_rows, "    ({tick}, {:?}),", distance as f32).unwrap();
        }
        if let Some(m) = mocap.poll(t, &x) {
            let q = m.position;
            writeln!(
                pos_rows,
                "    ({tick}, {:?}, {:?}, {:?}),",
                q[0] as f32, q[1] as f32, q[2] as f32
            )
            .unwrap();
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
    let tol = firmware::tolerances::RECORDED_FIGURE8_TRACKING_M;
    println!("recorded flight: worst tracking error after 1 s {worst:.4} m");
    assert!(
        worst <= f64::from(tol.value),
        "the recorded flight leaves the figure-8 ({worst:.3} m > {} m: {})",
        tol.value,
        tol.reason
    );
    let n = |s: &str| s.lines().count();
    format!(
        "//! Recorded inputs of `firmware::figure8_replay`: {secs} s (one period) of a simulated\n\
         //! figure-8 (x = {A} sin({W:.6} t), y = {A}/2 sin(2·{W:.6} t), z = {Z} m; sim\n\
         //! crazyflie21_stock flown by rfr's Lee controller, tuned gains, true state), sensors\n\
         //! from sim::sensors with seeds 1 (IMU), 2 (flow), 3 (ToF), 4 (mocap).\n\
         //!\n\
         //! GENERATED — do not edit. Generator: `firmware/tests/record_figure8.rs`, which\n\
         //! fails when this file is stale (`RFR_BLESS=1 cargo test -p firmware --test\n\
         //! record_figure8` rewrites it).\n\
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
    )
}
