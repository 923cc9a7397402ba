//! Equality-only minimum-snap problems: one direct solve of the pre-factored KKT system.
//!
//! minimise ½ xᵀPx subject to A x = b is solved from
//! `[P Aᵀ; A 0] [x; λ] = [0; b]` (Nocedal & Wright 2006, eq. 16.4). The matrix depends
//! only on the durations and the constraint pattern, so it is equilibrated (symmetric
//! Ruiz scaling, Ruiz 2001) and LU-factorised once (`linalg::decomp::Lu`, partial
//! pivoting — the KKT matrix is indefinite); each new set of waypoints is then two
//! triangular solves per axis. Unused storage (when `K` > unknowns + equalities) is
//! padded with an identity block.
//!
//! Limits: dense storage, K² scalars (K = 48 for the three-piece gate problem: 9 KB in
//! f32) — keep the solver in a `static`, a `Box` or the caller's state, not on a small
//! stack. The solver is its own workspace: [`KktSolver::factor`] assembles and factorises
//! in the solver's storage, so a caller that owns that storage (e.g. a
//! `Box::new(KktSolver::UNFACTORED)` on the host) needs no `K × K` stack temporary;
//! [`KktSolver::new`] is the by-value form for solvers that fit where they are made.

use super::basis::NCOEF;
use super::problem::{PlanError, Problem};
use super::Solution;
use linalg::decomp::Lu;
use linalg::{Matrix, Real};

/// Ruiz equilibration passes on the KKT matrix.
const RUIZ_PASSES: usize = 12;

/// The factored KKT system of an equality-only problem with `K ≥ unknowns + equalities`.
#[derive(Clone, Debug)]
pub struct KktSolver<T, const K: usize> {
    lu: Lu<T, K>,
    scale: [T; K],
    nv: usize,
    meq: usize,
}

impl<T: Real, const K: usize> KktSolver<T, K> {
    /// Build and factor the KKT matrix of `problem` (which must have equality rows only).
    ///
    /// Errors name the cause: [`PlanError::OverConstrained`], [`PlanError::Redundant`],
    /// [`PlanError::Inconsistent`] (for the values currently in the problem) or
    /// [`PlanError::Underdetermined`].
    pub fn new<const NV: usize, const M: usize>(
        problem: &Problem<T, NV, M>,
    ) -> Result<Self, PlanError> {
        let mut s = Self::unfactored();
        s.factor(problem)?;
        Ok(s)
    }

    /// Storage for a solver, holding no factor yet (also its [`Default`]):
    /// [`KktSolver::solve`] fails until [`KktSolver::factor`] has succeeded. Returned by
    /// value, so it passes through the stack; for a large `K` on the host use
    /// `Box::new(KktSolver::UNFACTORED)`.
    pub fn unfactored() -> Self {
        Self::UNFACTORED
    }

    /// [`KktSolver::unfactored`] as a constant: `Box::new(KktSolver::UNFACTORED)` and
    /// `static`s hold it without a `K × K` stack temporary.
    ///
    /// All its bits are zero (no problem has zero unknowns, so `nv = 0` marks "no
    /// factor"), which lets the compiler fill it with a memset instead of copying a
    /// `K × K` constant.
    pub const UNFACTORED: Self = Self {
        lu: Lu::ZEROED,
        scale: [T::ZERO; K],
        nv: 0,
        meq: 0,
    };

    /// [`KktSolver::new`] in this solver's own storage: builds, equilibrates and factors
    /// the KKT matrix of `problem` in place, with stack use independent of `K²`. On
    /// error the solver holds no factor (its [`KktSolver::solve`] fails).
    pub fn factor<const NV: usize, const M: usize>(
        &mut self,
        problem: &Problem<T, NV, M>,
    ) -> Result<(), PlanError> {
        self.nv = 0;
        self.meq = 0;
        problem.check_counts()?;
        if problem.rows().iter().any(|r| !r.kind.is_equality()) {
            return Err(PlanError::HasInequalities);
        }
        let nv = problem.unknowns();
        let meq = problem.rows().len();
        if nv + meq > K {
            return Err(PlanError::KktCapacity { needed: nv + meq });
        }
        let scale = &mut self.scale;
        let ok = self.lu.factor_in_place(|kkt| {
            for p in 0..problem.pieces() {
                let h = problem.hessian_block(p);
                for i in 0..NCOEF {
                    for j in 0..NCOEF {
                        // P = 2H (OSQP convention ½xᵀPx).
                        kkt.data[p * NCOEF + i][p * NCOEF + j] = T::TWO * h[i][j];
                    }
                }
            }
            for (r, row) in problem.rows().iter().enumerate() {
                let k = nv + r;
                for i in 0..NCOEF {
                    let c = row.piece * NCOEF + i;
                    kkt.data[k][c] += row.coef[i];
                    kkt.data[c][k] += row.coef[i];
                }
                if let Some((p2, c2)) = row.second {
                    for i in 0..NCOEF {
                        let c = p2 * NCOEF + i;
                        kkt.data[k][c] += c2[i];
                        kkt.data[c][k] += c2[i];
                    }
                }
            }
            for k in (nv + meq)..K {
                kkt.data[k][k] = T::ONE;
            }
            // Symmetric Ruiz equilibration: s ← s / √(max_j |(SKS)_ij|).
            *scale = [T::ONE; K];
            for _ in 0..RUIZ_PASSES {
                let mut d = [T::ONE; K];
                for i in 0..K {
                    let mut mx = T::ZERO;
                    for j in 0..K {
                        mx = mx.max((kkt.data[i][j] * scale[i] * scale[j]).abs());
                    }
                    if mx > T::ZERO {
                        d[i] = T::ONE / mx.sqrt();
                    }
                }
                for i in 0..K {
                    scale[i] *= d[i];
                }
            }
            for i in 0..K {
                for j in 0..K {
                    kkt.data[i][j] *= scale[i] * scale[j];
                }
            }
        });
        if !ok {
            return Err(diagnose(problem));
        }
        self.nv = nv;
        self.meq = meq;
        Ok(())
    }

