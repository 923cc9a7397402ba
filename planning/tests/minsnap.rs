//! Minimum-snap QP: construction, the direct KKT solve, the embedded ADMM against
//! Python OSQP (fixture from the generator) and Clarabel, f32 convergence, typed errors.

#![allow(clippy::expect_used, clippy::unwrap_used)]

#[rustfmt::skip]
mod fixtures;
mod minsnap_common;

mod problems;
use linalg::Vector3;
use minsnap_common::{clarabel_axis, dense_a, tol};
use planning::minsnap::admm::Status;
use planning::minsnap::{PlanError, Problem, RowKind};
use problems::{qp_course, qp_slalom};

type SlalomSolver<'a, T> = qp_slalom::Solver<'a, T>;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn course_example_kkt_matches_the_exact_solve_and_meets_the_gate() {
    let p = qp_course::build::<f64>().expect("build");
    assert_eq!(p.equalities(), 22);
    assert_eq!(p.unknowns(), 24);
    let kkt = p.kkt_solver().expect("factor");
    let s = kkt.solve(&p).expect("solve");
    let scale = fixtures::qp_course::KKT_X
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for a in 0..3 {
        for i in 0..24 {
            let d = (s.coef[a][i] - fixtures::qp_course::KKT_X[a][i]).abs();
            assert!(d < tol::KKT_VS_EXACT * scale, "axis {a} coef {i}: {d}");
        }
    }
    // the gate: position and the 60° tilt acceleration at t = 1 s, from both sides
    let pos = s.eval(1.0, 0);
    let acc_l = s.eval_piece(0, 1.0, 2);
    let acc_r = s.eval_piece(1, 0.0, 2);
    assert!((pos - Vector3::new(0.0, 0.5, 0.0)).norm() < tol::EQ_RESIDUAL_F64);
    for acc in [acc_l, acc_r] {
        assert!((acc - Vector3::new(8.66025404, 0.0, -4.81)).norm() < tol::EQ_RESIDUAL_F64);
        let tilt = acc[0].atan2(acc[2] + 9.81).to_degrees();
        assert!((tilt - 60.0).abs() < 1e-3, "tilt {tilt}");
    }
    // rest at both ends, continuity through snap at t = 1, 2
    for order in 1..=4 {
        assert!(s.eval(0.0, order).norm() < tol::EQ_RESIDUAL_F64);
        assert!(s.eval(3.0, order).norm() < tol::EQ_RESIDUAL_F64);
    }
    for k in 0..2 {
        for order in 0..=4 {
            let d = s.eval_piece(k, 1.0, order) - s.eval_piece(k + 1, 0.0, order);
            assert!(
                d.norm() < tol::EQ_RESIDUAL_F64 * 100.0,
                "knot {} order {order}",
                k + 1
            );
        }
    }
    assert!((s.eval(3.0, 0) - Vector3::new(0.0, 1.0, 0.0)).norm() < tol::EQ_RESIDUAL_F64);
}

#[test]
fn course_example_kkt_f32_matches_f64() {
    let p64 = qp_course::build::<f64>().expect("build");
    let p32 = qp_course::build::<f32>().expect("build");
    let s64 = p64.kkt_solver().expect("f64").solve(&p64).expect("solve");
    let s32 = p32.kkt_solver().expect("f32").solve(&p32).expect("solve");
    for k in 0..=30 {
        let t = k as f64 * 0.1;
        let a = s64.eval(t, 0);
        let b = s32.eval(t as f32, 0);
        let d = (0..3).fold(0.0f64, |m, i| m.max((a[i] - b[i] as f64).abs()));
        assert!(d < tol::KKT_F32_POS, "t={t}: {d}");
    }
}

