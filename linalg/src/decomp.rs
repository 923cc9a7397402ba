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

use crate::{Matrix, Real, Vector};

/// `N·ε` in `T`: the relative size below which a pivot is indistinguishable from
/// rounding noise.
#[inline]
fn pivot_tolerance<T: Real, const N: usize>() -> T {
    // N ≥ 1 for any meaningful use; max(1) keeps N = 0 well-defined.
    T::from_f64(N.max(1) as f64) * T::EPSILON
}

// ---------------------------------------------------------------------------------------
// Cholesky
// ---------------------------------------------------------------------------------------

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
            u.data[k][k] = s;
            for j in (k + 1)..N {
                u.data[k][j] *= r;
            }
            for j in 0..k {
                u.data[k][j] = T::ZERO;
            }
            // Row k of U with the entries left of and on the diagonal masked to zero, so
            // the trailing update can run over whole rows: fixed-length loops unroll and
            // vectorise, variable-length ones (j ≥ i) did not (1.8× slower at 9×9).
            // Updating entries left of the diagonal is harmless: they are never read and
            // are zeroed when their row becomes the pivot row.
            // (Fixed-length masking loops: variable-length ones became memset calls.)
            let mut row = u.data[k];
            for j in 0..N {
                if j <= k {
                    row[j] = T::ZERO;
                }
            }
            for i in (k + 1)..N {
                let f = row[i];
                for j in 0..N {
                    u.data[i][j] -= f * row[j];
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

// ---------------------------------------------------------------------------------------
// LDLᵀ
// ---------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------
// LU with partial pivoting
// ---------------------------------------------------------------------------------------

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

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests: a panic is the failure report
mod tests {
    use super::*;
    use crate::{Matrix3, Vector3};

    fn spd3() -> Matrix3<f64> {
        Matrix3::from_rows([[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]])
    }

    #[test]
    fn cholesky_reconstructs_and_solves() {
        let a = spd3();
        let c = Cholesky::new(&a).unwrap();
        assert!((c.l().mul_transpose(&c.l()) - a).amax() < 1e-14);
        let b = Vector3::new(1.0, -2.0, 0.5);
        assert!((a * c.solve(&b) - b).amax() < 1e-14);
        assert!((a * c.inverse() - Matrix3::identity()).amax() < 1e-14);
        assert_eq!(c.inverse().asymmetry(), 0.0);
        assert!((c.determinant() - a.determinant()).abs() < 1e-12);
        assert!((c.ln_determinant() - a.determinant().ln()).abs() < 1e-14);
    }

    #[test]
    fn lu_pivots_and_solves() {
        // Zero leading entry: needs a row swap.
        let a = Matrix3::from_rows([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]);
        let lu = Lu::new(&a).unwrap();
        assert_eq!(lu.permutation()[0], 2);
        assert!((lu.determinant() - a.determinant()).abs() < 1e-14);
        assert!((a * a.try_inverse().unwrap() - Matrix3::identity()).amax() < 1e-14);
        let b = Vector3::new(1.0, 2.0, 3.0);
        assert!((a * lu_solve(&a, &b).unwrap() - b).amax() < 1e-14);
    }

    /// Factorising in place gives the factor of `from_matrix`, bit for bit, and the
    /// same verdict on a singular matrix.
    #[test]
    fn lu_in_place_equals_from_matrix() {
        let a = Matrix3::from_rows([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]);
        let mut f = Lu::ZEROED;
        assert!(f.factor_in_place(|m| *m = a));
        assert_eq!(Some(f), Lu::from_matrix(a));
        let singular = Matrix3::from_rows([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]);
        assert!(!f.factor_in_place(|m| *m = singular));
        assert!(Lu::from_matrix(singular).is_none());
    }

    #[test]
    fn ldlt_handles_quasi_definite() {
        // [[H, aᵀ], [a, −δ]] with H = I₂.
        let k = Matrix3::from_rows([[1.0, 0.0, 1.0], [0.0, 1.0, 2.0], [1.0, 2.0, -0.1]]);
        assert!(Cholesky::new(&k).is_none());
        let f = Ldlt::new(&k).unwrap();
        assert_eq!(f.negative_pivots(), 1);
        let b = Vector3::new(0.3, -1.0, 2.0);
        assert!((k * f.solve(&b) - b).amax() < 1e-13);
        assert!((f.determinant() - k.determinant()).abs() < 1e-13);
        let l = f.l();
        let rebuilt = l * Matrix3::from_diagonal(&f.d()) * l.transpose();
        assert!((rebuilt - k).amax() < 1e-14);
    }

    #[test]
    fn degenerate_inputs_return_none() {
        let singular = Matrix3::from_rows([[1.0f32, 2.0, 3.0], [2.0, 4.0, 6.0], [1.0, 0.0, 1.0]]);
        assert!(Lu::new(&singular).is_none());
        assert!(singular.try_inverse().is_none());
        // Positive semi-definite (rank 1): rounding noise must not pass as a pivot.
        let v = Vector3::new(1.0f32, 2.0, 3.0);
        let psd = v.outer(&v);
        assert!(Cholesky::new(&psd).is_none());
        assert!(Ldlt::new(&psd).is_none());
        let indefinite = Matrix3::from_diagonal_array([1.0f32, -1.0, 1.0]);
        assert!(Cholesky::new(&indefinite).is_none());
        assert!(Matrix3::<f32>::zeros().try_inverse().is_none());
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut m = Matrix3::<f32>::identity() * 2.0;
            m[(2, 1)] = bad;
            m[(1, 2)] = bad;
            assert!(Cholesky::new(&m).is_none(), "{bad}");
            assert!(Ldlt::new(&m).is_none(), "{bad}");
            assert!(Lu::new(&m).is_none(), "{bad}");
            let mut d = Matrix3::<f32>::identity();
            d[(0, 0)] = bad;
            assert!(Cholesky::new(&d).is_none(), "{bad}");
            assert!(Ldlt::new(&d).is_none(), "{bad}");
            assert!(Lu::new(&d).is_none(), "{bad}");
        }
        // Overflowing solution is rejected by the checked helpers.
        let tiny = Matrix3::<f32>::identity() * 1e-30;
        let b = Vector3::new(1e30f32, 0.0, 0.0);
        assert!(cholesky_solve(&tiny, &b).is_none());
        assert!(lu_solve(&tiny, &b).is_none());
    }
}
