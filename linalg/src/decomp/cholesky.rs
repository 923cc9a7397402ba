//! Cholesky `LLᵀ` of a symmetric positive-definite matrix (see the module docs of
//! [`crate::decomp`]).

use super::pivot_tolerance;
use crate::{Matrix, Real, Vector};

/// Cholesky factorisation `A = L Lᵀ` of a symmetric positive-definite matrix.
///
/// Only the upper triangle (diagonal included) of `A` is read; the lower triangle is
/// assumed to mirror it. The factor is stored as `U = Lᵀ` (upper triangular): in the
/// row-major layout the rows of `U` are the columns of `L`, so the outer-product
/// (right-looking) elimination and both triangular solves stream contiguous rows, and
/// every update of a step is independent of the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cholesky<T, const N: usize> {
    /// `U = Lᵀ`; the strict lower triangle is zero.
    u: Matrix<T, N, N>,
    /// `1 / uᵢᵢ`.
    inv_diag: [T; N],
}

impl<T: Real, const N: usize> Cholesky<T, N> {
    /// Factorises `a`; `None` if it is not numerically positive definite or not finite.
    #[inline]
    pub fn new(a: &Matrix<T, N, N>) -> Option<Self> {
        Self::from_matrix(*a)
    }

    /// Factorises `a`, reusing its storage for the factor.
    ///
    /// A pivot `lᵢᵢ²` must be finite and larger than `N·ε·aᵢᵢ`: its computation
    /// `aᵢᵢ − Σ lᵢₖ²` cancels, and for a positive-definite matrix `Σ lᵢₖ² ≤ aᵢᵢ`, so a
    /// smaller remainder is rounding noise.
    pub fn from_matrix(a: Matrix<T, N, N>) -> Option<Self> {
        let mut u = a;
        let tol = pivot_tolerance::<T, N>();
        // Holds N·ε·aᵢᵢ (the pivot thresholds) until entry i becomes 1/uᵢᵢ.
        let mut inv_diag = [T::ZERO; N];
        for i in 0..N {
            inv_diag[i] = tol * u.data[i][i];
        }
        for k in 0..N {
            let d = u.data[k][k];
            // Rejects NaN (comparison false), ±∞ and noise pivots. A non-finite
            // off-diagonal entry reaches a later pivot through the updates below.
            if !(d > inv_diag[k] && d.is_finite()) {
                return None;
            }
            let s = d.sqrt();
            let r = T::ONE / s;
            inv_diag[k] = r;
            // Row k of U right of the diagonal is the pivot row scaled by 1/uₖₖ; it is
            // also the trailing update's multiplier row, applied over whole rows:
            // fixed-length loops unroll into straight-line code, variable-length ones
            // (j ≥ i) did not (1.8× slower at 9×9), and masking the row's left part
            // cost a branch per entry (and a memset per row on the host). The entries
            // left of the diagonal that this updates (and those of the scaled row) are
            // never read: the strict lower triangle is zeroed once at the end.
            let mut row = u.data[k];
            for v in row.iter_mut() {
                *v *= r;
            }
            for i in (k + 1)..N {
                let f = row[i];
                for j in 0..N {
                    u.data[i][j] -= f * row[j];
                }
            }
            u.data[k] = row;
            u.data[k][k] = s;
        }
        for i in 0..N {
            for j in 0..N {
                if j < i {
                    u.data[i][j] = T::ZERO;
                }
            }
        }
        Some(Self { u, inv_diag })
    }

    /// The lower-triangular factor `L` (formed on demand from the stored `Lᵀ`).
    #[inline]
    pub fn l(&self) -> Matrix<T, N, N> {
        self.u.transpose()
    }

    /// The stored upper-triangular factor `U = Lᵀ` (`A = Uᵀ U`).
    #[inline]
    pub fn u(&self) -> &Matrix<T, N, N> {
        &self.u
    }