#[test]
fn equality_only_slalom_matches_generator_kkt_fixture() {
    let full = qp_slalom::build::<f64>().expect("build");
    let p = full.equalities_only();
    assert_eq!(p.rows().len(), qp_slalom::M - qp_slalom::MI);
    let kkt = p.kkt_solver().expect("factor");
    let s = kkt.solve(&p).expect("solve");
    let scale = fixtures::qp_slalom::KKT_X
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for a in 0..3 {
        for i in 0..qp_slalom::N {
            assert!(
                (s.coef[a][i] - fixtures::qp_slalom::KKT_X[a][i]).abs() < tol::KKT_VS_EXACT * scale
            );
        }
    }
}

#[test]
fn generated_reduction_agrees_with_the_rust_builder() {
    let p = qp_slalom::build::<f64>().expect("build");
    let a = dense_a(&p);
    let red = qp_slalom::reduction::<f64>();
    let (n, nr, nf) = (qp_slalom::N, qp_slalom::NR, qp_slalom::NF);
    // every equality row annihilates Z; X maps b onto the prescribed values
    for (r, row) in p.rows().iter().enumerate() {
        if !row.kind.is_equality() {
            continue;
        }
        for k in 0..nr {
            let v: f64 = (0..n).map(|i| a[r][i] * red.zmap[i * nr + k]).sum();
            assert!(v.abs() < 1e-8, "row {r} · Z[:, {k}] = {v}");
        }
        for j in 0..nf {
            let v: f64 = (0..n).map(|i| a[r][i] * red.xmap[i * nf + j]).sum();
            let want = if usize::from(red.fix_rows[j]) == r {
                1.0
            } else {
                0.0
            };
            assert!((v - want).abs() < 1e-8, "row {r} · X[:, {j}] = {v}");
        }
    }
    // the OSQP data, unscaled (E⁻¹ Ā D⁻¹), is the Rust builder's A_in Z
    let d = qp_slalom::data::<f64>();
    let mut ar = vec![vec![0.0; nr]; qp_slalom::MI];
    for j in 0..nr {
        for q in usize::from(d.a_colptr[j])..usize::from(d.a_colptr[j + 1]) {
            let i = usize::from(d.a_rowind[q]);
            ar[i][j] = d.scale_einv[i] * d.a_val[q] * d.scale_dinv[j];
        }
    }
    for (i, &r) in red.ineq_rows.iter().enumerate() {
        let r = usize::from(r);
        for k in 0..nr {
            let v: f64 = (0..n).map(|c| a[r][c] * red.zmap[c * nr + k]).sum();
            assert!(
                (v - ar[i][k]).abs() < 1e-9 * (1.0 + v.abs()),
                "A_in Z [{i}][{k}]"
            );
        }
    }
}

#[test]
fn admm_f64_matches_python_osqp_and_clarabel() {
    let p = qp_slalom::build::<f64>().expect("build");
    // OSQP's iteration alone (no polishing: the fixture is unpolished OSQP)
    let mut plain =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    plain.set_polishing(false);
    let s = plain.solve(&p).expect("solve");
    for a in 0..3 {
        let it = plain.axis(a).iterations();
        println!(
            "axis {a}: f64 ADMM {it} iterations (Python OSQP {})",
            fixtures::qp_slalom::OSQP_ITER[a]
        );
        for i in 0..qp_slalom::N {
            let d = (s.coef[a][i] - fixtures::qp_slalom::OSQP_X[a][i]).abs();
            assert!(d < tol::ADMM_VS_OSQP, "axis {a} coef {i}: {d}");
        }
        let (_, c_ref) = clarabel_axis(&p, a);
        let c = p.cost(&s.coef[a]);
        if c_ref > 1e-9 {
            assert!(
                rel(c, c_ref) < tol::COST_VS_CLARABEL,
                "axis {a}: {c} vs {c_ref}"
            );
        }
    }
    // with polishing (the default): the exact optimum on the active set
    let mut solver =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let s = solver.solve(&p).expect("solve");
    for a in 0..3 {
        println!(
            "axis {a}: f64 ADMM + polishing {} iterations",
            solver.axis(a).iterations()
        );
        let (_, c_ref) = clarabel_axis(&p, a);
        let c = p.cost(&s.coef[a]);
        println!("axis {a}: cost {c} clarabel {c_ref}");
        if c_ref > 1e-9 {
            assert!(
                rel(c, c_ref) < tol::COST_VS_CLARABEL,
                "axis {a}: {c} vs {c_ref}"
            );
        } else {
            assert!(c < 1e-6);
        }
    }
    // feasibility of the returned coefficients
    for row in p.rows() {
        for a in 0..3 {
            let v = row.dot(&s.coef[a]);
            let slack = if row.kind.is_equality() {
                tol::EQ_RESIDUAL_F64 * 1e3
            } else {
                tol::CORRIDOR_SLACK
            };
            assert!(
                v >= row.lower[a] - slack && v <= row.upper[a] + slack,
                "{:?} axis {a}: {v}",
                row.kind
            );
        }
    }
}

