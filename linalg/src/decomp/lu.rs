//! LU with partial (row) pivoting.

use super::pivot_tolerance;
use crate::{Matrix, Real, Vector};

/// `P A = L U` with partial (row) pivoting: `L` unit lower, `U` upper triangular.
///
/// Reads all of `A`. Right-looking Doolittle elimination; row swaps move whole
/// contiguous rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lu<T, const N: usize> {
    /// `L` below the diagonal (unit diagonal implied), `U` on and above it.
    lu: Matrix<T, N, N>,
    /// `1 / uᵢᵢ`.
    inv_diag: [T; N],
    /// Row `i` of `P A` is row `perm[i]` of `A`.
    perm: [usize; N],
    /// True when `P` is an odd permutation.
    odd: bool,
}

impl<T: Real, const N: usize> Lu<T, N> {
    /// Factorises `a`; `None` if it is singular to working precision or not finite.
    #[inline]
    pub fn new(a: &Matrix<T, N, N>) -> Option<Self> {
        Self::from_matrix(*a)
    }

    /// Factorises `a`, reusing its storage.
    ///
    /// A pivot must exceed `N·ε·max|aᵢⱼ|` in magnitude (the backward-error scale of
    /// Gaussian elimination, Golub & Van Loan §3.3.2); the factor must be finite.
    pub fn from_matrix(a: Matrix<T, N, N>) -> Option<Self> {
        let mut f = Self {
            lu: a,
            inv_diag: [T::ZERO; N],
            perm: [0; N],
            odd: false,
        };
        f.eliminate().then_some(f)
    }

    /// Storage to factorise into with [`Lu::factor_in_place`], all zeros (not a factor:
    /// solving with it divides by zero). A constant, so that `Box::new(Lu::ZEROED)` or a
    /// `static` holds it without an `N×N` stack temporary.
    pub const ZEROED: Self = Self {
        lu: Matrix {
            data: [[T::ZERO; N]; N],
        },
        inv_diag: [T::ZERO; N],
        perm: [0; N],
        odd: false,
    };

    /// Factorises, in this factor's own storage, the matrix that `fill` writes into it
    /// (`fill` gets it zeroed): no second `N×N` matrix is made, for factors too large
    /// for the stack (keep `self` in a `static`, a `Box` or the caller's state).
    /// Same result as [`Lu::from_matrix`]; `false` where that gives `None`, and `self`
    /// then holds no usable factor.
    pub fn factor_in_place(&mut self, fill: impl FnOnce(&mut Matrix<T, N, N>)) -> bool {
        for row in self.lu.data.iter_mut() {
            *row = [T::ZERO; N];
        }
        fill(&mut self.lu);
        self.eliminate()
    }

    /// Factorises the matrix held in `self.lu` in place (see [`Lu::from_matrix`]).
    #[inline(always)]
    fn eliminate(&mut self) -> bool {
        let lu = &mut self.lu;
        if !lu.is_finite() {
            return false;
        }
        let tol = pivot_tolerance::<T, N>() * lu.amax();
        let perm = &mut self.perm;
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        let inv_diag = &mut self.inv_diag;
        *inv_diag = [T::ZERO; N];
        let mut odd = false;
        for k in 0..N {
            let mut p = k;
            let mut best = lu.data[k][k].abs();
            for i in (k + 1)..N {
                let v = lu.data[i][k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > tol && best.is_finite()) {
                return false;
            }
            if p != k {
                lu.data.swap(k, p);
                perm.swap(k, p);
                odd = !odd;
            }
            let mut pivot_row = lu.data[k];
            let pivot = pivot_row[k];
            inv_diag[k] = T::ONE / pivot;
            // Entries up to column k masked to zero: the update then runs over whole
            // rows (fixed length, unrolled and vectorised) and leaves columns ≤ k
            // unchanged (x − f·0 = x for the finite f here).
            for j in 0..N {
                if j <= k {
                    pivot_row[j] = T::ZERO;
                }
            }
            for i in (k + 1)..N {
                // Divide (not multiply by 1/pivot): a row equal to the pivot row then
                // gets f = 1 exactly and becomes exactly zero, so duplicated rows are
                // detected as singular instead of leaving rounding-noise pivots.
                let f = lu.data[i][k] / pivot;
                for j in 0..N {
                    lu.data[i][j] -= f * pivot_row[j];
                }
                lu.data[i][k] = f;
            }
        }
        self.odd = odd;
        // Growth is bounded (≤ 2^(N−1)) but can still overflow near T::MAX.
        self.lu.is_finite()
    }

    /// The packed factors: `L` strictly below the diagonal, `U` on and above.
    #[inline]
    pub fn packed(&self) -> &Matrix<T, N, N> {
        &self.lu
    }

    /// The row permutation: row `i` of `P A` is row `permutation()[i]` of `A`.
    #[inline]
    pub fn permutation(&self) -> &[usize; N] {
        &self.perm
    }

    /// Solves `U X = Y`, `L Y = P B` in the output, row-wise.
    fn substitute<const M: usize>(&self, x: &mut Matrix<T, N, M>) {
        for i in 0..N {
            for k in 0..i {
                let lik = self.lu.data[i][k];
                for c in 0..M {
                    let t = x.data[k][c];
                    x.data[i][c] -= lik * t;
                }
            }
        }
        for i in (0..N).rev() {
            for k in (i + 1)..N {
                let uik = self.lu.data[i][k];
                for c in 0..M {
                    let t = x.data[k][c];
                    x.data[i][c] -= uik * t;
                }
            }
            for c in 0..M {
                x.data[i][c] *= self.inv_diag[i];
            }
        }
    }

    /// Solves `A X = B` for a matrix of right-hand sides.
    pub fn solve_matrix<const M: usize>(&self, b: &Matrix<T, N, M>) -> Matrix<T, N, M> {
        let mut x = Matrix::<T, N, M>::zeros();
        for i in 0..N {
            // perm entries are a permutation of 0..N, so in range.
            x.data[i] = b.data[self.perm[i]];
        }
        self.substitute(&mut x);
        x
    }

    /// Solves `A x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector<T, N>) -> Vector<T, N> {
        self.solve_matrix(b)
    }

    /// `A⁻¹` (solves against the permuted identity).
    pub fn inverse(&self) -> Matrix<T, N, N> {
        let mut x = Matrix::<T, N, N>::zeros();
        for i in 0..N {
            x.data[i][self.perm[i]] = T::ONE;
        }
        self.substitute(&mut x);
        x
    }

    /// `det A = ± Π uᵢᵢ`. May overflow or underflow for large `N`.
    #[inline]
    pub fn determinant(&self) -> T {
        let mut p = if self.odd { -T::ONE } else { T::ONE };
        for i in 0..N {
            p *= self.lu.data[i][i];
        }
        p
    }
}
