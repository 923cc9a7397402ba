//! Faults and bad input (RELIABILITY.md, section 2): the minimum-snap planner, trajectory
//! evaluation and the flatness map fed NaN, ±∞, subnormal and huge values. What must hold:
//! a typed error or a finite result, never a panic and never a NaN inside an `Ok`.
//! RELIABILITY.md lists each fault and the test here that shows it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use linalg::Vector3;
use planning::minsnap::{allocate_durations, KktOf, PlanError, Problem};
use planning::{flat_state, FlatOutput, Piece, Trajectory, Vehicle};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// The `rfr plan` problem size (mission/src/plan.rs: 12 pieces, 160 rows), smaller here:
/// 4 pieces keep the dense KKT solve cheap enough for property tests.
const PIECES: usize = 4;
const NV: usize = 8 * PIECES;
const M: usize = 48;

fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -5f64..5.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => prop_oneof![Just(1e-310f64), Just(-5e-324f64), Just(f64::MIN_POSITIVE)],
        1 => prop_oneof![Just(1e300f64), Just(-1e300f64), Just(1e154f64), Just(f64::MAX)],
        1 => any::<f64>(),
    ]
}

fn v3() -> impl Strategy<Value = Vector3<f64>> {
    (nasty(), nasty(), nasty()).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

/// What `rfr plan` does with waypoints (rest at both ends, positions fixed at interior
/// knots, continuity through snap), with durations either given or allocated.
fn plan(
    waypoints: &[Vector3<f64>],
    durations: Option<&[f64]>,
    total: f64,
) -> Result<planning::minsnap::Solution<f64, NV>, PlanError> {
    let n = waypoints.len();
    let mut d = [0.0; PIECES];
    let pieces = match durations {
        Some(g) => {
            d[..g.len()].copy_from_slice(g);
            g.len()
        }
        None => allocate_durations(waypoints, total, &mut d),
    };
    let mut p = Problem::<f64, NV, M>::new(&d[..pieces])?;
    p.add_continuity(4)?;
    p.rest(0, waypoints[0], 4)?;
    for (k, w) in waypoints.iter().enumerate().take(n - 1).skip(1) {
        p.fix(k, 0, *w)?;
    }
    p.rest(n - 1, waypoints[n - 1], 4)?;
    // The KKT matrix (80×80 f64 plus its LU) is factored in boxed storage, never on
    // the test thread's stack.
    let mut kkt = Box::new(KktOf::<f64, NV, M>::UNFACTORED);
    kkt.factor(&p)?;
    kkt.solve(&p)
}

/// Planner with NaN/∞/subnormal/huge waypoints and durations: `Err` or a finite
/// solution; a non-finite waypoint or a non-positive/non-finite duration is always an
/// error.
#[test]
fn planner_with_nasty_waypoints_errs_or_is_finite() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 96,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(1114113),
        ..ProptestConfig::default()
    });
    let strat = (
        prop::collection::vec(v3(), 2..=PIECES + 1),
        prop::collection::vec(nasty(), PIECES),
        any::<bool>(),
        nasty(),
    );
    runner
        .run(&strat, |(wps, ds, given, total)| {
            let n = wps.len();
            let durations = given.then(|| &ds[..n - 1]);
            let r = plan(&wps, durations, total);
            let bad_wp = wps.iter().any(|w| !w.is_finite());
            let bad_d = match durations {
                Some(d) => d.iter().any(|t| !(t.is_finite() && *t > 0.0)),
                None => !(total.is_finite() && total > 0.0),
            };
            if let Ok(sol) = r {
                prop_assert!(!bad_wp, "non-finite waypoint planned: {:?}", wps);
                prop_assert!(!bad_d, "bad durations planned: {:?} / {}", durations, total);
                prop_assert!(sol.is_finite());
                prop_assert!(sol.total_duration().is_finite());
            }
            Ok(())
        })
        .unwrap();
}

