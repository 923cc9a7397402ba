//! Corridor problems: equalities eliminated, inequalities solved by the embedded ADMM.
//!
//! With A_eq x = b the feasible set is x = X b + Z ξ, where X is the solution map of the
//! equality-only KKT system (so X b is the minimum-snap trajectory without corridors) and
//! Z an orthonormal basis of null(A_eq) (null-space method, Nocedal & Wright 2006 §16.2).
//! Because X b minimises the cost on the affine set, Zᵀ P X b = 0 and the reduced QP is
//! `min ½ ξᵀ (ZᵀPZ) ξ  s.t.  l − G b ≤ (A_in Z) ξ ≤ u − G b` with G = A_in X: q stays
//! zero and new waypoints or boxes only move l and u (vector update, no refactorisation).
//! Why: the full-space ADMM spends hundreds of iterations enforcing the ~50 equalities
//! through ρ alone (and more in f32); in the reduced space only the inequalities remain,
//! the cold start ξ = 0 is the equality optimum, and the iteration count is that of the
//! active corridor rows. X, Z and G come from the generator (exact rational arithmetic,
//! rounded once per precision).
//!
//! Limits: the generated structure (durations, rows) is fixed; only values may change.

use super::admm::{infty, Admm, DataError, Index, QpData, Status};
use super::basis::NCOEF;
use super::problem::{PlanError, Problem, RowKind};
use super::Solution;
use linalg::Real;

/// Generated reduction tables (row-major dense matrices).
#[derive(Clone, Copy, Debug)]
pub struct Reduction<'a, T> {
    /// Problem rows whose values form b (in order).
    pub fix_rows: &'a [Index],
    /// Problem rows that are inequalities (reduced-QP row order).
    pub ineq_rows: &'a [Index],
    /// X, NV × NF.
    pub xmap: &'a [T],
    /// Z, NV × NR.
    pub zmap: &'a [T],
    /// G = A_in X, MI × NF.
    pub gmap: &'a [T],
}

/// The reduced-space solver: one ADMM per axis sharing the generated data.
#[derive(Clone, Debug)]
pub struct ReducedSolver<
    'a,
    T,
    const NV: usize,
    const NF: usize,
    const NR: usize,
    const MI: usize,
    const K: usize,
