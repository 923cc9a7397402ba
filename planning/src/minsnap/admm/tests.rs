//! Unit tests of the ADMM solver on small hand-factored problems.
#![allow(clippy::expect_used)]

use super::*;

/// LDLᵀ (no permutation) of a small dense symmetric matrix: (L strictly lower CSC, 1/D).
fn ldl(k: &[[f64; 3]; 3], n: usize) -> ([Index; 4], [Index; 3], [f64; 3], [f64; 3]) {
    let mut l = [[0.0; 3]; 3];
    let mut d = [0.0; 3];
    for j in 0..n {
        let mut s = k[j][j];
        for p in 0..j {
            s -= l[j][p] * l[j][p] * d[p];
        }
        d[j] = s;
        for i in (j + 1)..n {
            let mut s = k[i][j];
            for p in 0..j {
                s -= l[i][p] * l[j][p] * d[p];
            }
            l[i][j] = s / d[j];
        }
    }
    let mut colptr: [Index; 4] = [0; 4];
    let mut rowind: [Index; 3] = [0; 3];
    let mut val = [0.0; 3];
    let mut nz = 0;
    for j in 0..n {
        for i in (j + 1)..n {
            rowind[nz] = Index::try_from(i).unwrap();
            val[nz] = l[i][j];
            nz += 1;
        }
        colptr[j + 1] = Index::try_from(nz).unwrap();
    }
    let mut dinv = [0.0; 3];
    for j in 0..n {
        dinv[j] = 1.0 / d[j];
    }
    (colptr, rowind, val, dinv)
}

fn settings() -> Settings<f64> {
    Settings {
        rho: 0.1,
        sigma: 1e-6,
        alpha: 1.6,
        eps_abs: 1e-6,
        eps_rel: 1e-6,
        eps_prim_inf: 1e-4,
        eps_dual_inf: 1e-4,
        max_iter: 4000,
        check_termination: 5,
    }
}

