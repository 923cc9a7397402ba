//! Decompositions of square matrices of any size `N`: Cholesky `LLᵀ`, `LDLᵀ` without
//! pivoting, and LU with partial (row) pivoting; solves, inverses and determinants.
//!
//! Every factorisation returns `None` instead of a factor that would produce NaN or a
//! meaningless solution:
//!
//! * non-finite input (NaN, ±∞) anywhere in the entries that are read;
//! * a pivot that is not clearly non-zero: it must exceed `N·ε` times the scale of the
//!   entries it was computed from, i.e. be larger than the rounding error of its own
//!   computation (Golub & Van Loan 2013, "Matrix Computations", 4th ed., §4.2.7 and
//!   §3.3.2 for the error bounds this threshold follows). A matrix that fails this test
//!   is singular to working precision; its solution would have no correct digits.
//!
//! Solves with a valid factor do not check the right-hand side: a finite `b` gives a
//! finite `x` unless `‖A⁻¹‖·‖b‖` overflows. The free functions ([`cholesky_solve`],
//! [`lu_solve`]) and [`Matrix::try_inverse`] also reject non-finite results.
//!
//! Storage: each factor holds one `N×N` matrix plus `N` reciprocal pivots (the solves
//! multiply instead of divide). For 9×9 f32 that is 324 + 36 bytes; the factorisations
//! work in the factor's own storage (build it with `from_matrix` to move the input in)
//! and the solves work in the output, so no other `N×N` temporaries are made.
//!
//! Symmetric input: [`Cholesky`] reads the upper triangle, [`Ldlt`] the lower one.
//!
//! None of these routines scale or equilibrate the input; badly scaled matrices lose
//! accuracy accordingly. `Ldlt` does not pivot: it is meant for symmetric
//! quasi-definite matrices (e.g. KKT systems `[[H, Aᵀ], [A, −δI]]` with `H` positive
//! definite, Vanderbei 1995, "Symmetric quasidefinite matrices", SIAM J. Optim. 5(1)),
//! for which every symmetric permutation has an `LDLᵀ` factorisation; on other
//! indefinite matrices it may fail or be inaccurate.

mod cholesky;
mod ldlt;
mod lu;
#[cfg(test)]
mod tests;

pub use cholesky::Cholesky;
pub use ldlt::Ldlt;
pub use lu::Lu;

use crate::{Matrix, Real};

/// `N·ε` in `T`: the relative size below which a pivot is indistinguishable from
/// rounding noise.
#[inline]
fn pivot_tolerance<T: Real, const N: usize>() -> T {
    // N ≥ 1 for any meaningful use; max(1) keeps N = 0 well-defined.
    T::from_f64(N.max(1) as f64) * T::EPSILON
}

// ---------------------------------------------------------------------------------------
// Convenience
// ---------------------------------------------------------------------------------------

/// Solves `A x = b` for symmetric positive-definite `A` (upper triangle read);
/// `None` if `A` is not positive definite or the result is not finite.
#[inline]
pub fn cholesky_solve<T: Real, const N: usize, const M: usize>(
    a: &Matrix<T, N, N>,
    b: &Matrix<T, N, M>,
) -> Option<Matrix<T, N, M>> {
    let x = Cholesky::new(a)?.solve_matrix(b);
    x.is_finite().then_some(x)
}

/// Solves `A x = b` for a general `A` by LU with partial pivoting; `None` if `A` is
/// singular to working precision or the result is not finite.
#[inline]
pub fn lu_solve<T: Real, const N: usize, const M: usize>(
    a: &Matrix<T, N, N>,
    b: &Matrix<T, N, M>,
) -> Option<Matrix<T, N, M>> {
    let x = Lu::new(a)?.solve_matrix(b);
    x.is_finite().then_some(x)
}

impl<T: Real, const N: usize> Matrix<T, N, N> {
    /// Inverse by LU with partial pivoting; `None` if singular to working precision,
    /// non-finite, or if the inverse overflows.
    #[inline]
    pub fn try_inverse(&self) -> Option<Self> {
        let x = Lu::new(self)?.inverse();
        x.is_finite().then_some(x)
    }

    /// Inverse of a symmetric positive-definite matrix by Cholesky (upper triangle
    /// read); the result is exactly symmetric. `None` if not positive definite.
    #[inline]
    pub fn try_inverse_spd(&self) -> Option<Self> {
        let x = Cholesky::new(self)?.inverse();
        x.is_finite().then_some(x)
    }

    /// Cholesky factorisation, see [`Cholesky::new`].
    #[inline]
    pub fn cholesky(&self) -> Option<Cholesky<T, N>> {
        Cholesky::new(self)
    }

    /// `LDLᵀ` factorisation, see [`Ldlt::new`].
    #[inline]
    pub fn ldlt(&self) -> Option<Ldlt<T, N>> {
        Ldlt::new(self)
    }

    /// LU factorisation with partial pivoting, see [`Lu::new`].
    #[inline]
    pub fn lu(&self) -> Option<Lu<T, N>> {
        Lu::new(self)
    }
}
