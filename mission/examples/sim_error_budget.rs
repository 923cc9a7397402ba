//! Error budget of the flow + ToF MEKF in the simulator: the sim-in-the-loop scenarios
//! of `tests/estimator_sim_loop.rs` (`mission::estimator_loop`, 20 seeds, one 7.28 s lap)
//! with one cause of error changed at a time, to show what the position RMS is made of.
//! Prints a table (docs/estimation.md).
//!
//! `cargo run --release -p mission --example sim_error_budget`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::MekfConfig;
use mission::estimator_loop::*;

const SEEDS: u64 = 20;

fn row(name: &str, tr: Trajectory, cfg: MekfConfig<f64>, dur: f64, setup: &SimSetup) {
    let all: Vec<RunResult> = (0..SEEDS)
        .map(|s| run_sim_with(tr, s, cfg, dur, false, setup).unwrap())
        .collect();
    let m = |f: fn(&RunResult) -> f64| all.iter().map(f).sum::<f64>() / SEEDS as f64;
    println!(
        "| {tr:?} | {name} | {:.1} | {:.1} | {:.2} | {:.1} |",
        100.0 * m(|r| r.pos_rms),
        100.0 * m(|r| r.vel_rms),
        m(|r| r.att_rms_deg),
        m(|r| r.nees_mean),
    );
}

fn main() {
    let lap = 7.28;
    let base = sim_config();
    let d = SimSetup::default();
    println!("| trajectory | variant | pos RMS cm | vel RMS cm/s | att RMS deg | NEES |");
    println!("|---|---|---|---|---|---|");
    for tr in [Trajectory::Hover, Trajectory::Figure8] {
        row("baseline (test setup)", tr, base, lap, &d);
        let exact = SimSetup {
            init_error_std: Some((1e-6, 1e-6, 1e-6)),
            ..d.clone()
        };
        row("no initial error", tr, base, lap, &exact);
        let mut no_bias = d.clone();
        no_bias.imu.gyro_bias_random_walk = 0.0;
        no_bias.imu.accel_bias_random_walk = 0.0;
        row("no IMU bias walk", tr, base, lap, &no_bias);
        for px in [0.1, 0.05] {
            let s = SimSetup {
                flow_noise_px: px,
                ..d.clone()
            };
            row(&format!("flow noise {px} px"), tr, base, lap, &s);
        }
        let floor = MekfConfig {
            cov_min: 1e-12,
            ..base
        };
        row("cov_min 1e-12 (no floor)", tr, floor, lap, &d);
        row("half lap (3.64 s)", tr, base, lap / 2.0, &d);
        row("two laps (14.56 s)", tr, base, 2.0 * lap, &d);
        let fw = MekfConfig {
            init_std_xy: base.init_std_xy,
            init_std_z: base.init_std_z,
            init_std_vel: base.init_std_vel,
            init_std_roll_pitch: base.init_std_roll_pitch,
            init_std_yaw: base.init_std_yaw,
            ..MekfConfig::default()
        };
        row("firmware process noise", tr, fw, lap, &d);
        let truth_init = SimSetup {
            init_error_std: Some(SIM_INITIAL_ERROR_STD),
            ..d.clone()
        };
        row(
            "firmware defaults (all, incl. 100 m prior)",
            tr,
            MekfConfig::default(),
            lap,
            &truth_init,
        );
    }
}
