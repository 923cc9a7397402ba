//! `qp`: the minimum-snap planner's solvers on the same problems.
//!
//! * slalom (corridor problem, 8 pieces, 64 coefficients × 3 axes, 51 equalities,
//!   48 inequality rows per axis): the generated embedded ADMM (equalities eliminated,
//!   OSQP data) from a cold start, f32 and f64, vs Clarabel 0.11 on the full QP
//!   (setup + solve: it has no pre-factored re-solve);
//! * course example (equality-only, 3 pieces): the pre-factored KKT re-solve for new gate
//!   values (f32, f64), and the factorisation itself.
//!
//! * OSQP 0.6 (C, through the `osqp` crate) on the same reduced QP (13 variables, 48 rows,
//!   unscaled from the generated data) with the generated settings (ρ = 10⁻³ fixed,
//!   σ, α, tolerances, 10 scaling passes, no polishing, cold start), set up once; one
//!   sample = new bounds + solve for the three axes, like the generated solver's sample
//!   (which also computes the bounds G·b and recovers x = X·b + Z·ξ). And OSQP with its
//!   default settings (adaptive ρ, polishing) on the full QP (64 variables, 99 rows).
//!
//! Every input goes through `black_box`.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use criterion::{criterion_group, criterion_main, Criterion};
use linalg::Vector3;
use planning::minsnap::admm::GenScalar;
use planning::minsnap::basis::NCOEF;
use planning::minsnap::Problem;
use qp_problems::{qp_course, qp_slalom};
use std::hint::black_box;

type Slalom<'a, T> = qp_slalom::Solver<'a, T>;

/// Clarabel data of one axis of the full QP: (P upper, A, b, cones).
fn clarabel_data<const NV: usize, const M: usize>(
    p: &Problem<f64, NV, M>,
    axis: usize,
) -> (
    CscMatrix<f64>,
    CscMatrix<f64>,
    Vec<f64>,
    Vec<SupportedConeT<f64>>,
) {
    let n = p.unknowns();
    let mut pu = vec![vec![0.0; n]; n];
    for k in 0..p.pieces() {
        let h = p.hessian_block(k);
        for i in 0..NCOEF {
            for j in i..NCOEF {
                pu[k * NCOEF + i][k * NCOEF + j] = 2.0 * h[i][j];
            }
        }
    }
    let dense = |r: &planning::minsnap::Row<f64>| {
        let mut row = vec![0.0; n];
        for i in 0..NCOEF {
            row[r.piece * NCOEF + i] += r.coef[i];
        }
        if let Some((p2, c)) = r.second {
            for i in 0..NCOEF {
                row[p2 * NCOEF + i] += c[i];
            }
        }
        row
    };
    let (mut eq, mut ineq, mut beq, mut bin) = (vec![], vec![], vec![], vec![]);
    for r in p.rows() {
        let d = dense(r);
        if r.kind.is_equality() {
            eq.push(d);
            beq.push(r.lower[axis]);
        } else {
            bin.push(r.upper[axis]);
            ineq.push(d.clone());
            bin.push(-r.lower[axis]);
            ineq.push(d.iter().map(|v| -v).collect());
        }
    }
    let cones = vec![
        SupportedConeT::ZeroConeT(eq.len()),
        SupportedConeT::NonnegativeConeT(ineq.len()),
    ];
    eq.extend(ineq);
    beq.extend(bin);
    (
        CscMatrix::from(pu.iter().map(|r| r.iter())),
        CscMatrix::from(eq.iter().map(|r| r.iter())),
        beq,
        cones,
    )
}

fn admm<T: GenScalar>(c: &mut Criterion, name: &str) {
    let p = qp_slalom::build::<T>().unwrap();
    let mut s = Slalom::<T>::new(qp_slalom::reduction(), qp_slalom::data()).unwrap();
    c.bench_function(&format!("qp/slalom/admm_{name}_cold"), |b| {
        b.iter(|| {
            s.cold_start();
            black_box(s.solve(black_box(&p)).unwrap())
        })
    });
    c.bench_function(&format!("qp/slalom/admm_{name}_warm"), |b| {
        b.iter(|| black_box(s.solve(black_box(&p)).unwrap()))
    });
}

