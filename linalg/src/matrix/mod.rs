//! Fixed-size matrices and vectors over const generics.
//!
//! Storage is **row-major**: `Matrix<T, R, C>` holds `[[T; C]; R]`, so `m[(i, j)]` is
//! `data[i][j]` and a row is contiguous. A vector is a one-column matrix
//! ([`Vector<T, N>`] = `Matrix<T, N, 1>`) and also indexes with one `usize`.
//!
//! All loops have compile-time bounds; LLVM unrolls the small ones. Indexing with
//! run-time indices panics when out of range, like arrays: library code indexes only
//! with loop counters bounded by the const dimensions.

mod ops;
use ops::mul_into;
#[cfg(test)]
mod tests;

use crate::Real;

// ANCHOR: matrix_type
/// An `R`×`C` matrix stored row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrix<T, const R: usize, const C: usize> {
    /// Rows of the matrix: `data[i][j]` is row `i`, column `j`.
    pub data: [[T; C]; R],
}
// ANCHOR_END: matrix_type

/// A column vector of `N` entries.
pub type Vector<T, const N: usize> = Matrix<T, N, 1>;
/// 2-vector.
pub type Vector2<T> = Vector<T, 2>;
/// 3-vector.
pub type Vector3<T> = Vector<T, 3>;
/// 4-vector.
pub type Vector4<T> = Vector<T, 4>;
/// 6-vector.
pub type Vector6<T> = Vector<T, 6>;
/// 9-vector.
pub type Vector9<T> = Vector<T, 9>;
/// 2×2 matrix.
pub type Matrix2<T> = Matrix<T, 2, 2>;
/// 3×3 matrix.
pub type Matrix3<T> = Matrix<T, 3, 3>;
/// 4×4 matrix.
pub type Matrix4<T> = Matrix<T, 4, 4>;
/// 6×6 matrix.
pub type Matrix6<T> = Matrix<T, 6, 6>;
/// 9×9 matrix.
pub type Matrix9<T> = Matrix<T, 9, 9>;

impl<T: Real, const R: usize, const C: usize> Default for Matrix<T, R, C> {
    fn default() -> Self {
        Self::zeros()
    }
}

impl<T: Real, const R: usize, const C: usize> Matrix<T, R, C> {
    /// Number of rows.
    pub const ROWS: usize = R;
    /// Number of columns.
    pub const COLS: usize = C;