    /// Solves `L y = b` in place (forward substitution).
    #[inline]
    pub fn solve_lower_mut<const M: usize>(&self, b: &mut Matrix<T, N, M>) {
        for k in 0..N {
            for c in 0..M {
                b.data[k][c] *= self.inv_diag[k];
            }
            // Column k of L below the diagonal is row k of U right of it.
            let yk = b.data[k];
            for i in (k + 1)..N {
                let lik = self.u.data[k][i];
                for c in 0..M {
                    b.data[i][c] -= lik * yk[c];
                }
            }
        }
    }

    /// Solves `Lᵀ x = y` in place (back substitution).
    #[inline]
    pub fn solve_upper_mut<const M: usize>(&self, b: &mut Matrix<T, N, M>) {
        for i in (0..N).rev() {
            for j in (i + 1)..N {
                let uij = self.u.data[i][j];
                for c in 0..M {
                    let t = b.data[j][c];
                    b.data[i][c] -= uij * t;
                }
            }
            for c in 0..M {
                b.data[i][c] *= self.inv_diag[i];
            }
        }
    }

    /// Solves `A X = B` in place for `M` right-hand sides.
    #[inline]
    pub fn solve_mut<const M: usize>(&self, b: &mut Matrix<T, N, M>) {
        self.solve_lower_mut(b);
        self.solve_upper_mut(b);
    }

    /// Solves `A x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector<T, N>) -> Vector<T, N> {
        let mut x = *b;
        self.solve_mut(&mut x);
        x
    }

    /// Solves `A X = B` for a matrix of right-hand sides.
    #[inline]
    pub fn solve_matrix<const M: usize>(&self, b: &Matrix<T, N, M>) -> Matrix<T, N, M> {
        let mut x = *b;
        self.solve_mut(&mut x);
        x
    }

    /// `A⁻¹ = U⁻¹ U⁻ᵀ`, exactly symmetric (one triangle is mirrored).
    pub fn inverse(&self) -> Matrix<T, N, N> {
        // X = U⁻¹ (upper triangular), built bottom-up in the output:
        // x_ij = −(1/u_ii) Σ_{i<k≤j} u_ik x_kj for j > i, x_ii = 1/u_ii.
        let mut x = Matrix::<T, N, N>::zeros();
        for i in (0..N).rev() {
            let di = self.inv_diag[i];
            x.data[i][i] = di;
            for k in (i + 1)..N {
                let f = self.u.data[i][k] * di;
                let xk = x.data[k];
                for j in k..N {
                    x.data[i][j] -= f * xk[j];
                }
            }
        }
        // A⁻¹ = X Xᵀ: entry (i, j), j ≥ i, is Σ_{k ≥ j} x_ik x_jk (rows of X, contiguous),
        // computed in place in ascending (i, j): it reads x_ik for k ≥ j and rows j ≥ i,
        // none overwritten yet; x_ij is needed later only by rows < i, already done.
        for i in 0..N {
            for j in i..N {
                let mut s = T::ZERO;
                for k in j..N {
                    s += x.data[i][k] * x.data[j][k];
                }
                x.data[i][j] = s;
            }
        }
        for i in 0..N {
            for j in 0..i {
                x.data[i][j] = x.data[j][i];
            }
        }
        x
    }

    /// `det A = Π uᵢᵢ²`. May overflow to +∞ or underflow to 0 for large `N`.
    #[inline]
    pub fn determinant(&self) -> T {
        let mut p = T::ONE;
        for i in 0..N {
            p *= self.u.data[i][i];
        }
        p * p
    }

    /// `ln det A = 2 Σ ln uᵢᵢ` (no overflow; used by Gaussian log-likelihoods).
    #[inline]
    pub fn ln_determinant(&self) -> T {
        let mut s = T::ZERO;
        for i in 0..N {
            s += self.u.data[i][i].ln();
        }
        s * T::TWO
    }
}
