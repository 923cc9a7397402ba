//! Time allocation: the √distance heuristic and the outer-iteration refinement.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod minsnap_common;

use linalg::Vector3;
use minsnap_common::tol;
use planning::minsnap::{allocate_durations, refine_durations, PlanError, Problem, RefineError};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

#[test]
fn allocation_is_proportional_to_the_square_root_of_distance() {
    // distances 1, 4, 0.25 m → √d = 1, 2, 0.5 → shares 2/7, 4/7, 1/7 of 7 s
    let w = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(1.0, 4.0, 0.0),
        v(1.0, 4.0, 0.25),
    ];
    let mut d = [0.0; 3];
    assert_eq!(allocate_durations(&w, 7.0, &mut d), 3);
    for (got, want) in d.iter().zip([2.0, 4.0, 1.0]) {
        assert!((got - want).abs() < tol::ALLOC, "{d:?}");
    }
    // f32 gives the same split
    let w32 = w.map(|p| Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32));
    let mut d32 = [0.0f32; 3];
    allocate_durations(&w32, 7.0, &mut d32);
    for (a, b) in d32.iter().zip(d) {
        assert!((*a as f64 - b).abs() < 1e-5);
    }
}

#[test]
fn allocation_floors_coincident_waypoints_and_keeps_the_total() {
    // a repeated waypoint gets 10 % of the mean √d before normalisation
    let w = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(2.0, 0.0, 0.0),
    ];
    let mut d = [0.0; 3];
    assert_eq!(allocate_durations(&w, 3.0, &mut d), 3);
    let sum: f64 = d.iter().sum();
    assert!((sum - 3.0).abs() < tol::ALLOC);
    // √d = 1, 0, 1, mean 2/3, floor 1/15: shares 15/31, 1/31, 15/31
    assert!((d[1] - 3.0 / 31.0).abs() < tol::ALLOC, "{d:?}");
    assert!((d[0] - d[2]).abs() < tol::ALLOC);
    // all waypoints equal: equal pieces, never zero or NaN
    let same = [v(1.0, 2.0, 3.0); 4];
    allocate_durations(&same, 3.0, &mut d);
    for x in d {
        assert!((x - 1.0).abs() < tol::ALLOC, "{d:?}");
    }
}

#[test]
fn allocation_edge_cases() {
    let mut d = [0.0; 4];
    // fewer than two waypoints: no pieces
    assert_eq!(allocate_durations(&[v(0.0, 0.0, 0.0)], 1.0, &mut d), 0);
    assert_eq!(allocate_durations::<f64>(&[], 1.0, &mut d), 0);
    // output shorter than the segments: only as many pieces as fit (the return value
    // says how many), the total still holds over those
    let w = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(2.0, 0.0, 0.0),
        v(3.0, 0.0, 0.0),
    ];
    let mut short = [0.0; 2];
    assert_eq!(allocate_durations(&w, 2.0, &mut short), 2);
    assert!((short[0] - 1.0).abs() < tol::ALLOC && (short[1] - 1.0).abs() < tol::ALLOC);
    // bad input propagates to a typed error of the problem builder, never a plan
    let nan = [v(0.0, 0.0, 0.0), v(f64::NAN, 0.0, 0.0), v(1.0, 0.0, 0.0)];
    let mut d2 = [0.0; 2];
    allocate_durations(&nan, 2.0, &mut d2);
    assert!(matches!(
        Problem::<f64, 16, 20>::new(&d2),
        Err(PlanError::BadDuration { .. })
    ));
    allocate_durations(&w[..3], -1.0, &mut d2);
    assert!(matches!(
        Problem::<f64, 16, 20>::new(&d2),
        Err(PlanError::BadDuration { .. })
    ));
}