    /// All zeros.
    #[inline]
    pub fn zeros() -> Self {
        Self {
            data: [[T::ZERO; C]; R],
        }
    }
    /// Every entry equal to `v`.
    #[inline]
    pub fn repeat(v: T) -> Self {
        Self { data: [[v; C]; R] }
    }
    /// From rows: `from_rows([[a, b], [c, d]])`.
    #[inline]
    pub const fn from_rows(data: [[T; C]; R]) -> Self {
        Self { data }
    }
    /// From columns: `cols[j][i]` becomes entry `(i, j)`.
    #[inline]
    pub fn from_cols(cols: [[T; R]; C]) -> Self {
        Self::from_fn(|i, j| cols[j][i])
    }
    /// Entry `(i, j)` = `f(i, j)`.
    #[inline]
    pub fn from_fn(mut f: impl FnMut(usize, usize) -> T) -> Self {
        let mut m = Self::zeros();
        for i in 0..R {
            for j in 0..C {
                m.data[i][j] = f(i, j);
            }
        }
        m
    }
    /// Builds from row-major slice data; `None` if the length is not `R·C`.
    pub fn from_row_slice(s: &[T]) -> Option<Self> {
        if s.len() != R * C {
            return None;
        }
        Some(Self::from_fn(|i, j| s[i * C + j]))
    }
    /// Entry `(i, j)`, `None` when out of range.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> Option<T> {
        self.data.get(i).and_then(|r| r.get(j)).copied()
    }
    /// Row `i` as an array.
    #[inline]
    pub fn row(&self, i: usize) -> [T; C] {
        self.data[i]
    }
    /// Column `j` as a vector.
    #[inline]
    pub fn col(&self, j: usize) -> Vector<T, R> {
        Vector::from_fn(|i, _| self.data[i][j])
    }
    /// Replaces column `j`.
    #[inline]
    pub fn set_col(&mut self, j: usize, v: &Vector<T, R>) {
        for i in 0..R {
            self.data[i][j] = v.data[i][0];
        }
    }
    /// Replaces row `i`.
    #[inline]
    pub fn set_row(&mut self, i: usize, r: [T; C]) {
        self.data[i] = r;
    }
    /// Transpose.
    #[inline]
    pub fn transpose(&self) -> Matrix<T, C, R> {
        Matrix::from_fn(|i, j| self.data[j][i])
    }
    /// Entry-wise map.
    #[inline]
    pub fn map(&self, mut f: impl FnMut(T) -> T) -> Self {
        Self::from_fn(|i, j| f(self.data[i][j]))
    }
    /// Entry-wise combination of two matrices.
    #[inline]
    pub fn zip_map(&self, o: &Self, mut f: impl FnMut(T, T) -> T) -> Self {
        Self::from_fn(|i, j| f(self.data[i][j], o.data[i][j]))
    }
    /// Entry-wise (Hadamard) product.
    #[inline]
    pub fn component_mul(&self, o: &Self) -> Self {
        self.zip_map(o, |a, b| a * b)
    }
    /// Frobenius inner product Σ aᵢⱼ bᵢⱼ (the dot product for vectors).
    #[inline]
    pub fn dot(&self, o: &Self) -> T {
        let mut s = T::ZERO;
        for i in 0..R {
            for j in 0..C {
                s += self.data[i][j] * o.data[i][j];
            }
        }
        s
    }
    /// Squared Frobenius / Euclidean norm.
    #[inline]
    pub fn norm_squared(&self) -> T {
        self.dot(self)
    }
    /// Frobenius / Euclidean norm.
    #[inline]
    pub fn norm(&self) -> T {
        self.norm_squared().sqrt()
    }
    /// Largest absolute entry.
    #[inline]
    pub fn amax(&self) -> T {
        let mut m = T::ZERO;
        for i in 0..R {
            for j in 0..C {
                m = m.max(self.data[i][j].abs());
            }
        }
        m
    }
    /// Unit-norm copy. A zero, subnormal-norm or non-finite input returns `None`.
    #[inline]
    pub fn try_normalize(&self) -> Option<Self> {
        let n = self.norm();
        if n.is_finite() && n > T::MIN_POSITIVE {
            Some(*self * (T::ONE / n))
        } else {
            None
        }
    }
    /// Unit-norm copy; a zero or non-finite input returns the input unchanged
    /// (documented fallback: never NaN from a zero vector).
    #[inline]
    pub fn normalize(&self) -> Self {
        self.try_normalize().unwrap_or(*self)
    }
    /// True when every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.data.iter().all(|r| r.iter().all(|x| x.is_finite()))
    }
    /// Sum of all entries.
    #[inline]
    pub fn sum(&self) -> T {
        let mut s = T::ZERO;
        for i in 0..R {
            for j in 0..C {
                s += self.data[i][j];
            }
        }
        s
    }
    /// Reads the `BR`×`BC` block whose top-left corner is `(I, J)`; bounds are checked
    /// at compile time.
    #[inline]
    pub fn fixed_view<const BR: usize, const BC: usize, const I: usize, const J: usize>(
        &self,
    ) -> Matrix<T, BR, BC> {
        const { assert!(I + BR <= R && J + BC <= C, "block out of range") };
        Matrix::from_fn(|i, j| self.data[I + i][J + j])
    }
    /// Writes the `BR`×`BC` block `b` at `(I, J)`; bounds are checked at compile time.
    #[inline]
    pub fn set_fixed_view<const BR: usize, const BC: usize, const I: usize, const J: usize>(
        &mut self,
        b: &Matrix<T, BR, BC>,
    ) {
        const { assert!(I + BR <= R && J + BC <= C, "block out of range") };
        for i in 0..BR {
            for j in 0..BC {
                self.data[I + i][J + j] = b.data[i][j];
            }
        }
    }
    /// `self · Bᵀ` without forming the transpose.
    #[inline]
    pub fn mul_transpose<const K: usize>(&self, b: &Matrix<T, K, C>) -> Matrix<T, R, K> {
        let mut out = Matrix::<T, R, K>::zeros();
        for i in 0..R {
            for k in 0..K {
                let mut s = T::ZERO;
                for j in 0..C {
                    s += self.data[i][j] * b.data[k][j];
                }
                out.data[i][k] = s;
            }
        }
        out
    }
    /// `selfᵀ · B` without forming the transpose.
    #[inline]
    pub fn transpose_mul<const K: usize>(&self, b: &Matrix<T, R, K>) -> Matrix<T, C, K> {
        let mut out = Matrix::<T, C, K>::zeros();
        for r in 0..R {
            for i in 0..C {
                let a = self.data[r][i];
                for k in 0..K {
                    out.data[i][k] += a * b.data[r][k];
                }
            }
        }
        out
    }
    /// `selfᵀ · v` for a vector `v`.
    #[inline]
    pub fn tr_mul_vec(&self, v: &Vector<T, R>) -> Vector<T, C> {
        self.transpose_mul(v)
    }
    /// `A P Aᵀ` for a symmetric `P` (`self` = A); the result is exactly symmetric
    /// (the lower triangle is mirrored from the upper). Computed as `(A P) (Aᵀ)` with
    /// two row-streaming products (faster than the half-as-many scalar dot products of
    /// the upper triangle, which do not vectorise); uses two `R×C`/`C×R` temporaries.
    #[inline]
    pub fn sandwich(&self, p: &Matrix<T, C, C>) -> Matrix<T, R, R> {
        // References into mul_into: no by-value copies of the operands on the stack.
        let mut ap = Matrix::<T, R, C>::zeros();
        mul_into(&self.data, &p.data, &mut ap.data);
        let at = self.transpose();
        let mut out = Matrix::<T, R, R>::zeros();
        mul_into(&ap.data, &at.data, &mut out.data);
        for i in 0..R {
            for k in 0..i {
                out.data[i][k] = out.data[k][i];
            }
        }
        out
    }

    /// `out = A P Aᵀ` for a symmetric `P`, for small stacks: one row of `A P` at a time
    /// (a `C`-entry scratch row) and dot products for the upper triangle, mirrored.
    /// Same result bound as [`Self::sandwich`] but no `R×C` temporaries: at 9×9 f32 a
    /// 264 B stack frame instead of 1240 B on the Cortex-M4F, and slower on the host
    /// (both measured in BENCHMARKS.md).
    pub fn sandwich_into(&self, p: &Matrix<T, C, C>, out: &mut Matrix<T, R, R>) {
        for i in 0..R {
            let mut t = [T::ZERO; C];
            for k in 0..C {
                let aik = self.data[i][k];
                for j in 0..C {
                    t[j] += aik * p.data[k][j];
                }
            }
            for k in i..R {
                let mut s = T::ZERO;
                for j in 0..C {
                    s += t[j] * self.data[k][j];
                }
                out.data[i][k] = s;
            }
        }
        for i in 0..R {
            for k in 0..i {
                out.data[i][k] = out.data[k][i];
            }
        }
    }
}

