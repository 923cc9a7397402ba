//! The run-time planner (`rfr plan` on corridors, bounds and gates) against an
//! independent interior-point solve (Clarabel at 1e-12) of the same QP.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mission::plan::{plan_mission, read_file};
use planning::minsnap::host::HostProblem;
use std::path::{Path, PathBuf};

#[path = "../src/tolerances.rs"]
#[allow(dead_code)]
mod tolerances;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name)
}

/// Clarabel on the full coupled QP: equalities as a zero cone, each finite bound of an
/// inequality as a row of a non-negative cone. Returns (status, x).
fn clarabel(p: &HostProblem) -> (SolverStatus, Vec<f64>) {
    let n = p.unknowns();
    let pd = p.dense_p();
    let mut eq = vec![];
    let mut eq_b = vec![];
    let mut ineq = vec![];
    let mut ineq_b = vec![];
    for r in p.rows() {
        let mut row = vec![0.0; n];
        for &(j, c) in &r.coef {
            row[j] += c;
        }
        if r.is_equality() {
            eq.push(row);
            eq_b.push(r.lower);
        } else {
            if r.upper.is_finite() && r.upper < 1e19 {
                ineq.push(row.clone());
                ineq_b.push(r.upper);
            }
            if r.lower.is_finite() && r.lower > -1e19 {
                ineq.push(row.iter().map(|v| -v).collect());
                ineq_b.push(-r.lower);
            }
        }
    }
    let n_eq = eq.len();
    let n_in = ineq.len();
    eq.extend(ineq);
    eq_b.extend(ineq_b);
    let pu: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j < i { 0.0 } else { pd[i * n + j] })
                .collect()
        })
        .collect();
    let pm = CscMatrix::from(pu.iter().map(|r| r.iter()));
    let am = CscMatrix::from(eq.iter().map(|r| r.iter()));
    let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
    if n_in > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(n_in));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(&pm, &vec![0.0; n], &am, &eq_b, &cones, settings).unwrap();
    s.solve();
    (s.solution.status, s.solution.x.clone())
}

fn check_against_clarabel(file: &str) {
    let f = read_file(&example(file)).unwrap();
    let planned = plan_mission(&f).unwrap();
    let (status, x) = clarabel(&planned.problem);
    assert!(
        // AlmostSolved: Clarabel's reduced-accuracy stop at its 1e-12 tolerances (the
        // planning crate's Clarabel references accept it too).
        matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved),
        "{file}: clarabel {status:?}"
    );
    let reference = planned.problem.cost(&x);
    let rel = (planned.solution.cost - reference).abs() / reference;
    eprintln!(
        "{file}: cost {:.9e} vs Clarabel {reference:.9e} (rel {rel:.1e}), {} iterations, violation {:.1e}",
        planned.solution.cost, planned.solution.iterations, planned.solution.max_violation
    );
    assert!(
        rel < tolerances::plan::COST_VS_CLARABEL,
        "{file}: rel {rel:e}"
    );
    assert!(planned.solution.max_violation < tolerances::plan::VIOLATION);
}

#[test]
fn corridor_matches_clarabel() {
    check_against_clarabel("corridor.toml");
}

/// The corridor with |v| ≤ 1.5 m/s is infeasible (Clarabel certifies it): the host
/// solver says so and names the velocity bound among the groups, writes nothing.
#[test]
fn tight_corridor_is_reported_infeasible() {
    let text = std::fs::read_to_string(example("corridor.toml"))
        .unwrap()
        .replace(
            "velocity_max = [2.0, 2.0, 2.0]",
            "velocity_max = [1.5, 1.5, 1.5]",
        );
    let f: mission::plan::PlanFile = toml::from_str(&text).unwrap();
    let d: Vec<f64> = f
        .waypoint
        .iter()
        .skip(1)
        .map(|w| w.duration.unwrap())
        .collect();
    let p = mission::plan::build_problem(&f, &d).unwrap();
    assert!(matches!(clarabel(&p).0, SolverStatus::PrimalInfeasible));
    let e = plan_mission(&f).unwrap_err().to_string();
    assert!(e.starts_with("infeasible:"), "{e}");
    assert!(e.contains("velocity bound of segment"), "{e}");
}

/// The course with its gate as a thrust direction (60° kept, magnitude free) against
/// Clarabel, and the tilt at the gate is 60°.
#[test]
fn course_gate_matches_clarabel_and_keeps_the_tilt() {
    check_against_clarabel("course_gate.toml");
    let f = read_file(&example("course_gate.toml")).unwrap();
    let t = plan_mission(&f).unwrap().trajectory;
    let s = t.eval(1.0);
    let thrust = s.acc + linalg::Vector3::new(0.0, 0.0, mission::plan::gravity());
    let tilt = (thrust.z() / thrust.norm()).acos().to_degrees();
    assert!((tilt - 60.0).abs() < 1e-6, "tilt {tilt}");
    assert!(thrust.y().abs() < 1e-6 * thrust.norm(), "{thrust:?}");
}