/// Dense upper triangle → OSQP CSC.
fn osqp_csc(rows: &[Vec<f64>]) -> osqp::CscMatrix<'static> {
    let (m, n) = (rows.len(), rows[0].len());
    osqp::CscMatrix::from_row_iter_dense(m, n, rows.iter().flatten().copied())
}

fn osqp_settings() -> osqp::Settings {
    let d = qp_slalom::data::<f64>().settings;
    osqp::Settings::default()
        .rho(d.rho)
        .sigma(d.sigma)
        .alpha(d.alpha)
        .eps_abs(d.eps_abs)
        .eps_rel(d.eps_rel)
        .eps_prim_inf(d.eps_prim_inf)
        .eps_dual_inf(d.eps_dual_inf)
        .max_iter(d.max_iter)
        .check_termination(Some(d.check_termination))
        .scaling(Some(10))
        .adaptive_rho(false)
        .polish(false)
        .warm_start(false)
        .verbose(false)
}

/// The reduced QP of the generated data, unscaled (P = c⁻¹D⁻¹P̄D⁻¹, A = E⁻¹ĀD⁻¹), and
/// its bounds l − G·b, u − G·b per axis.
#[allow(clippy::type_complexity)]
fn reduced_qp(
    p: &Problem<f64, { qp_slalom::N }, { qp_slalom::M }>,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<(Vec<f64>, Vec<f64>)>) {
    let d = qp_slalom::data::<f64>();
    let red = qp_slalom::reduction::<f64>();
    let (nr, mi, nf) = (qp_slalom::NR, qp_slalom::MI, qp_slalom::NF);
    let mut pm = vec![vec![0.0; nr]; nr];
    for j in 0..nr {
        for q in usize::from(d.p_colptr[j])..usize::from(d.p_colptr[j + 1]) {
            let i = usize::from(d.p_rowind[q]);
            pm[i][j] = d.cinv * d.scale_dinv[i] * d.p_val[q] * d.scale_dinv[j];
        }
    }
    let mut am = vec![vec![0.0; nr]; mi];
    for j in 0..nr {
        for q in usize::from(d.a_colptr[j])..usize::from(d.a_colptr[j + 1]) {
            let i = usize::from(d.a_rowind[q]);
            am[i][j] = d.scale_einv[i] * d.a_val[q] * d.scale_dinv[j];
        }
    }
    let inf = 1e30;
    let rows = p.rows();
    let bounds = (0..3)
        .map(|axis| {
            let b: Vec<f64> = red
                .fix_rows
                .iter()
                .map(|&r| rows[usize::from(r)].lower[axis])
                .collect();
            let mut l = vec![0.0; mi];
            let mut u = vec![0.0; mi];
            for (i, &r) in red.ineq_rows.iter().enumerate() {
                let gb: f64 = (0..nf).map(|j| red.gmap[i * nf + j] * b[j]).sum();
                let r = usize::from(r);
                let (lo, hi) = (rows[r].lower[axis], rows[r].upper[axis]);
                l[i] = if lo <= -inf { -inf } else { lo - gb };
                u[i] = if hi >= inf { inf } else { hi - gb };
            }
            (l, u)
        })
        .collect();
    (pm, am, bounds)
}