impl<T: Real, const N: usize> Matrix<T, N, N> {
    /// Identity.
    #[inline]
    pub fn identity() -> Self {
        Self::from_fn(|i, j| if i == j { T::ONE } else { T::ZERO })
    }
    /// Diagonal matrix from a vector.
    #[inline]
    pub fn from_diagonal(d: &Vector<T, N>) -> Self {
        Self::from_fn(|i, j| if i == j { d.data[i][0] } else { T::ZERO })
    }
    /// Diagonal matrix from an array.
    #[inline]
    pub fn from_diagonal_array(d: [T; N]) -> Self {
        Self::from_fn(|i, j| if i == j { d[i] } else { T::ZERO })
    }
    /// The diagonal as a vector.
    #[inline]
    pub fn diagonal(&self) -> Vector<T, N> {
        Vector::from_fn(|i, _| self.data[i][i])
    }
    /// Trace.
    #[inline]
    pub fn trace(&self) -> T {
        let mut s = T::ZERO;
        for i in 0..N {
            s += self.data[i][i];
        }
        s
    }
    /// `(A + Aᵀ) / 2`.
    #[inline]
    pub fn symmetrize(&self) -> Self {
        Self::from_fn(|i, j| (self.data[i][j] + self.data[j][i]) * T::HALF)
    }
    /// Symmetrizes in place.
    #[inline]
    pub fn symmetrize_mut(&mut self) {
        for i in 0..N {
            for j in (i + 1)..N {
                let m = (self.data[i][j] + self.data[j][i]) * T::HALF;
                self.data[i][j] = m;
                self.data[j][i] = m;
            }
        }
    }
    /// Quadratic form `xᵀ A x`.
    #[inline]
    pub fn quadratic_form(&self, x: &Vector<T, N>) -> T {
        let mut s = T::ZERO;
        for i in 0..N {
            let mut r = T::ZERO;
            for j in 0..N {
                r += self.data[i][j] * x.data[j][0];
            }
            s += x.data[i][0] * r;
        }
        s
    }
    /// Largest absolute asymmetry `max |aᵢⱼ − aⱼᵢ|`.
    pub fn asymmetry(&self) -> T {
        let mut m = T::ZERO;
        for i in 0..N {
            for j in 0..N {
                m = m.max((self.data[i][j] - self.data[j][i]).abs());
            }
        }
        m
    }
}