#[test]
fn admm_f32_converges_on_the_corridor_problem() {
    let p64 = qp_slalom::build::<f64>().expect("build");
    let p32 = qp_slalom::build::<f32>().expect("build");
    let mut solver =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let s = solver.solve(&p32).expect("f32 solve");
    for a in 0..3 {
        let it = solver.axis(a).iterations();
        let x: Vec<f64> = s.coef[a].iter().map(|v| *v as f64).collect();
        let c = p64.cost(&x);
        let (_, c_ref) = clarabel_axis(&p64, a);
        println!("axis {a}: f32 ADMM {it} iterations, cost {c} vs f64 optimum {c_ref}");
        assert!(it <= tol::MAX_ITER_F32, "axis {a}: {it} iterations");
        if c_ref > 1e-9 {
            assert!(rel(c, c_ref) < tol::COST_F32, "axis {a}: {c} vs {c_ref}");
        }
        for row in p64.rows().iter().filter(|r| !r.kind.is_equality()) {
            let v = row.dot(&x);
            assert!(
                v >= row.lower[a] - tol::CORRIDOR_SLACK_F32
                    && v <= row.upper[a] + tol::CORRIDOR_SLACK_F32
            );
        }
    }
}

#[test]
fn vector_update_moves_gates_without_refactorisation() {
    // New gate positions (values only): the same generated factor solves them, and
    // the optimum again equals Clarabel's.
    let mut p = qp_slalom::build::<f64>().expect("build");
    let mut solver =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let _ = solver.solve(&p).expect("first");
    let gates: Vec<usize> = p
        .rows()
        .iter()
        .enumerate()
        .filter(|(_, r)| matches!(r.kind, RowKind::Fixed { knot, order: 0 } if knot == 4))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(gates.len(), 1);
    let g = Vector3::new(2.05, -0.2, 1.02);
    p.set_bounds(gates[0], g, g).expect("update");
    let s = solver.solve(&p).expect("second (warm)");
    for a in 0..3 {
        let (_, c_ref) = clarabel_axis(&p, a);
        let c = p.cost(&s.coef[a]);
        if c_ref > 1e-9 {
            assert!(
                rel(c, c_ref) < tol::COST_VS_CLARABEL,
                "axis {a}: {c} vs {c_ref}"
            );
        }
        println!(
            "axis {a}: warm re-solve {} iterations",
            solver.axis(a).iterations()
        );
    }
    assert!((s.eval(4.8 * 0.5, 0) - g).norm() < 1e-6);
}

/// The slalom problem with the bounds of one corridor sample replaced (all axes).
fn slalom_with_box(
    piece: usize,
    sample: usize,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
) -> Problem<f64, { qp_slalom::N }, { qp_slalom::M }> {
    let mut p = qp_slalom::build::<f64>().expect("build");
    let i = p
        .rows()
        .iter()
        .position(|r| r.kind == RowKind::Corridor { piece, sample })
        .expect("row");
    p.set_bounds(i, lo, hi).expect("set");
    p
}

