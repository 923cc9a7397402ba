//! Helpers of the minimum-snap tests: dense expansion of a `Problem` and a Clarabel
//! reference solve of the full (non-reduced) QP.
#![allow(dead_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use planning::minsnap::basis::NCOEF;
use planning::minsnap::problem::INFTY;
use planning::minsnap::Problem;

/// Dense P (= 2·blockdiag(T⁻⁷H)) of one axis.
pub fn dense_p<const NV: usize, const M: usize>(p: &Problem<f64, NV, M>) -> Vec<Vec<f64>> {
    let n = p.unknowns();
    let mut out = vec![vec![0.0; n]; n];
    for k in 0..p.pieces() {
        let h = p.hessian_block(k);
        for i in 0..NCOEF {
            for j in 0..NCOEF {
                out[k * NCOEF + i][k * NCOEF + j] = 2.0 * h[i][j];
            }
        }
    }
    out
}

/// Dense rows of A.
pub fn dense_a<const NV: usize, const M: usize>(p: &Problem<f64, NV, M>) -> Vec<Vec<f64>> {
    let n = p.unknowns();
    p.rows()
        .iter()
        .map(|r| {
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
        })
        .collect()
}

/// Clarabel on the full QP of one axis: equalities as a zero cone, boxes as two
/// non-negative cones. Returns (x, ∫snap² = ½xᵀPx).
pub fn clarabel_axis<const NV: usize, const M: usize>(
    p: &Problem<f64, NV, M>,
    axis: usize,
) -> (Vec<f64>, f64) {
    let (status, x) = clarabel_run(p, axis);
    assert!(
        matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved),
        "clarabel: {status:?}"
    );
    let cost = p.cost(&x);
    (x, cost)
}

/// True when Clarabel certifies the QP of one axis primal infeasible.
pub fn clarabel_infeasible<const NV: usize, const M: usize>(
    p: &Problem<f64, NV, M>,
    axis: usize,
) -> bool {
    matches!(
        clarabel_run(p, axis).0,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
    )
}

fn clarabel_run<const NV: usize, const M: usize>(
    p: &Problem<f64, NV, M>,
    axis: usize,
) -> (SolverStatus, Vec<f64>) {
    let n = p.unknowns();
    let pd = dense_p(p);
    let ad = dense_a(p);
    let mut eq_rows = vec![];
    let mut eq_b = vec![];
    let mut in_rows = vec![];
    let mut in_b = vec![];
    for (r, row) in p.rows().iter().zip(ad.iter()) {
        if r.kind.is_equality() {
            eq_rows.push(row.clone());
            eq_b.push(r.lower[axis]);
        } else {
            if r.upper[axis] < INFTY {
                in_rows.push(row.clone());
                in_b.push(r.upper[axis]);
            }
            if r.lower[axis] > -INFTY {
                in_rows.push(row.iter().map(|v| -v).collect());
                in_b.push(-r.lower[axis]);
            }
        }
    }
    let mut rows = eq_rows.clone();
    rows.extend(in_rows.iter().cloned());
    let mut b = eq_b.clone();
    b.extend(in_b.iter().copied());
    let mut pu = pd.clone();
    for i in 0..n {
        for j in 0..i {
            pu[i][j] = 0.0;
        }
    }
    let pm = CscMatrix::from(pu.iter().map(|r| r.iter()));
    let am = CscMatrix::from(rows.iter().map(|r| r.iter()));
    let q = vec![0.0; n];
    let mut cones = vec![SupportedConeT::ZeroConeT(eq_rows.len())];
    if !in_rows.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(in_rows.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .expect("settings");
    let mut s = DefaultSolver::new(&pm, &q, &am, &b, &cones, settings).expect("clarabel setup");
    s.solve();
    (s.solution.status, s.solution.x.clone())
}

#[path = "../common/tolerances.rs"]
mod tolerances;
/// The minimum-snap section of the crate's tolerance table.
pub use tolerances::minsnap as tol;
