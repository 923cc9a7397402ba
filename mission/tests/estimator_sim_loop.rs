//! Simulator in the loop of the estimators (`mission::estimator_loop`): the simulator's
//! IMU, flow and ToF models (and motion capture in one scenario) at the Crazyflie's noise
//! levels, analytic hover and figure-8 truth, 20 seeds each, one figure-8 lap (7.28 s,
//! the length of the reference figure-8).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::tolerances as tol;
use mission::estimator_loop::*;

const SEEDS: u64 = 20;
const DURATION: f64 = 7.28;

fn check(tr: Trajectory, with_mocap: bool, pos_limit: f64, check_nees: bool) {
    let r = measure(tr, with_mocap, sim_config(), &SimSetup::default());
    r.print(if with_mocap { " + mocap" } else { "" });
    assert!(r.p <= pos_limit, "position RMS {} > {pos_limit}", r.p);
    assert!(r.v <= 0.05, "velocity RMS {} > 0.05 m/s", r.v);
    assert!(r.a <= 1.0, "attitude RMS {} > 1 deg", r.a);
    if check_nees {
        assert!(
            r.nees > r.lo && r.nees < r.hi,
            "NEES {} outside [{}, {}]",
            r.nees,
            r.lo,
            r.hi
        );
    }
    assert!(r.min_fused > 1500, "too few fused measurements");
}

/// Means over the seeds of one scenario.
struct Summary {
    tr: Trajectory,
    p: f64,
    v: f64,
    a: f64,
    worst: (f64, f64, f64),
    nees: f64,
    lo: f64,
    hi: f64,
    mahony: f64,
    madgwick: f64,
    min_fused: u32,
}

impl Summary {
    fn print(&self, label: &str) {
        println!(
            "{:?}{label}: {SEEDS} seeds x {DURATION} s: MEKF pos RMS {:.4} m (worst {:.4}), vel RMS {:.4} m/s (worst {:.4}), \
             att RMS {:.3} deg (worst {:.3}); NEES {:.2} in [{:.2}, {:.2}]; Mahony att RMS {:.3} deg, Madgwick {:.3} deg",
            self.tr, self.p, self.worst.0, self.v, self.worst.1, self.a, self.worst.2,
            self.nees, self.lo, self.hi, self.mahony, self.madgwick
        );
    }
}

fn measure(
    tr: Trajectory,
    with_mocap: bool,
    config: estimators::MekfConfig<f64>,
    setup: &SimSetup,
) -> Summary {
    let all: Vec<RunResult> = (0..SEEDS)
        .map(|s| run_sim_with(tr, s, config, DURATION, with_mocap, setup).unwrap())
        .collect();
    let mean = |f: fn(&RunResult) -> f64| all.iter().map(f).sum::<f64>() / all.len() as f64;
    let worst = |f: fn(&RunResult) -> f64| all.iter().map(f).fold(0.0, f64::max);
    // Each run's time-averaged NEES counted as one χ²(9) sample: M times the mean over M
    // runs is then χ²(9M) (Bar-Shalom, Li, Kirubarajan 2001, Sec. 5.4.2). The time average
    // has less spread than one sample, so this band is a lenient consistency check.
    let m = SEEDS as f64;
    Summary {
        tr,
        p: mean(|r| r.pos_rms),
        v: mean(|r| r.vel_rms),
        a: mean(|r| r.att_rms_deg),
        worst: (
            worst(|r| r.pos_rms),
            worst(|r| r.vel_rms),
            worst(|r| r.att_rms_deg),
        ),
        nees: mean(|r| r.nees_mean),
        lo: chi2_quantile(9.0 * m, -1.959964) / m,
        hi: chi2_quantile(9.0 * m, 1.959964) / m,
        mahony: mean(|r| r.mahony_att_rms_deg),
        madgwick: mean(|r| r.madgwick_att_rms_deg),
        min_fused: all.iter().map(|r| r.fused).min().unwrap_or(0),
    }
}

#[test]
fn hover_flow_tof() {
    check(
        Trajectory::Hover,
        false,
        tol::SIM_POSITION_FLOW_ONLY_M,
        true,
    );
}

#[test]
fn figure8_flow_tof() {
    check(
        Trajectory::Figure8,
        false,
        tol::SIM_POSITION_FLOW_ONLY_M,
        true,
    );
}

/// With 1 mm motion capture the position variance sits on the firmware's floor
/// `cov_min` = 1e-6 = (1 mm)², so the filter is conservative by construction (NEES ≈ 4.6,
/// printed) and only the error thresholds are asserted here.
#[test]
fn figure8_flow_tof_mocap() {
    check(Trajectory::Figure8, true, 0.05, false);
}

/// The NEES check can fail: the same runs with 10× too little process noise (an
/// over-confident filter) leave the χ² band.
#[test]
fn nees_detects_an_overconfident_filter() {
    let c = estimators::MekfConfig {
        proc_noise_acc_xy: 0.002,
        proc_noise_acc_z: 0.002,
        meas_noise_gyro_roll_pitch: 0.0005,
        meas_noise_gyro_yaw: 0.0005,
        ..sim_config()
    };
    let m = SEEDS as f64;
    let nees = (0..SEEDS)
        .map(|s| {
            run_sim(Trajectory::Figure8, s, c, DURATION, false)
                .unwrap()
                .nees_mean
        })
        .sum::<f64>()
        / m;
    let hi = chi2_quantile(9.0 * m, 1.959964) / m;
    println!("over-confident filter: NEES {nees:.2} (band upper {hi:.2})");
    assert!(nees > hi, "NEES {nees} should exceed {hi}");
}

/// The firmware's default parameters unchanged (process noise 0.5/1 m/s², gyro 0.1 rad/s,
/// 100 m horizontal prior, 0.01 initial std of velocity and attitude) against the same
/// simulated vehicle and initial error as the matched scenarios. The filter is then
/// conservative: NEES below the band (not asserted: being under-confident is the
/// firmware's choice), never above it (over-confident would be a defect). Its
/// larger gyro noise lets the noisy flow pull the tilt more, so velocity and attitude
/// errors are about twice the matched filter's.
#[test]
fn firmware_default_noise() {
    let setup = SimSetup {
        init_error_std: Some(SIM_INITIAL_ERROR_STD),
        ..SimSetup::default()
    };
    for tr in [Trajectory::Hover, Trajectory::Figure8] {
        let r = measure(tr, false, estimators::MekfConfig::default(), &setup);
        r.print(" firmware defaults");
        assert!(r.p <= tol::SIM_POSITION_FLOW_ONLY_M, "position RMS {}", r.p);
        assert!(
            r.v <= tol::SIM_VELOCITY_FIRMWARE_NOISE_M_S,
            "velocity RMS {}",
            r.v
        );
        assert!(r.a <= 1.0, "attitude RMS {} > 1 deg", r.a);
        assert!(
            r.nees < r.hi,
            "NEES {} above {}: over-confident",
            r.nees,
            r.hi
        );
        assert!(r.min_fused > 1500, "too few fused measurements");
    }
}