#[test]
fn infeasible_corridors_are_certified_primal_infeasible() {
    let mut solver =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let d = qp_slalom::data::<f64>();
    let limit = d.settings.max_iter + d.detect.expect("detection factor").max_iter;
    // (axis, box): y ∈ [3, 4] m on piece 1 within 0.2 s of the gate at y = 0.25 m under
    // |v_y| ≤ 2 m/s; z ∈ [2, 3] m on piece 5 (the lane is z ∈ [0.95, 1.05] m on the
    // neighbouring samples, |v_z| ≤ 0.5 m/s); x ∈ [−5, −4] m on piece 6.
    let cases = [
        (
            1,
            1,
            2,
            Vector3::new(0.3, 3.0, 0.95),
            Vector3::new(1.0, 4.0, 1.05),
        ),
        (
            2,
            5,
            0,
            Vector3::new(2.4, -0.3, 2.0),
            Vector3::new(3.1, 0.3, 3.0),
        ),
        (
            0,
            6,
            1,
            Vector3::new(-5.0, -0.3, 0.95),
            Vector3::new(-4.0, 0.3, 1.05),
        ),
    ];
    for (axis, piece, sample, lo, hi) in cases {
        let p = slalom_with_box(piece, sample, lo, hi);
        // Clarabel agrees that the axis is infeasible
        assert!(
            minsnap_common::clarabel_infeasible(&p, axis),
            "case piece {piece}: Clarabel finds axis {axis} feasible"
        );
        solver.cold_start();
        match solver.solve(&p) {
            Err(PlanError::Solver {
                axis: a,
                status: Status::PrimalInfeasible,
            }) => {
                // axes before the infeasible one may solve; the first failing one is it
                assert_eq!(a, axis, "piece {piece}");
            }
            other => {
                panic!("piece {piece}: expected PrimalInfeasible on axis {axis}, got {other:?}")
            }
        }
        let it = solver.axis(axis).iterations();
        println!("infeasible box on piece {piece}, axis {axis}: PrimalInfeasible after {it} iterations (limit {limit})");
        assert!(it <= limit);
        assert!(solver.axis(axis).solution().is_none());
        assert!(solver.axis(axis).dual().is_none());
    }
    // the same certificate in f32
    let mut s32 =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let p64 = slalom_with_box(1, 2, cases[0].3, cases[0].4);
    let mut p32 = qp_slalom::build::<f32>().expect("build");
    for (i, r) in p64.rows().iter().enumerate() {
        if !r.kind.is_equality() {
            let c = |v: Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
            p32.set_bounds(i, c(r.lower), c(r.upper)).expect("set");
        }
    }
    match s32.solve(&p32) {
        Err(PlanError::Solver {
            axis: 1,
            status: Status::PrimalInfeasible,
        }) => {}
        other => panic!("f32: expected PrimalInfeasible on y, got {other:?}"),
    }
    println!(
        "f32: PrimalInfeasible after {} iterations",
        s32.axis(1).iterations()
    );
    // a feasible problem afterwards solves again (the failed solve left a cold start)
    assert!(solver
        .solve(&qp_slalom::build::<f64>().expect("build"))
        .is_ok());
}