fn osqp_peers(c: &mut Criterion) {
    let p = qp_slalom::build::<f64>().unwrap();
    let (pm, am, bounds) = reduced_qp(&p);
    let q = vec![0.0; qp_slalom::NR];
    let mut probs: Vec<osqp::Problem> = bounds
        .iter()
        .map(|(l, u)| {
            osqp::Problem::new(
                osqp_csc(&pm).into_upper_tri(),
                &q,
                osqp_csc(&am),
                l,
                u,
                &osqp_settings(),
            )
            .unwrap()
        })
        .collect();
    for (axis, pr) in probs.iter_mut().enumerate() {
        let st = pr.solve();
        println!(
            "osqp 0.6 reduced QP axis {axis}: {} iterations, solved {}",
            st.iter(),
            matches!(st, osqp::Status::Solved(_))
        );
    }
    c.bench_function("qp/slalom/osqp_reduced", |b| {
        b.iter(|| {
            for (pr, (l, u)) in probs.iter_mut().zip(&bounds) {
                pr.update_bounds(black_box(l), black_box(u));
                let st = pr.solve();
                black_box(st.x().map(|x| x[0]));
            }
        })
    });
    // the full QP, OSQP defaults
    let n = p.unknowns();
    let dense = |r: &planning::minsnap::Row<f64>| {
        let mut row = vec![0.0; n];
        for i in 0..NCOEF {
            row[r.piece * NCOEF + i] += r.coef[i];
        }
        if let Some((p2, c)) = r.second {
            for i in 0..NCOEF {
                row[p2 * NCOEF + i] += c[i];
            }
        }
        row
    };
    let a_full: Vec<Vec<f64>> = p.rows().iter().map(dense).collect();
    let mut p_full = vec![vec![0.0; n]; n];
    for k in 0..p.pieces() {
        let h = p.hessian_block(k);
        for i in 0..NCOEF {
            for j in i..NCOEF {
                p_full[k * NCOEF + i][k * NCOEF + j] = 2.0 * h[i][j];
            }
        }
    }
    let qf = vec![0.0; n];
    let settings = osqp::Settings::default().verbose(false).warm_start(false);
    let full_bounds: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
        .map(|a| {
            let l = p.rows().iter().map(|r| r.lower[a].max(-1e30)).collect();
            let u = p.rows().iter().map(|r| r.upper[a].min(1e30)).collect();
            (l, u)
        })
        .collect();
    let mut full: Vec<osqp::Problem> = full_bounds
        .iter()
        .map(|(l, u)| {
            osqp::Problem::new(
                osqp_csc(&p_full).into_upper_tri(),
                &qf,
                osqp_csc(&a_full),
                l,
                u,
                &settings,
            )
            .unwrap()
        })
        .collect();
    for (axis, pr) in full.iter_mut().enumerate() {
        let st = pr.solve();
        println!(
            "osqp 0.6 full QP (defaults) axis {axis}: {} iterations",
            st.iter()
        );
    }
    c.bench_function("qp/slalom/osqp_full_default", |b| {
        b.iter(|| {
            for (pr, (l, u)) in full.iter_mut().zip(&full_bounds) {
                pr.update_bounds(black_box(l), black_box(u));
                let st = pr.solve();
                black_box(st.x().map(|x| x[0]));
            }
        })
    });
}

fn slalom(c: &mut Criterion) {
    admm::<f64>(c, "f64");
    admm::<f32>(c, "f32");
    let p = qp_slalom::build::<f64>().unwrap();
    let data: Vec<_> = (0..3).map(|a| clarabel_data(&p, a)).collect();
    let q = vec![0.0; p.unknowns()];
    c.bench_function("qp/slalom/clarabel", |b| {
        b.iter(|| {
            for (pm, am, bv, cones) in &data {
                let settings = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .build()
                    .unwrap();
                let mut s = DefaultSolver::new(pm, &q, am, black_box(bv), cones, settings).unwrap();
                s.solve();
                black_box(s.solution.obj_val);
            }
        })
    });
}

fn course(c: &mut Criterion) {
    let mut p64 = qp_course::build::<f64>().unwrap();
    let mut p32 = qp_course::build::<f32>().unwrap();
    c.bench_function("qp/course/kkt_factor_f64", |b| {
        b.iter(|| black_box(black_box(&p64).kkt_solver().unwrap()))
    });
    let k64 = p64.kkt_solver().unwrap();
    let k32 = p32.kkt_solver().unwrap();
    // the gate row: position at knot 1 (row 20 in builder order)
    let gate = p64
        .rows()
        .iter()
        .position(|r| {
            matches!(
                r.kind,
                planning::minsnap::RowKind::Fixed { knot: 1, order: 0 }
            )
        })
        .unwrap();
    let mut k = 0u32;
    c.bench_function("qp/course/kkt_resolve_f64", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let g = Vector3::new(0.0, 0.5 + 1e-3 * (k % 7) as f64, 0.0);
            p64.set_bounds(gate, g, g).unwrap();
            black_box(k64.solve(black_box(&p64)).unwrap())
        })
    });
    c.bench_function("qp/course/kkt_resolve_f32", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let g = Vector3::new(0.0, 0.5 + 1e-3 * (k % 7) as f32, 0.0);
            p32.set_bounds(gate, g, g).unwrap();
            black_box(k32.solve(black_box(&p32)).unwrap())
        })
    });
}

criterion_group!(benches, slalom, osqp_peers, course);
criterion_main!(benches);
