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
    assert!(
        (tilt - 60.0).abs() < tolerances::plan::GATE_TILT,
        "tilt {tilt}"
    );
    assert!(
        thrust.y().abs() < tolerances::plan::GATE_TILT * thrust.norm(),
        "{thrust:?}"
    );
}

/// A `[f64; 3]` field of a TOML table.
fn vec3(t: &toml::Value, key: &str) -> Option<[f64; 3]> {
    let a = t.get(key)?.as_array()?;
    let x = |i: usize| {
        let v = &a[i];
        v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
    };
    Some([x(0)?, x(1)?, x(2)?])
}

/// The solved trajectory against the mission file itself, read as plain TOML (not through
/// the code under test): each waypoint's position at its knot, each segment's box and
/// |v|, |a| and (polytope) thrust bounds at the sample times the file states (bounds are posed there
/// only), and, sampled every 1 ms, how far the trajectory leaves a box or bound between
/// those samples (printed: the format allows it). Returns the checks made.
fn check_against_file(file: &str) -> usize {
    let text = std::fs::read_to_string(example(file)).unwrap();
    let toml: toml::Value = toml::from_str(&text).unwrap();
    let traj = plan_mission(&read_file(&example(file)).unwrap())
        .unwrap()
        .trajectory;
    let g = mission::plan::gravity();
    let tol = tolerances::plan::FILE_CONSTRAINT;
    let wps = toml["waypoint"].as_array().unwrap();
    let file_samples = toml.get("samples").and_then(|v| v.as_integer());
    let (mut checks, mut t0, mut between) = (0, 0.0, 0.0f64);
    for (k, w) in wps.iter().enumerate() {
        let dur = if k == 0 {
            0.0
        } else {
            w["duration"].as_float().unwrap()
        };
        let t1 = t0 + dur;
        if let Some(p) = vec3(w, "position") {
            let s = traj.eval(t1);
            for a in 0..3 {
                assert!(
                    (s.pos[a] - p[a]).abs() <= tol,
                    "{file} waypoint {k}: {:?}",
                    s.pos
                );
            }
            checks += 1;
        }
        if k > 0 {
            let bx = w.get("box");
            let vmax = vec3(w, "velocity_max").or_else(|| vec3(&toml, "velocity_max"));
            let amax = vec3(w, "acceleration_max").or_else(|| vec3(&toml, "acceleration_max"));
            let tmax = toml.get("thrust_max").and_then(|v| v.as_float());
            let n = w
                .get("samples")
                .and_then(|v| v.as_integer())
                .or(file_samples)
                .unwrap_or(8) as usize;
            let taus: Vec<f64> = match w.get("tau").and_then(|v| v.as_array()) {
                Some(t) => t.iter().map(|v| v.as_float().unwrap()).collect(),
                None => (1..=n).map(|s| s as f64 / (n + 1) as f64).collect(),
            };
            // Largest excursion beyond this segment's limits at time t (≤ 0 inside).
            let excess = |t: f64| {
                let s = traj.eval(t);
                let mut e = f64::NEG_INFINITY;
                for a in 0..3 {
                    if let Some(b) = bx {
                        let (lo, hi) = (vec3(b, "lower").unwrap(), vec3(b, "upper").unwrap());
                        e = e.max(lo[a] - s.pos[a]).max(s.pos[a] - hi[a]);
                    }
                    if let Some(v) = vmax {
                        e = e.max(s.vel[a].abs() - v[a]);
                    }
                    if let Some(m) = amax {
                        e = e.max(s.acc[a].abs() - m[a]);
                    }
                }
                if let Some(m) = tmax {
                    // As posed: d·(a + g e₃) ≤ tmax for the unit vectors d of
                    // {−1, 0, 1}³ ∖ {0} (a polytope around the ball ‖a + g e₃‖ ≤ tmax).
                    let f = [s.acc[0], s.acc[1], s.acc[2] + g];
                    for d in 0..27 {
                        let d = [d % 3, d / 3 % 3, d / 9].map(|c| c as f64 - 1.0);
                        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        if n > 0.0 {
                            e = e.max((d[0] * f[0] + d[1] * f[1] + d[2] * f[2]) / n - m);
                        }
                    }
                }
                e
            };
            if bx.is_some() || vmax.is_some() || amax.is_some() || tmax.is_some() {
                for tau in &taus {
                    let e = excess(t0 + tau * dur);
                    assert!(e <= tol, "{file} segment {k} at τ = {tau}: {e:e} over");
                    checks += 1;
                }
                let steps = (dur / 1e-3).round() as usize;
                for i in 0..=steps {
                    between = between.max(excess(t0 + (i as f64 * 1e-3).min(dur)));
                }
            }
        }
        t0 = t1;
    }
    assert!((traj.duration() - t0).abs() <= tol, "{file}: duration");
    eprintln!("{file}: {checks} checks; between samples (1 ms) a limit is exceeded by up to {between:.3e}");
    checks
}

#[test]
fn corridor_meets_its_file() {
    assert!(check_against_file("corridor.toml") > 40);
}

#[test]
fn course_gate_meets_its_file() {
    assert!(check_against_file("course_gate.toml") > 40);
}