#[test]
fn every_out_of_reach_corridor_sample_is_certified_in_f64_and_f32() {
    // The generator's family of infeasible variants (it chose the detection ρ on them):
    // per piece and axis, the middle corridor sample moved 2–3 m beyond its upper bound.
    let mut s64 =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let mut s32 =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let d = qp_slalom::data::<f64>();
    let limit = d.settings.max_iter + d.detect.expect("detection factor").max_iter;
    let mut worst = (0u32, 0u32);
    for axis in 0..3 {
        for piece in 0..qp_slalom::PIECES {
            let base = qp_slalom::build::<f64>().expect("build");
            let i = base
                .rows()
                .iter()
                .position(|r| r.kind == RowKind::Corridor { piece, sample: 1 })
                .expect("row");
            let r = base.rows()[i];
            let (mut lo, mut hi) = (r.lower, r.upper);
            lo[axis] = r.upper[axis] + 2.0;
            hi[axis] = r.upper[axis] + 3.0;
            let p = slalom_with_box(piece, 1, lo, hi);
            assert!(
                minsnap_common::clarabel_infeasible(&p, axis),
                "{axis}/{piece}"
            );
            let mut p32 = qp_slalom::build::<f32>().expect("build");
            let c = |v: Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
            p32.set_bounds(i, c(lo), c(hi)).expect("set");
            for (name, res, it) in [
                (
                    "f64",
                    s64.solve(&p).map(|_| ()),
                    s64.axis(axis).iterations(),
                ),
                (
                    "f32",
                    s32.solve(&p32).map(|_| ()),
                    s32.axis(axis).iterations(),
                ),
            ] {
                assert_eq!(
                    res,
                    Err(PlanError::Solver {
                        axis,
                        status: Status::PrimalInfeasible
                    }),
                    "{name} axis {axis} piece {piece}"
                );
                assert!(it <= limit);
                if name == "f64" {
                    worst.0 = worst.0.max(it);
                } else {
                    worst.1 = worst.1.max(it);
                }
            }
        }
    }
    println!(
        "24 infeasible variants: worst iterations f64 {} f32 {} (limit {limit})",
        worst.0, worst.1
    );
}

#[test]
fn non_finite_inputs_are_reported() {
    let mut solver =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    // NaN waypoint: refused by the builder …
    let mut q = qp_slalom::build::<f64>().expect("build");
    let gate = q
        .rows()
        .iter()
        .position(|r| matches!(r.kind, RowKind::Fixed { knot: 2, order: 0 }))
        .expect("gate");
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        q.set_bounds(gate, nan, nan),
        Err(PlanError::NonFinite { .. })
    ));
    // … and by the ADMM's own bound update
    let mut admm = planning::minsnap::AdmmOf::<f64, { qp_slalom::NR }, { qp_slalom::MI }>::new(
        qp_slalom::data(),
    )
    .expect("data");
    let mut l = [0.0; qp_slalom::MI];
    let u = [1.0; qp_slalom::MI];
    l[3] = f64::NAN;
    assert_eq!(admm.update_bounds(&l, &u), Status::NonFiniteInput);
    assert_eq!(admm.solve(), Status::NonFiniteInput);
    assert!(admm.solution().is_none());
    // and the solver still works afterwards on good data
    let _ = q.rows();
    let ok = solver.solve(&qp_slalom::build::<f64>().expect("build"));
    assert!(ok.is_ok());
}

fn three_piece() -> Problem<f64, 24, 40> {
    Problem::new(&[1.0, 1.0, 1.0]).expect("durations")
}

