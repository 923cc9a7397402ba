//! Open-loop validation: the figure-8's flatness inputs (×1.0 and ×0.6 time scale) flown
//! in the `sim` 3D model without feedback (ideal motors, no aerodynamic terms).
//!
//! Result: until the first piece boundary the errors are RK4's (∝ dt⁴, ~1e-12); from
//! then on they grow exactly as the reference's own jumps at the boundaries predict —
//! the CSV's six printed decimals make the pieces join only to ~1e-6 in p, v, R, ω,
//! and an open-loop quadrotor turns an attitude offset δθ into g·δθ·t²/2 of position.
#![cfg(feature = "std")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::openloop::{boundary_jumps, drift_bound, max_until, run, vehicle_for, Hold};
use common::tolerances::*;
use linalg::Vector3;
use planning::csv::read_csv_file;
use planning::{CfTrajectory, Trajectory};
use sim::QuadrotorParams;

const SCALES: [f64; 2] = [1.0, 0.6];

fn figure8() -> Option<CfTrajectory<f64>> {
    let path = common::data_file("trajectories/figure8.csv")?;
    let t: CfTrajectory<f64> = read_csv_file(&path).unwrap();
    // Flown offset to flight height (0.7 m in the shared logs); no ground in the model.
    Some(t.translated(&Vector3::new(0.0, 0.0, 0.7), 0.0).unwrap())
}

#[test]
fn smooth_phase_errors_are_at_integrator_level() {
    let Some(fig8) = figure8() else { return };
    let params = QuadrotorParams::crazyflie21_logging();
    for s in SCALES {
        let traj = fig8.time_scaled(s).unwrap();
        let first = traj.pieces()[0].duration;
        let r = run(&traj, &params, 1e-3, first, Hold::Stage);
        assert_eq!(
            r.saturated_steps, 0,
            "×{s}: reference needs saturated motors"
        );
        let m = max_until(&r.samples, first);
        assert!(m.pos < OPENLOOP_SMOOTH_POS, "×{s} pos {:e}", m.pos);
        assert!(m.vel < OPENLOOP_SMOOTH_VEL, "×{s} vel {:e}", m.vel);
        assert!(m.rot < OPENLOOP_SMOOTH_ROT, "×{s} rot {:e}", m.rot);
        assert!(m.omega < OPENLOOP_SMOOTH_OMEGA, "×{s} ω {:e}", m.omega);
        // And every piece on its own, started from its exact state.
        for (i, piece) in traj.pieces().iter().enumerate() {
            let one = Trajectory::<f64, 1>::from_pieces(&[*piece]).unwrap();
            let m = max_until(
                &run(&one, &params, 1e-3, piece.duration, Hold::Stage).samples,
                1e9,
            );
            assert!(
                m.pos < OPENLOOP_SMOOTH_POS,
                "×{s} piece {i} pos {:e}",
                m.pos
            );
            assert!(
                m.omega < OPENLOOP_SMOOTH_OMEGA,
                "×{s} piece {i} ω {:e}",
                m.omega
            );
        }
    }
}

#[test]
fn rk4_error_is_fourth_order_in_dt() {
    let Some(fig8) = figure8() else { return };
    let params = QuadrotorParams::crazyflie21_logging();
    for s in SCALES {
        let traj = fig8.time_scaled(s).unwrap();
        let e = |dt| max_until(&run(&traj, &params, dt, 0.5, Hold::Stage).samples, 0.5).pos;
        let ratio = e(2e-3) / e(1e-3);
        assert!(
            (RK4_RATIO_RANGE.0..=RK4_RATIO_RANGE.1).contains(&ratio),
            "×{s}: error ratio {ratio} for dt 2 ms / 1 ms"
        );
    }
}

#[test]
fn full_run_drift_is_explained_by_reference_jumps() {
    let Some(fig8) = figure8() else { return };
    let params = QuadrotorParams::crazyflie21_logging();
    let vehicle = vehicle_for::<f64>(&params);
    for s in SCALES {
        let traj = fig8.time_scaled(s).unwrap();
        let jumps = boundary_jumps(&traj, &vehicle);
        let r = run(&traj, &params, 1e-3, traj.duration(), Hold::Stage);
        assert_eq!(r.saturated_steps, 0);
        for smp in &r.samples {
            let b = drift_bound(&jumps, smp.t, params.airframe.gravity);
            assert!(
                smp.pos <= DRIFT_BOUND_FACTOR * b + OPENLOOP_SMOOTH_POS,
                "×{s} t={:.3}: pos error {:e} > {DRIFT_BOUND_FACTOR}× explained {b:e}",
                smp.t,
                smp.pos
            );
        }
        let last = r.samples.last().unwrap();
        let b = drift_bound(&jumps, last.t, params.airframe.gravity);
        assert!(
            last.pos >= DRIFT_EXPLAINED_MIN * b,
            "×{s}: final error {:e} far below the explained {b:e}",
            last.pos
        );
    }
}

#[test]
fn zero_order_hold_is_first_order() {
    // What a discrete loop does: the command of the step start, held. The input then lags
    // by dt/2 on average, so the error halves with dt (first order), and it is orders of
    // magnitude above the stage-exact run: open-loop validation needs the exact input.
    let Some(fig8) = figure8() else { return };
    let params = QuadrotorParams::crazyflie21_logging();
    let e = |dt| max_until(&run(&fig8, &params, dt, 0.5, Hold::ZeroOrder).samples, 0.5).pos;
    let ratio = e(2e-3) / e(1e-3);
    assert!((1.8..=2.2).contains(&ratio), "ZOH ratio {ratio}");
    assert!(e(1e-3) > 1e4 * OPENLOOP_SMOOTH_POS);
}

#[test]
fn f32_smooth_phase_stays_at_f32_rounding_level() {
    let Some(path) = common::data_file("trajectories/figure8.csv") else {
        return;
    };
    let t32: CfTrajectory<f32> = read_csv_file(&path).unwrap();
    let params = QuadrotorParams::crazyflie21_logging();
    for s in SCALES {
        let traj = t32.time_scaled(s as f32).unwrap();
        let first = traj.pieces()[0].duration as f64;
        let m = max_until(
            &run(&traj, &params, 1e-3, first, Hold::Stage).samples,
            first,
        );
        assert!(m.pos < OPENLOOP_SMOOTH_POS_F32, "f32 ×{s}: {:e}", m.pos);
    }
}