/// Rest-to-rest through `w` with the given durations: total ∫‖snap‖² over x, y, z.
fn planned_cost(w: &[Vector3<f64>; 4], d: &[f64]) -> Option<f64> {
    let mut p = Problem::<f64, 24, 40>::new(d).ok()?;
    p.add_continuity(4).ok()?;
    p.rest(0, w[0], 4).ok()?;
    p.rest(3, w[3], 4).ok()?;
    p.fix(1, 0, w[1]).ok()?;
    p.fix(2, 0, w[2]).ok()?;
    let s = p.kkt_solver().ok()?.solve(&p).ok()?;
    Some((0..3).map(|a| p.cost(&s.coef[a])).sum())
}

#[test]
fn refinement_reaches_the_grid_optimum_with_the_total_fixed() {
    // uneven segments: 0.3 m, 2 m, 0.6 m
    let w = [
        v(0.0, 0.0, 1.0),
        v(0.3, 0.0, 1.0),
        v(0.3, 2.0, 1.0),
        v(0.9, 2.0, 1.0),
    ];
    let total = 4.0;
    let mut d = [0.0; 3];
    allocate_durations(&w, total, &mut d);
    let start = planned_cost(&w, &d).unwrap();
    let r = refine_durations::<f64, 8>(&mut d, 50, 0.1, |d| planned_cost(&w, d)).unwrap();
    println!(
        "heuristic {start:.3} → refined {:.3} in {} steps ({} solves), durations {d:?}",
        r.cost, r.steps, r.evaluations
    );
    assert_eq!(r.initial_cost, start);
    assert!((d.iter().sum::<f64>() - total).abs() < 1e-12);
    assert!(r.cost <= start);
    assert!((planned_cost(&w, &d).unwrap() - r.cost).abs() <= 1e-9 * r.cost);
    // global: a 100 ms grid over the 2-D simplex (≈ 700 solves); the refined cost is
    // no worse than its best point
    let mut best = f64::INFINITY;
    let n = 40;
    for i in 1..n {
        for j in 1..(n - i) {
            let (a, b) = (total * i as f64 / n as f64, total * j as f64 / n as f64);
            if let Some(c) = planned_cost(&w, &[a, b, total - a - b]) {
                best = best.min(c);
            }
        }
    }
    println!("100 ms grid optimum {best:.3}");
    assert!(
        r.cost <= best * (1.0 + tol::REFINE_VS_GRID),
        "{} vs {best}",
        r.cost
    );
    // local: no point of a 5 ms grid within ±20 ms of the refined durations is better
    // by more than REFINE_VS_GRID
    let mut local = f64::INFINITY;
    for i in -4..=4 {
        for j in -4..=4 {
            let (da, db) = (0.005 * i as f64, 0.005 * j as f64);
            let t = [d[0] + da, d[1] + db, d[2] - da - db];
            if let Some(c) = planned_cost(&w, &t) {
                local = local.min(c);
            }
        }
    }
    println!("local 5 ms grid optimum {local:.3}");
    assert!(
        r.cost <= local * (1.0 + tol::REFINE_VS_GRID),
        "{} vs {local}",
        r.cost
    );
    // and the heuristic was measurably worse (the refinement did something)
    assert!(start > local * 1.05, "heuristic {start} vs {local}");
}

#[test]
fn refinement_rejects_bad_input() {
    let mut d = [1.0, 0.0, 1.0];
    assert_eq!(
        refine_durations::<f64, 8>(&mut d, 5, 0.1, |_| Some(1.0)),
        Err(RefineError::BadInput)
    );
    let mut d = [1.0; 3];
    assert_eq!(
        refine_durations::<f64, 2>(&mut d, 5, 0.1, |_| Some(1.0)),
        Err(RefineError::PieceCount)
    );
    assert_eq!(
        refine_durations::<f64, 8>(&mut d, 5, 0.1, |_| None),
        Err(RefineError::StartInfeasible)
    );
    assert_eq!(
        refine_durations::<f64, 8>(&mut d, 5, 0.1, |_| Some(f64::NAN)),
        Err(RefineError::StartInfeasible)
    );
    // a cost that fails away from the start: the durations stay where they were
    let start = d;
    let r = refine_durations::<f64, 8>(&mut d, 5, 0.1, |x| (x == start).then_some(1.0)).unwrap();
    assert_eq!(d, start);
    assert_eq!(r.steps, 0);
}