#[test]
fn constraint_set_errors_name_their_cause() {
    // over-constrained: rest to order 6 at both ends + continuity 6 = 14 + 14 > 24
    let mut p = three_piece();
    p.add_continuity(6).expect("cont");
    p.rest(0, Vector3::zeros(), 6).expect("start");
    p.rest(3, Vector3::new(1.0, 0.0, 0.0), 6).expect("end");
    let e = p.kkt_solver().err();
    assert_eq!(
        e,
        Some(PlanError::OverConstrained {
            equalities: 28,
            unknowns: 24
        })
    );

    // inconsistent: two different positions at knot 1
    let mut p = three_piece();
    p.add_continuity(4).expect("cont");
    p.rest(0, Vector3::zeros(), 4).expect("start");
    p.rest(3, Vector3::zeros(), 4).expect("end");
    p.fix(1, 0, Vector3::new(0.0, 0.5, 0.0)).expect("wp");
    p.fix(1, 0, Vector3::new(0.0, 0.6, 0.0)).expect("wp2");
    assert_eq!(
        p.kkt_solver().err(),
        Some(PlanError::Inconsistent {
            row: RowKind::Fixed { knot: 1, order: 0 },
            axis: 1
        })
    );

    // redundant: the same waypoint twice
    let mut p = three_piece();
    p.add_continuity(4).expect("cont");
    p.rest(0, Vector3::zeros(), 4).expect("start");
    p.rest(3, Vector3::zeros(), 4).expect("end");
    p.fix(1, 0, Vector3::new(0.0, 0.5, 0.0)).expect("wp");
    p.fix(1, 0, Vector3::new(0.0, 0.5, 0.0)).expect("wp2");
    assert_eq!(
        p.kkt_solver().err(),
        Some(PlanError::Redundant {
            row: RowKind::Fixed { knot: 1, order: 0 }
        })
    );

    // underdetermined: no continuity — pieces 1 and 2 are free cubics
    let mut p = three_piece();
    p.rest(0, Vector3::zeros(), 4).expect("start");
    assert_eq!(p.kkt_solver().err(), Some(PlanError::Underdetermined));

    // builder-level errors
    let mut p = three_piece();
    assert_eq!(
        p.add_continuity(7),
        Err(PlanError::OrderTooHigh { order: 7 })
    );
    assert!(matches!(
        p.fix(4, 0, Vector3::zeros()),
        Err(PlanError::OutOfRange { .. })
    ));
    assert!(matches!(
        p.corridor(0, 2, Vector3::new(1.0, 0.0, 0.0), Vector3::zeros()),
        Err(PlanError::EmptyBox { .. })
    ));
    assert!(matches!(
        Problem::<f64, 24, 4>::new(&[1.0, -1.0]),
        Err(PlanError::BadDuration { piece: 1 })
    ));
    assert!(matches!(
        Problem::<f64, 16, 4>::new(&[1.0, 1.0, 1.0]),
        Err(PlanError::PieceCount {
            pieces: 3,
            capacity: 2
        })
    ));
    // inequality rows are refused by the direct solver
    let mut p = three_piece();
    p.corridor(0, 2, Vector3::zeros(), Vector3::new(1.0, 1.0, 1.0))
        .expect("box");
    assert_eq!(p.kkt_solver().err(), Some(PlanError::HasInequalities));
}

#[test]
fn solution_converts_to_poly4d_pieces() {
    let p = qp_course::build::<f64>().expect("build");
    let s = p.kkt_solver().expect("factor").solve(&p).expect("solve");
    let traj: planning::CfTrajectory<f64> = s.to_trajectory().expect("fits");
    for k in 0..=300 {
        let t = k as f64 * 0.01;
        let a = traj.eval(t);
        for (order, want) in [(0, a.pos), (1, a.vel), (2, a.acc), (3, a.jerk), (4, a.snap)] {
            let d = (s.eval(t, order) - want).norm();
            assert!(
                d < tol::EQ_RESIDUAL_F64 * 10f64.powi(order as i32 + 1),
                "t={t} order {order}: {d}"
            );
        }
    }
}