#[test]
fn one_variable_two_rows_solved_and_primal_infeasible() {
    // min ½x² s.t. l ≤ [x; x] ≤ u, unscaled (D = E = c = 1)
    let (rho, sigma) = (0.1, 1e-6);
    let k = [
        [1.0 + sigma, 1.0, 1.0],
        [1.0, -1.0 / rho, 0.0],
        [1.0, 0.0, -1.0 / rho],
    ];
    let (lp, li, lx, dinv) = ldl(&k, 3);
    let one = [1.0];
    let ones = [1.0, 1.0];
    let data = QpData {
        n: 1,
        m: 2,
        p_colptr: &[0, 1],
        p_rowind: &[0],
        p_val: &one,
        a_colptr: &[0, 2],
        a_rowind: &[0, 1],
        a_val: &ones,
        l_colptr: &lp,
        l_rowind: &li[..3],
        l_val: &lx[..3],
        l_dinv: &dinv,
        perm: &[0, 1, 2],
        scale_d: &one,
        scale_e: &ones,
        scale_dinv: &one,
        scale_einv: &ones,
        c: 1.0,
        cinv: 1.0,
        rho_vec: &[rho, rho],
        rho_inv_vec: &[1.0 / rho, 1.0 / rho],
        settings: settings(),
        detect: None,
    };
    let mut s = Admm::<f64, 1, 2, 3>::new(&data).expect("data");
    let mut plain = s.clone();
    plain.set_polishing(false);
    // feasible: x ≥ 1, x ≤ 2 → x = 1
    assert_eq!(
        s.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]),
        Status::Unsolved
    );
    assert_eq!(s.solve(), Status::Solved);
    let x = s.solution().expect("x");
    assert!((x[0] - 1.0).abs() < 1e-5, "{}", x[0]);
    // polishing: the row violated at the cold start is the active set, solved exactly
    // before any iteration; OSQP's iteration alone gets within its tolerance
    assert_eq!(s.iterations(), 0);
    assert_eq!(x[0], 1.0);
    assert_eq!(s.dual().map(|y| y[0] < 0.0), Some(true));
    plain.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
    assert_eq!(plain.solve(), Status::Solved);
    assert!(plain.iterations() > 0);
    let xp = plain.solution().expect("x");
    assert!((xp[0] - 1.0).abs() < 1e-5 && xp[0] != 1.0, "{}", xp[0]);
    // 0 ∈ [l, u] with q = 0: the origin is optimal, no iterations
    s.update_bounds(&[-1.0, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
    assert_eq!(s.solve(), Status::Solved);
    assert_eq!(s.iterations(), 0);
    assert_eq!(s.solution(), Some([0.0]));
    // … but not with a linear cost: min ½x² + x on x ≥ −0.5 → x = −0.5
    s.update_lin_cost(&[1.0]);
    s.update_bounds(&[-0.5, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
    assert_eq!(s.solve(), Status::Solved);
    let x = s.solution().expect("x");
    assert!((x[0] + 0.5).abs() < 1e-5, "{}", x[0]);
    // polishing: the unconstrained optimum −1 violates the row, which becomes the active
    // set of the next step and is then exact; the iteration alone needs iterations
    assert_eq!(x[0], -0.5);
    plain.update_lin_cost(&[1.0]);
    plain.update_bounds(&[-0.5, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
    assert_eq!(plain.solve(), Status::Solved);
    assert!(plain.iterations() > 0);
    let xp = plain.solution().expect("x");
    assert!((xp[0] + 0.5).abs() < 1e-5, "{}", xp[0]);
    s.update_lin_cost(&[0.0]);
    plain.update_lin_cost(&[0.0]);
    // infeasible: x ≥ 1 and x ≤ 0
    s.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 0.0]);
    assert_eq!(s.solve(), Status::PrimalInfeasible);
    assert!(s.solution().is_none());
    // failed polishing attempts leave the iteration (and its certificate) as it was
    s.cold_start();
    assert_eq!(s.solve(), Status::PrimalInfeasible);
    plain.cold_start();
    plain.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 0.0]);
    assert_eq!(plain.solve(), Status::PrimalInfeasible);
    assert_eq!(plain.iterations(), s.iterations());
    // l > u is refused before iterating
    assert_eq!(
        s.update_bounds(&[1.0, 0.0], &[0.0, 1.0]),
        Status::PrimalInfeasible
    );
    assert_eq!(s.solve(), Status::PrimalInfeasible);
    assert_eq!(s.iterations(), 0);
}

#[test]
fn unbounded_problem_is_dual_infeasible() {
    // min −x s.t. x ≥ 0 (P = 0): unbounded
    let (rho, sigma) = (0.1, 1e-6);
    let k = [[sigma, 1.0, 0.0], [1.0, -1.0 / rho, 0.0], [0.0, 0.0, 1.0]];
    let (lp, li, lx, dinv) = ldl(&k, 2);
    let one = [1.0];
    let data = QpData {
        n: 1,
        m: 1,
        p_colptr: &[0, 0],
        p_rowind: &[],
        p_val: &[],
        a_colptr: &[0, 1],
        a_rowind: &[0],
        a_val: &one,
        l_colptr: &lp[..3],
        l_rowind: &li[..1],
        l_val: &lx[..1],
        l_dinv: &dinv[..2],
        perm: &[0, 1],
        scale_d: &one,
        scale_e: &one,
        scale_dinv: &one,
        scale_einv: &one,
        c: 1.0,
        cinv: 1.0,
        rho_vec: &[rho],
        rho_inv_vec: &[1.0 / rho],
        settings: settings(),
        detect: None,
    };
    let mut s = Admm::<f64, 1, 1, 2>::new(&data).expect("data");
    s.update_bounds(&[0.0], &[f64::INFINITY]);
    s.update_lin_cost(&[-1.0]);
    assert_eq!(s.solve(), Status::DualInfeasible);
    assert!(s.solution().is_none());
    assert_eq!(s.update_lin_cost(&[f64::NAN]), Status::NonFiniteInput);
    assert_eq!(s.solve(), Status::NonFiniteInput);
    // malformed data is refused
    assert_eq!(
        Admm::<f64, 2, 1, 3>::new(&data).err(),
        Some(DataError::Dimensions)
    );
}
