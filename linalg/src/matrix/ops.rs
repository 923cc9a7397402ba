//! The arithmetic operators of [`Matrix`]: indexing, element-wise `+ − ×scalar ÷scalar`,
//! negation and the matrix product.

use super::Matrix;
use crate::Real;
use core::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};

// ---------- indexing ----------

impl<T, const R: usize, const C: usize> Index<(usize, usize)> for Matrix<T, R, C> {
    type Output = T;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &T {
        &self.data[i][j]
    }
}
impl<T, const R: usize, const C: usize> IndexMut<(usize, usize)> for Matrix<T, R, C> {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut T {
        &mut self.data[i][j]
    }
}
impl<T, const N: usize> Index<usize> for Matrix<T, N, 1> {
    type Output = T;
    #[inline]
    fn index(&self, i: usize) -> &T {
        &self.data[i][0]
    }
}
impl<T, const N: usize> IndexMut<usize> for Matrix<T, N, 1> {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut T {
        &mut self.data[i][0]
    }
}

// ---------- arithmetic ----------

impl<T: Real, const R: usize, const C: usize> Add for Matrix<T, R, C> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}
impl<T: Real, const R: usize, const C: usize> AddAssign for Matrix<T, R, C> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        for i in 0..R {
            for j in 0..C {
                self.data[i][j] += o.data[i][j];
            }
        }
    }
}
impl<T: Real, const R: usize, const C: usize> Sub for Matrix<T, R, C> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: Self) -> Self {
        self -= o;
        self
    }
}
impl<T: Real, const R: usize, const C: usize> SubAssign for Matrix<T, R, C> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        for i in 0..R {
            for j in 0..C {
                self.data[i][j] -= o.data[i][j];
            }
        }
    }
}
impl<T: Real, const R: usize, const C: usize> Neg for Matrix<T, R, C> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}
impl<T: Real, const R: usize, const C: usize> Mul<T> for Matrix<T, R, C> {
    type Output = Self;
    #[inline]
    fn mul(mut self, s: T) -> Self {
        self *= s;
        self
    }
}
impl<T: Real, const R: usize, const C: usize> MulAssign<T> for Matrix<T, R, C> {
    #[inline]
    fn mul_assign(&mut self, s: T) {
        for i in 0..R {
            for j in 0..C {
                self.data[i][j] *= s;
            }
        }
    }
}
impl<T: Real, const R: usize, const C: usize> Div<T> for Matrix<T, R, C> {
    type Output = Self;
    #[inline]
    fn div(mut self, s: T) -> Self {
        self /= s;
        self
    }
}
impl<T: Real, const R: usize, const C: usize> DivAssign<T> for Matrix<T, R, C> {
    #[inline]
    fn div_assign(&mut self, s: T) {
        for i in 0..R {
            for j in 0..C {
                self.data[i][j] /= s;
            }
        }
    }
}
macro_rules! scalar_lhs_mul {
    ($t:ty) => {
        impl<const R: usize, const C: usize> Mul<Matrix<$t, R, C>> for $t {
            type Output = Matrix<$t, R, C>;
            #[inline]
            fn mul(self, m: Matrix<$t, R, C>) -> Matrix<$t, R, C> {
                m * self
            }
        }
    };
}
scalar_lhs_mul!(f32);
scalar_lhs_mul!(f64);

/// Matrix product. The loop order (i, k, j) streams rows of both operands: row i of
/// the result accumulates `aᵢₖ · (row k of B)`, which vectorises along the row. Each
/// entry is still summed in ascending k, so results equal the plain dot-product order.
/// (Forming two rows at once to reuse each loaded row of B measured slower at 9×9.)
impl<T: Real, const R: usize, const K: usize, const C: usize> Mul<Matrix<T, K, C>>
    for Matrix<T, R, K>
{
    type Output = Matrix<T, R, C>;
    #[inline]
    fn mul(self, b: Matrix<T, K, C>) -> Matrix<T, R, C> {
        let mut out = Matrix::<T, R, C>::zeros();
        mul_into(&self.data, &b.data, &mut out.data);
        out
    }
}

/// `out = a · b` on raw row arrays (see the `Mul` impl for the loop order).
#[inline(always)]
pub(super) fn mul_into<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &[[T; K]; R],
    b: &[[T; C]; K],
    out: &mut [[T; C]; R],
) {
    for i in 0..R {
        let mut row = [T::ZERO; C];
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                row[j] += aik * b[k][j];
            }
        }
        out[i] = row;
    }
}

impl<T: Real, const R: usize, const K: usize, const C: usize> Mul<&Matrix<T, K, C>>
    for &Matrix<T, R, K>
{
    type Output = Matrix<T, R, C>;
    #[inline]
    fn mul(self, b: &Matrix<T, K, C>) -> Matrix<T, R, C> {
        // Straight from the references: `*self * *b` copied both operands first
        // (2 × 324 B at 9×9, ≈15 % of the product on the host).
        let mut out = Matrix::<T, R, C>::zeros();
        mul_into(&self.data, &b.data, &mut out.data);
        out
    }
}
impl<T: Real, const N: usize> MulAssign<Matrix<T, N, N>> for Matrix<T, N, N> {
    #[inline]
    fn mul_assign(&mut self, b: Matrix<T, N, N>) {
        *self = *self * b;
    }
}

impl<T: Real, const R: usize, const C: usize> From<[[T; C]; R]> for Matrix<T, R, C> {
    fn from(data: [[T; C]; R]) -> Self {
        Self { data }
    }
}
