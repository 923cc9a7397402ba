//! The generated problem data [`Admm`](super::Admm) runs on, and its settings.

use crate::minsnap::reduced::Reduction;
use linalg::Real;

/// Solver parameters (the OSQP settings fixed at generation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<T> {
    /// ADMM step ρ for inequality rows (equality rows use 10³ρ, stored in the data).
    pub rho: T,
    /// Regularisation σ of the x-update.
    pub sigma: T,
    /// Over-relaxation α ∈ (0, 2).
    pub alpha: T,
    /// Absolute tolerance ε_abs.
    pub eps_abs: T,
    /// Relative tolerance ε_rel.
    pub eps_rel: T,
    /// Primal infeasibility tolerance.
    pub eps_prim_inf: T,
    /// Dual infeasibility tolerance.
    pub eps_dual_inf: T,
    /// Iteration limit.
    pub max_iter: u32,
    /// Check termination every this many iterations (≥ 1).
    pub check_termination: u32,
}

/// The second KKT factor of the infeasibility-detection phase: the same sparsity pattern,
/// permutation and scaling as the main factor, another ρ.
#[derive(Clone, Copy, Debug)]
pub struct Detect<'a, T> {
    /// ρ of this phase (inequality rows).
    pub rho: T,
    /// Values of L (pattern of [`QpData::l_colptr`], [`QpData::l_rowind`]).
    pub l_val: &'a [T],
    /// 1 / D.
    pub l_dinv: &'a [T],
    /// ρ per constraint.
    pub rho_vec: &'a [T],
    /// 1 / ρ per constraint.
    pub rho_inv_vec: &'a [T],
    /// Iteration limit of this phase (added to [`Settings::max_iter`]).
    pub max_iter: u32,
}

/// The element type of the generated index tables (column pointers, row indices,
/// permutations): 16 bits hold every dimension and nonzero count the generator emits
/// (each generated file asserts it at compile time), at half or a quarter of `usize`'s flash.
pub type Index = u16;

/// Scaled problem data and the KKT factor, as produced by OSQP's setup (see
/// `codegen/rfr_codegen/qp.py`). All matrices are CSC with 0-based indices.
#[derive(Clone, Copy, Debug)]
pub struct QpData<'a, T> {
    /// Variables.
    pub n: usize,
    /// Constraints.
    pub m: usize,
    /// Column pointers of P̄ = c·D P D (upper triangle).
    pub p_colptr: &'a [Index],
    /// Row indices of P̄.
    pub p_rowind: &'a [Index],
    /// Values of P̄.
    pub p_val: &'a [T],
    /// Column pointers of Ā = E A D.
    pub a_colptr: &'a [Index],
    /// Row indices of Ā.
    pub a_rowind: &'a [Index],
    /// Values of Ā.
    pub a_val: &'a [T],
    /// Column pointers of L (strictly lower, permuted KKT).
    pub l_colptr: &'a [Index],
    /// Row indices of L.
    pub l_rowind: &'a [Index],
    /// Values of L.
    pub l_val: &'a [T],
    /// 1 / D of the LDLᵀ factor.
    pub l_dinv: &'a [T],
    /// Fill-reducing permutation (AMD): permuted entry j is original entry `perm[j]`.
    pub perm: &'a [Index],
    /// Variable scaling D.
    pub scale_d: &'a [T],
    /// Constraint scaling E.
    pub scale_e: &'a [T],
    /// D⁻¹.
    pub scale_dinv: &'a [T],
    /// E⁻¹.
    pub scale_einv: &'a [T],
    /// Cost scaling c.
    pub c: T,
    /// 1 / c.
    pub cinv: T,
    /// ρ per constraint.
    pub rho_vec: &'a [T],
    /// 1 / ρ per constraint.
    pub rho_inv_vec: &'a [T],
    /// Settings.
    pub settings: Settings<T>,
    /// Optional infeasibility-detection factor (module docs).
    pub detect: Option<Detect<'a, T>>,
}

/// A scalar type for which generated data exist in both precisions: picks the table of
/// its own precision (the generator emits every table in f32 and f64).
pub trait GenScalar: Real {
    /// Pick the OSQP data of this precision.
    fn pick<'a>(f32: &'a QpData<'a, f32>, f64: &'a QpData<'a, f64>) -> &'a QpData<'a, Self>;
    /// Pick the reduction tables of this precision.
    fn pick_reduction<'a>(
        f32: &'a Reduction<'a, f32>,
        f64: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, Self>;
}

impl GenScalar for f32 {
    fn pick<'a>(f32: &'a QpData<'a, f32>, _: &'a QpData<'a, f64>) -> &'a QpData<'a, f32> {
        f32
    }
    fn pick_reduction<'a>(
        f32: &'a Reduction<'a, f32>,
        _: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, f32> {
        f32
    }
}

impl GenScalar for f64 {
    fn pick<'a>(_: &'a QpData<'a, f32>, f64: &'a QpData<'a, f64>) -> &'a QpData<'a, f64> {
        f64
    }
    fn pick_reduction<'a>(
        _: &'a Reduction<'a, f32>,
        f64: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, f64> {
        f64
    }
}

/// Each entry of `x` rounded to the nearest f32 (`as`, ties to even), at compile time:
/// the generated f32 tables are derived from the f64 ones instead of emitted twice.
pub const fn f32_table<const L: usize>(x: &[f64; L]) -> [f32; L] {
    let mut out = [0.0; L];
    let mut i = 0;
    while i < L {
        out[i] = x[i] as f32;
        i += 1;
    }
    out
}