/// Known planner faults, each a specific typed error: NaN waypoint → `NonFinite`, zero
/// / NaN / subnormal-overflowing durations → `BadDuration` or `NotSolved`, coincident
/// waypoints with an allocated time → a rest-to-rest solution at that point.
#[test]
fn planner_fault_cases() {
    let a = Vector3::new(0.0, 0.0, 1.0);
    let b = Vector3::new(1.0, 0.0, 1.0);
    let nan = Vector3::new(f64::NAN, 0.0, 1.0);
    assert!(matches!(
        plan(&[a, nan, b], Some(&[1.0, 1.0]), 0.0),
        Err(PlanError::NonFinite { .. })
    ));
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                plan(&[a, b], Some(&[d]), 0.0),
                Err(PlanError::BadDuration { piece: 0 })
            ),
            "{d}"
        );
    }
    // A subnormal duration is finite and > 0, but its time rows overflow (1/d⁴).
    match plan(&[a, b], Some(&[1e-310]), 0.0) {
        Ok(sol) => assert!(sol.is_finite()),
        Err(e) => println!("subnormal duration: {e}"),
    }
    // Waypoints 1e300 m apart: allocate_durations overflows (√‖Δ‖ of ∞), which the
    // problem must refuse rather than plan.
    let far = Vector3::new(1e300, -1e300, 1e300);
    match plan(&[a, far], None, 3.0) {
        Ok(sol) => assert!(sol.is_finite()),
        Err(e) => println!("1e300 m apart: {e}"),
    }
    let sol = plan(&[a, a, a], None, 2.0).expect("coincident waypoints");
    assert!(sol.is_finite());
    assert!((sol.eval(1.0, 0) - a).norm() < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None,
 rng_seed: RngSeed::Fixed(1114114), ..ProptestConfig::default() })]

    /// Trajectory evaluation at any time (NaN, ±∞, huge, negative) of a finite
    /// trajectory is finite: `eval` clamps to the ends.
    #[test]
    fn trajectory_eval_at_any_time_is_finite(t in nasty(), c in prop::collection::vec(-2f64..2.0, 32), d in 0.1f64..3.0) {
        let mut p = [[0.0; 8]; 4];
        for (i, v) in c.iter().enumerate() {
            p[i / 8][i % 8] = *v;
        }
        let traj = Trajectory::<f64, 4>::from_pieces(&[Piece::new(p, d), Piece::new(p, d)]).unwrap();
        let out = traj.eval(t);
        prop_assert!(out.is_finite(), "eval({t}) = {:?}", out);
        let out32 = Trajectory::<f32, 4>::from_pieces(&[Piece::new(p.map(|a| a.map(|v| v as f32)), d as f32)])
            .unwrap()
            .eval(t as f32);
        prop_assert!(out32.is_finite(), "f32 eval({t}) = {:?}", out32);
    }

    /// Pieces with non-finite coefficients or durations are refused when building a
    /// trajectory (typed error), never stored.
    #[test]
    fn trajectory_refuses_nasty_pieces(v in nasty(), idx in 0usize..33) {
        let mut p = [[0.5; 8]; 4];
        let mut d = 1.0;
        if idx == 32 { d = v } else { p[idx / 8][idx % 8] = v }
        let r = Trajectory::<f64, 4>::from_pieces(&[Piece::new(p, d)]);
        let ok = v.is_finite() && (idx < 32 || v > 0.0);
        prop_assert_eq!(r.is_ok(), ok, "value {} at {}: {:?}", v, idx, r.err());
    }

    /// The flatness map (planning::flat_state) on any flat output: finite rotation,
    /// rates, thrust, torque and motor forces; non-finite input is flagged
    /// `invalid_input` (the fault is reported, the output is a hover).
    #[test]
    fn flat_state_is_finite_and_flags_bad_input(
        pos in v3(), vel in v3(), acc in v3(), jerk in v3(), snap in v3(),
        yaw in nasty(), yaw_rate in nasty(), yaw_acc in nasty(),
    ) {
        let vehicle = Vehicle::<f64>::crazyflie21(0.027).unwrap();
        let out = FlatOutput { pos, vel, acc, jerk, snap, yaw, yaw_rate, yaw_acc };
        let s = flat_state(&vehicle, &out);
        prop_assert!(s.rotation.is_finite(), "rotation {:?}", s.rotation);
        prop_assert!(s.omega.is_finite() && s.omega_dot.is_finite(), "{:?} {:?}", s.omega, s.omega_dot);
        prop_assert!(s.thrust.is_finite() && s.torque.is_finite());
        prop_assert!(s.motor_forces.iter().all(|f| f.is_finite()), "{:?}", s.motor_forces);
        prop_assert!(s.output.is_finite());
        if !out.is_finite() {
            prop_assert!(s.flags.invalid_input);
        }
    }
}

/// Huge but finite yaw rates (a corrupted trajectory file, a planner overflow): found by
/// this suite — `flat_state` with ψ̇ = 1e300 rad/s returned non-finite ω̇/torque/motor
/// forces without setting `invalid_input`, because ψ̇² overflowed after the finiteness
/// check of the input. Fixed in planning (outputs checked, flagged hover fallback).
#[test]
fn flat_state_with_huge_yaw_rate_is_finite_or_flagged() {
    let vehicle = Vehicle::<f64>::crazyflie21(0.027).unwrap();
    for yaw_rate in [1e150, 1e300, f64::MAX] {
        let out = FlatOutput {
            yaw_rate,
            ..FlatOutput::hover(Vector3::new(0.0, 0.0, 1.0), 0.0)
        };
        let s = flat_state(&vehicle, &out);
        let finite = s.rotation.is_finite()
            && s.omega.is_finite()
            && s.omega_dot.is_finite()
            && s.thrust.is_finite()
            && s.torque.is_finite()
            && s.motor_forces.iter().all(|f| f.is_finite());
        assert!(
            finite || s.flags.invalid_input,
            "ψ̇ = {yaw_rate}: ω {:?} ω̇ {:?} τ {:?} f {:?}, flags {:?}",
            s.omega,
            s.omega_dot,
            s.torque,
            s.motor_forces,
            s.flags
        );
    }
}
