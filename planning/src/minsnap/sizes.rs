//! Solver types whose storage size the compiler derives from the problem's sizes.
//!
//! A [`Problem<T, NV, M>`] needs a KKT solver of `NV + M` (unknowns plus every row it
//! can hold), and the reduced solver of a generated structure an ADMM of `NR + MI`.
//! Const generics on stable Rust cannot write those sums, so they come from
//! `linalg::dim` (type-level arithmetic) and [`SolverSize`] turns the resulting size
//! type back into the solver types: callers write [`KktOf<T, NV, M>`] or
//! [`ReducedOf<'a, T, NV, NF, NR, MI>`] (the code generator emits the latter for each
//! structure), never the sum.
//!
//! Limits: sizes up to 1024 (`linalg::dim`'s table).

use super::admm::Admm;
use super::kkt::KktSolver;
use super::problem::{PlanError, Problem};
use super::reduced::ReducedSolver;
use linalg::dim::{Const, DimAdd, DimName, Sum};
use linalg::Real;

/// The solver types of storage size `Self` (implemented by `linalg::dim::Const<K>`).
pub trait SolverSize: DimName {
    /// [`KktSolver<T, K>`].
    type Kkt<T>;
    /// [`Admm<'a, T, N, M, K>`] (`K` = `N + M`).
    type Admm<'a, T: 'a, const N: usize, const M: usize>;
    /// [`ReducedSolver<'a, T, NV, NF, NR, MI, K>`] (`K` = `NR + MI`).
    type Reduced<'a, T: 'a, const NV: usize, const NF: usize, const NR: usize, const MI: usize>;
}

impl<const K: usize> SolverSize for Const<K> {
    type Kkt<T> = KktSolver<T, K>;
    type Admm<'a, T: 'a, const N: usize, const M: usize> = Admm<'a, T, N, M, K>;
    type Reduced<'a, T: 'a, const NV: usize, const NF: usize, const NR: usize, const MI: usize> =
        ReducedSolver<'a, T, NV, NF, NR, MI, K>;
}

/// The KKT solver of a [`Problem<T, NV, M>`]: `KktSolver<T, NV + M>`.
pub type KktOf<T, const NV: usize, const M: usize> = <Sum<NV, M> as SolverSize>::Kkt<T>;

/// The ADMM solver of a QP with `N` variables and `M` rows: `Admm<'a, T, N, M, N + M>`.
pub type AdmmOf<'a, T, const N: usize, const M: usize> =
    <Sum<N, M> as SolverSize>::Admm<'a, T, N, M>;

/// The reduced solver of a generated structure:
/// `ReducedSolver<'a, T, NV, NF, NR, MI, NR + MI>`.
pub type ReducedOf<'a, T, const NV: usize, const NF: usize, const NR: usize, const MI: usize> =
    <Sum<NR, MI> as SolverSize>::Reduced<'a, T, NV, NF, NR, MI>;

impl<T: Real, const NV: usize, const M: usize> Problem<T, NV, M> {
    /// [`KktSolver::new`] with the storage size derived: a solver of `NV + M`, enough
    /// for every row this problem can hold. It is returned by value (`(NV + M)²`
    /// scalars); for large sizes box a [`KktOf`]`::UNFACTORED` and
    /// [`KktSolver::factor`] it in place instead.
    pub fn kkt_solver<const K: usize>(&self) -> Result<KktSolver<T, K>, PlanError>
    where
        Const<NV>: DimAdd<Const<M>, Output = Const<K>>,
    {
        KktSolver::new(self)
    }
}