/// f32 convergence is not a property of one instance: eight re-plans with the gates moved
/// (±4 cm) and the lane narrowed by up to 4 cm, each solved warm in f32 from the previous
/// solution as on board, each within the iteration budget and the cost tolerance.
#[test]
fn admm_f32_converges_on_perturbed_corridor_problems() {
    let mut p64 = qp_slalom::build::<f64>().expect("build");
    let mut p32 = qp_slalom::build::<f32>().expect("build");
    let mut solver =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let mut cold =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let mut s64 =
        SlalomSolver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let mut rng = testkit::XorShift::new(0x1234_5678);
    let mut rnd = move || rng.symmetric();
    let base: Vec<_> = p64.rows().to_vec();
    let mut worst_iter = 0;
    for case in 0..8 {
        let narrow = 0.02 * (1.0 + rnd());
        for (i, r) in base.iter().enumerate() {
            let (lo, hi) = match r.kind {
                RowKind::Fixed { order: 0, knot } if knot != 0 && knot != 8 => {
                    let g = r.lower + Vector3::new(0.04 * rnd(), 0.04 * rnd(), 0.04 * rnd());
                    (g, g)
                }
                RowKind::Corridor { .. } => (
                    r.lower + Vector3::new(0.0, narrow, 0.0),
                    r.upper - Vector3::new(0.0, narrow, 0.0),
                ),
                _ => continue,
            };
            p64.set_bounds(i, lo, hi).expect("f64 bounds");
            let f = |v: Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
            p32.set_bounds(i, f(lo), f(hi)).expect("f32 bounds");
        }
        // f64 reference iterations (cold start)
        s64.cold_start();
        let _ = s64.solve(&p64).expect("f64 solve");
        // f32 warm (the re-plan case: previous solution) and cold (from ξ = 0)
        let warm = solver.solve(&p32).expect("f32 warm solve");
        let it_warm: Vec<u32> = (0..3).map(|a| solver.axis(a).iterations()).collect();
        cold.cold_start();
        let cs = cold.solve(&p32).expect("f32 cold solve");
        for a in 0..2 {
            let (_, c_ref) = clarabel_axis(&p64, a);
            let it_cold = cold.axis(a).iterations();
            let it64 = s64.axis(a).iterations();
            for (name, s, it) in [("warm", &warm, it_warm[a]), ("cold", &cs, it_cold)] {
                worst_iter = worst_iter.max(it);
                let x: Vec<f64> = s.coef[a].iter().map(|v| *v as f64).collect();
                let c = p64.cost(&x);
                println!(
                    "case {case} axis {a}: f32 {name} {it} iterations (f64 cold {it64}), cost {c:.3} vs {c_ref:.3}"
                );
                assert!(
                    it <= tol::MAX_ITER_F32,
                    "case {case} axis {a} {name}: {it} iterations"
                );
                assert!(
                    rel(c, c_ref) < tol::COST_F32,
                    "case {case} axis {a} {name}: {c} vs {c_ref}"
                );
            }
        }
    }
    println!("worst f32 iterations over the perturbed cases: {worst_iter}");
}

#[test]
fn polishing_keeps_the_f32_answer_of_the_iteration() {
    // The f32 cold solve with and without polishing: the same optimum (cost within the f32
    // cost requirement of each other and of Clarabel's), both within the f32 corridor slack.
    let p64 = qp_slalom::build::<f64>().expect("build");
    let p32 = qp_slalom::build::<f32>().expect("build");
    let mut polished =
        SlalomSolver::<f32>::new(qp_slalom::reduction(), qp_slalom::data()).expect("data");
    let mut plain = polished.clone();
    plain.set_polishing(false);
    let sp = polished.solve(&p32).expect("polished");
    let sq = plain.solve(&p32).expect("plain");
    for a in 0..3 {
        let (_, c_ref) = clarabel_axis(&p64, a);
        let mut out = [(0.0, 0.0); 2];
        for (o, s) in out.iter_mut().zip([&sp, &sq]) {
            let x: Vec<f64> = s.coef[a].iter().map(|v| *v as f64).collect();
            let viol = p64
                .rows()
                .iter()
                .filter(|r| !r.kind.is_equality())
                .map(|r| {
                    let v = r.dot(&x);
                    (r.lower[a] - v).max(v - r.upper[a]).max(0.0)
                })
                .fold(0.0, f64::max);
            *o = (p64.cost(&x), viol);
        }
        let [(cp, vp), (cq, vq)] = out;
        println!(
            "axis {a}: polished {} iterations cost {cp} (rel. to Clarabel {:.2e}) violation {vp:.2e}; \
             plain {} iterations cost {cq} ({:.2e}) violation {vq:.2e}; polished vs plain {:.2e}",
            polished.axis(a).iterations(),
            rel(cp, c_ref),
            plain.axis(a).iterations(),
            rel(cq, c_ref),
            rel(cp, cq)
        );
        assert!(vp <= tol::CORRIDOR_SLACK_F32 && vq <= tol::CORRIDOR_SLACK_F32);
        if c_ref > 1e-9 {
            assert!(rel(cp, cq) < tol::COST_F32, "axis {a}: {cp} vs {cq}");
            assert!(rel(cp, c_ref) < tol::COST_F32, "axis {a}: {cp} vs {c_ref}");
        }
    }
}
