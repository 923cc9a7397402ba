//! `LDLᵀ` without pivoting, for symmetric quasi-definite matrices.

use super::pivot_tolerance;
use crate::{Matrix, Real, Vector};

/// `A = L D Lᵀ` without pivoting: `L` unit lower-triangular, `D` diagonal (any signs).
///
/// Only the lower triangle of `A` is read. For symmetric quasi-definite matrices (see
/// the module docs); no pivoting means no protection against element growth on general
/// indefinite matrices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ldlt<T, const N: usize> {
    /// Strictly lower part holds `L` (unit diagonal implied); the diagonal holds `D`;
    /// the strict upper triangle is zero.
    ld: Matrix<T, N, N>,
    /// `1 / dᵢ`.
    inv_d: [T; N],
}

impl<T: Real, const N: usize> Ldlt<T, N> {
    /// Factorises `a`; `None` on a (numerically) zero or non-finite pivot.
    #[inline]
    pub fn new(a: &Matrix<T, N, N>) -> Option<Self> {
        Self::from_matrix(*a)
    }

    /// Factorises `a`, reusing its storage.
    ///
    /// A pivot `dᵢ = aᵢᵢ − Σ lᵢₖ² dₖ` must be finite with
    /// `|dᵢ| > N·ε·(|aᵢᵢ| + Σ |lᵢₖ² dₖ|)`, the rounding bound of its computation.
    pub fn from_matrix(a: Matrix<T, N, N>) -> Option<Self> {
        let mut ld = a;
        let mut inv_d = [T::ZERO; N];
        let tol = pivot_tolerance::<T, N>();
        // u = row i of L·D, kept in a row-sized scratch array.
        let mut u = [T::ZERO; N];
        for i in 0..N {
            for j in 0..i {
                let mut s = ld.data[i][j];
                for k in 0..j {
                    s -= u[k] * ld.data[j][k];
                }
                u[j] = s;
                ld.data[i][j] = s * inv_d[j];
            }
            let aii = ld.data[i][i];
            let mut d = aii;
            let mut scale = aii.abs();
            for k in 0..i {
                let t = u[k] * ld.data[i][k];
                d -= t;
                scale += t.abs();
            }
            if !(d.abs() > tol * scale && d.is_finite()) {
                return None;
            }
            ld.data[i][i] = d;
            inv_d[i] = T::ONE / d;
            for j in (i + 1)..N {
                ld.data[i][j] = T::ZERO;
            }
        }
        Some(Self { ld, inv_d })
    }

    /// The unit lower-triangular factor `L` (formed on demand).
    pub fn l(&self) -> Matrix<T, N, N> {
        Matrix::from_fn(|i, j| {
            if i == j {
                T::ONE
            } else if j < i {
                self.ld.data[i][j]
            } else {
                T::ZERO
            }
        })
    }

    /// The diagonal `D`.
    #[inline]
    pub fn d(&self) -> Vector<T, N> {
        self.ld.diagonal()
    }

    /// Solves `A X = B` in place.
    pub fn solve_mut<const M: usize>(&self, b: &mut Matrix<T, N, M>) {
        // L y = b
        for i in 0..N {
            for k in 0..i {
                let lik = self.ld.data[i][k];
                for c in 0..M {
                    let t = b.data[k][c];
                    b.data[i][c] -= lik * t;
                }
            }
        }
        // D z = y
        for i in 0..N {
            for c in 0..M {
                b.data[i][c] *= self.inv_d[i];
            }
        }
        // Lᵀ x = z
        for i in (0..N).rev() {
            for k in 0..i {
                let lik = self.ld.data[i][k];
                for c in 0..M {
                    let t = b.data[i][c];
                    b.data[k][c] -= lik * t;
                }
            }
        }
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

    /// `det A = Π dᵢ`.
    #[inline]
    pub fn determinant(&self) -> T {
        let mut p = T::ONE;
        for i in 0..N {
            p *= self.ld.data[i][i];
        }
        p
    }

    /// Number of negative pivots (Sylvester: the number of negative eigenvalues of `A`).
    #[inline]
    pub fn negative_pivots(&self) -> usize {
        (0..N).filter(|&i| self.ld.data[i][i] < T::ZERO).count()
    }
}