    /// Solve for the bounds currently stored in `problem` (same structure as at
    /// factorisation: only the values of the fixed derivatives may have changed).
    pub fn solve<const NV: usize, const M: usize>(
        &self,
        problem: &Problem<T, NV, M>,
    ) -> Result<Solution<T, NV>, PlanError> {
        if problem.unknowns() != self.nv || problem.rows().len() != self.meq {
            return Err(PlanError::HasInequalities);
        }
        let mut sol = Solution::new(problem);
        // The three axes as the columns of one right-hand side: each factor entry is
        // loaded once for all three (every column gets the operations of a lone solve).
        let mut b = Matrix::<T, K, 3>::zeros();
        for axis in 0..3 {
            for (r, row) in problem.rows().iter().enumerate() {
                let v = row.lower[axis];
                if !v.is_finite() {
                    return Err(PlanError::NonFinite { row: row.kind });
                }
                b.data[self.nv + r][axis] = v * self.scale[self.nv + r];
            }
        }
        let y = self.lu.solve_matrix(&b);
        for i in 0..self.nv {
            for axis in 0..3 {
                sol.coef[axis][i] = y.data[i][axis] * self.scale[i];
            }
        }
        if !sol.is_finite() {
            return Err(PlanError::NotSolved);
        }
        Ok(sol)
    }
}

impl<T: Real, const K: usize> Default for KktSolver<T, K> {
    /// [`KktSolver::unfactored`].
    fn default() -> Self {
        Self::unfactored()
    }
}

/// Why the KKT matrix is singular: walk the equality rows in order with modified
/// Gram–Schmidt (twice, for stability) and report the first dependent row, checking its
/// values against the earlier rows per axis. Independent rows → the cost leaves a free
/// direction.
fn diagnose<T: Real, const NV: usize, const M: usize>(problem: &Problem<T, NV, M>) -> PlanError {
    let nv = problem.unknowns();
    let tol = T::from_f64(1000.0) * T::from_i32(nv as i32) * T::EPSILON;
    let rows = problem.rows();
    // Orthonormal basis of accepted rows; Q has at most nv rows (more are dependent).
    let mut q = [[T::ZERO; NV]; NV];
    let mut rhs = [[T::ZERO; 3]; NV];
    let mut accepted = 0usize;
    let mut bmax = T::ONE;
    for r in rows {
        for a in 0..3 {
            bmax = bmax.max(r.lower[a].abs());
        }
    }
    for row in rows {
        let mut v = [T::ZERO; NV];
        for i in 0..NCOEF {
            v[row.piece * NCOEF + i] += row.coef[i];
        }
        if let Some((p2, c2)) = row.second {
            for i in 0..NCOEF {
                v[p2 * NCOEF + i] += c2[i];
            }
        }
        let mut b = [row.lower[0], row.lower[1], row.lower[2]];
        let n0 = v.iter().fold(T::ZERO, |s, x| s + *x * *x).sqrt();
        for _pass in 0..2 {
            for j in 0..accepted {
                let c = (0..nv).fold(T::ZERO, |s, i| s + v[i] * q[j][i]);
                for i in 0..nv {
                    v[i] -= c * q[j][i];
                }
                for a in 0..3 {
                    b[a] -= c * rhs[j][a];
                }
            }
        }
        let n = v.iter().fold(T::ZERO, |s, x| s + *x * *x).sqrt();
        if n <= tol * n0 || accepted >= nv {
            for (a, ba) in b.iter().enumerate() {
                if ba.abs() > tol.sqrt() * bmax * n0.max(T::ONE) {
                    return PlanError::Inconsistent {
                        row: row.kind,
                        axis: a,
                    };
                }
            }
            return PlanError::Redundant { row: row.kind };
        }
        for i in 0..nv {
            q[accepted][i] = v[i] / n;
        }
        for a in 0..3 {
            rhs[accepted][a] = b[a] / n;
        }
        accepted += 1;
    }
    PlanError::Underdetermined
}

#[cfg(test)]
mod tests {
    use super::*;
    use linalg::Vector3;

    /// `factor` in caller-owned storage gives `new`'s solution bit for bit; an
    /// unfactored or failed solver refuses to solve.
    #[test]
    fn factor_in_place_equals_new() {
        let mut p = Problem::<f64, 16, 16>::new(&[1.0, 1.5]).unwrap();
        p.add_continuity(4).unwrap();
        p.rest(0, Vector3::new(0.0, 0.0, 1.0), 4).unwrap();
        p.fix(1, 0, Vector3::new(0.5, 0.2, 1.2)).unwrap();
        p.rest(2, Vector3::new(1.0, 0.0, 1.0), 4).unwrap();
        let by_value = KktSolver::<f64, 40>::new(&p).unwrap().solve(&p).unwrap();
        let mut s = KktSolver::<f64, 40>::UNFACTORED;
        assert!(s.solve(&p).is_err());
        s.factor(&p).unwrap();
        let in_place = s.solve(&p).unwrap();
        for a in 0..3 {
            for i in 0..16 {
                assert_eq!(by_value.coef[a][i].to_bits(), in_place.coef[a][i].to_bits());
            }
        }
        let mut small = KktSolver::<f64, 20>::UNFACTORED;
        assert!(small.factor(&p).is_err());
        assert!(small.solve(&p).is_err());
    }
}