impl<T: Real, const N: usize> Vector<T, N> {
    /// From an array of entries.
    #[inline]
    pub const fn from_array(a: [T; N]) -> Self {
        // A column vector's rows are one-element arrays.
        let mut data = [[a[0]; 1]; N];
        let mut i = 0;
        while i < N {
            data[i] = [a[i]];
            i += 1;
        }
        Self { data }
    }
    /// Entries as an array.
    #[inline]
    pub fn to_array(&self) -> [T; N] {
        let mut a = [T::ZERO; N];
        for i in 0..N {
            a[i] = self.data[i][0];
        }
        a
    }
    /// Outer product `self · oᵀ`.
    #[inline]
    pub fn outer<const M: usize>(&self, o: &Vector<T, M>) -> Matrix<T, N, M> {
        Matrix::from_fn(|i, j| self.data[i][0] * o.data[j][0])
    }
    /// Unit basis vector `eₖ` (all zeros when `k ≥ N`).
    #[inline]
    pub fn unit(k: usize) -> Self {
        Self::from_fn(|i, _| if i == k { T::ONE } else { T::ZERO })
    }
    /// Reads the `M` entries starting at `I`; bounds checked at compile time.
    #[inline]
    pub fn fixed_rows<const M: usize, const I: usize>(&self) -> Vector<T, M> {
        self.fixed_view::<M, 1, I, 0>()
    }
    /// Writes `M` entries starting at `I`; bounds checked at compile time.
    #[inline]
    pub fn set_fixed_rows<const M: usize, const I: usize>(&mut self, v: &Vector<T, M>) {
        self.set_fixed_view::<M, 1, I, 0>(v)
    }
}

impl<T: Real> Vector<T, 2> {
    /// `[x, y]`.
    #[inline]
    pub const fn new(x: T, y: T) -> Self {
        Self { data: [[x], [y]] }
    }
}

impl<T: Real> Vector<T, 3> {
    /// `[x, y, z]`.
    #[inline]
    pub const fn new(x: T, y: T, z: T) -> Self {
        Self {
            data: [[x], [y], [z]],
        }
    }
    /// First entry.
    #[inline]
    pub fn x(&self) -> T {
        self.data[0][0]
    }
    /// Second entry.
    #[inline]
    pub fn y(&self) -> T {
        self.data[1][0]
    }
    /// Third entry.
    #[inline]
    pub fn z(&self) -> T {
        self.data[2][0]
    }
    /// Cross product.
    #[inline]
    pub fn cross(&self, o: &Self) -> Self {
        let (a, b) = (&self.data, &o.data);
        Self::new(
            a[1][0] * b[2][0] - a[2][0] * b[1][0],
            a[2][0] * b[0][0] - a[0][0] * b[2][0],
            a[0][0] * b[1][0] - a[1][0] * b[0][0],
        )
    }
    /// The skew-symmetric matrix `[v]×` with `[v]× w = v × w` (SO(3) hat).
    #[inline]
    pub fn hat(&self) -> Matrix3<T> {
        crate::so3::hat(self)
    }
}

impl<T: Real> Vector<T, 4> {
    /// `[a, b, c, d]`.
    #[inline]
    pub const fn new(a: T, b: T, c: T, d: T) -> Self {
        Self {
            data: [[a], [b], [c], [d]],
        }
    }
}

impl<T: Real> Matrix3<T> {
    /// Determinant.
    #[inline]
    pub fn determinant(&self) -> T {
        let m = &self.data;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }
}

impl<T: Real> Matrix2<T> {
    /// Determinant.
    #[inline]
    pub fn determinant(&self) -> T {
        self.data[0][0] * self.data[1][1] - self.data[0][1] * self.data[1][0]
    }
}