> {
    red: &'a Reduction<'a, T>,
    admm: [Admm<'a, T, NR, MI, K>; 3],
    b: [[T; NF]; 3],
    /// G·b per axis (scratch of [`Self::solve`], here to keep it off the stack).
    gb: [[T; MI]; 3],
}

impl<
        'a,
        T: Real,
        const NV: usize,
        const NF: usize,
        const NR: usize,
        const MI: usize,
        const K: usize,
    > ReducedSolver<'a, T, NV, NF, NR, MI, K>
{
    /// A solver on generated tables; errors if any size disagrees with the const sizes.
    pub fn new(red: &'a Reduction<'a, T>, data: &'a QpData<'a, T>) -> Result<Self, DataError> {
        if red.fix_rows.len() != NF
            || red.ineq_rows.len() != MI
            || red.xmap.len() != NV * NF
            || red.zmap.len() != NV * NR
            || red.gmap.len() != MI * NF
            || NV % NCOEF != 0
        {
            return Err(DataError::Dimensions);
        }
        let a = Admm::new(data)?;
        Ok(Self {
            red,
            admm: [a.clone(), a.clone(), a],
            b: [[T::ZERO; NF]; 3],
            gb: [[T::ZERO; MI]; 3],
        })
    }

    /// The per-axis ADMM solvers (status, iterations, residuals).
    pub fn axis(&self, axis: usize) -> &Admm<'a, T, NR, MI, K> {
        &self.admm[axis.min(2)]
    }

    /// Solution polishing on or off for all axes ([`Admm::set_polishing`]).
    pub fn set_polishing(&mut self, on: bool) {
        for a in self.admm.iter_mut() {
            a.set_polishing(on);
        }
    }

    /// Cold-start all axes (otherwise each solve warm-starts from the previous one).
    pub fn cold_start(&mut self) {
        for a in self.admm.iter_mut() {
            a.cold_start();
        }
    }

    /// Solve `problem` (built with the generated structure, values possibly changed).
    /// Errors: a structure mismatch, a non-finite value, or an axis whose ADMM status is
    /// not [`Status::Solved`] (no coefficients are returned then).
    pub fn solve<const M: usize>(
        &mut self,
        problem: &Problem<T, NV, M>,
    ) -> Result<Solution<T, NV>, PlanError> {
        let rows = problem.rows();
        if problem.unknowns() != NV {
            return Err(PlanError::StructureMismatch);
        }
        for &r in self.red.fix_rows {
            match rows.get(usize::from(r)) {
                Some(row) if matches!(row.kind, super::RowKind::Fixed { .. }) => {}
                _ => return Err(PlanError::StructureMismatch),
            }
        }
        for &r in self.red.ineq_rows {
            match rows.get(usize::from(r)) {
                Some(row) if !row.kind.is_equality() => {}
                _ => return Err(PlanError::StructureMismatch),
            }
        }
        let inf = infty::<T>();
        let mut sol = Solution::new(problem);
        // b of every axis; an axis with a non-finite value fails at its turn below (the
        // axes before it are solved first, as in a one-axis-at-a-time loop).
        let mut bad: [Option<RowKind>; 3] = [None; 3];
        for (axis, bad) in bad.iter_mut().enumerate() {
            for (j, &r) in self.red.fix_rows.iter().enumerate() {
                let row = &rows[usize::from(r)];
                let v = row.lower[axis];
                if !v.is_finite() && bad.is_none() {
                    *bad = Some(row.kind);
                }
                self.b[axis][j] = v;
            }
        }
        // G·b of the three axes in one pass over G (each entry loaded once; per axis the
        // same sums in the same order as alone).
        for (i, g) in self.red.gmap.chunks_exact(NF).take(MI).enumerate() {
            let mut acc = [T::ZERO; 3];
            for (j, &gij) in g.iter().enumerate().take(NF) {
                for a in 0..3 {
                    acc[a] += gij * self.b[a][j];
                }
            }
            for a in 0..3 {
                self.gb[a][i] = acc[a];
            }
        }
        // X·b of the three axes in one pass over X; each axis adds Z·ξ once solved unless
        // ξ = 0 (an axis whose corridors are inactive). Per axis the same sums in the same
        // order as alone.
        for (i, xr) in self.red.xmap.chunks_exact(NF).take(NV).enumerate() {
            let mut v = [T::ZERO; 3];
            for (j, &x) in xr.iter().enumerate().take(NF) {
                for a in 0..3 {
                    v[a] += x * self.b[a][j];
                }
            }
            for a in 0..3 {
                sol.coef[a][i] = v[a];
            }
        }
        for axis in 0..3 {
            if let Some(row) = bad[axis] {
                return Err(PlanError::NonFinite { row });
            }
            let mut l = [T::ZERO; MI];
            let mut u = [T::ZERO; MI];
            for (i, &r) in self.red.ineq_rows.iter().enumerate() {
                let row = &rows[usize::from(r)];
                let gb = self.gb[axis][i];
                let lo = row.lower[axis];
                let hi = row.upper[axis];
                l[i] = if lo <= -inf { -inf } else { lo - gb };
                u[i] = if hi >= inf { inf } else { hi - gb };
            }
            let admm = &mut self.admm[axis];
            let st = admm.update_bounds(&l, &u);
            if st == Status::NonFiniteInput {
                return Err(PlanError::Solver { axis, status: st });
            }
            let st = admm.solve();
            let xi = match (st, admm.solution()) {
                (Status::Solved, Some(x)) => x,
                _ => {
                    // a failed solve must not become the next warm start
                    admm.cold_start();
                    return Err(PlanError::Solver { axis, status: st });
                }
            };
            if xi.iter().any(|v| *v != T::ZERO) {
                for (zr, c) in self
                    .red
                    .zmap
                    .chunks_exact(NR)
                    .zip(sol.coef[axis].iter_mut())
                {
                    let mut v = *c;
                    for (&z, &x) in zr.iter().zip(&xi) {
                        v += z * x;
                    }
                    *c = v;
                }
            }
        }
        if !sol.is_finite() {
            return Err(PlanError::Solver {
                axis: 0,
                status: Status::NumericalError,
            });
        }
        Ok(sol)
    }
}
