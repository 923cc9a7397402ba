//! Dimension arithmetic: operations whose output size the compiler derives.
//!
//! Stable Rust cannot write `Matrix<T, { R1 + R2 }, C>` for generic `R1`, `R2`
//! (`generic_const_exprs` is unstable). Here a size `N` is also the type [`Const<N>`];
//! [`ToTypenum`] maps it to a `typenum` unsigned integer, whose sums, differences and
//! products are types, and [`FromTypenum`] maps the result back. The traits [`DimAdd`],
//! [`DimSub`] and [`DimMul`] chain the three steps, and an operation takes its output
//! size as one more const parameter tied to the inputs by a bound such as
//! `Const<R1>: DimAdd<Const<R2>, Output = Const<R>>`: the caller never writes `R`, the
//! compiler infers it, and a result annotated with any other size is a compile error.
//!
//! Everything is resolved during type checking: the storage is the ordinary
//! [`Matrix`], loops have const bounds, and nothing is checked at run time.
//!
//! Limits: sizes (inputs and results) up to 1024 — the bridge table ([`ToTypenum`] is
//! implemented for `Const<0>` … `Const<1024>`); a larger result is a compile error
//! (a missing `FromTypenum` implementation).

mod table;

use crate::{Matrix, Real};
use core::ops::{Add, Mul, Sub};
use typenum::Unsigned;

/// The size `N` as a type.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Const<const N: usize>;

/// A size known to the type system; implemented by [`Const<N>`] only.
pub trait DimName: Copy {
    /// The size as a value.
    const DIM: usize;
}

impl<const N: usize> DimName for Const<N> {
    const DIM: usize = N;
}

/// `Const<N>` → the `typenum` integer `N` (for `N` ≤ 1024).
pub trait ToTypenum {
    /// The `typenum` integer.
    type Typenum: Unsigned;
}

/// A `typenum` integer → `Const<N>` (for `N` ≤ 1024).
pub trait FromTypenum {
    /// The size as a [`Const`].
    type Const: DimName;
}

/// `Self + B` as a type: `<Const<2> as DimAdd<Const<3>>>::Output` is `Const<5>`.
pub trait DimAdd<B> {
    /// The sum.
    type Output: DimName;
}

impl<A: ToTypenum, B: ToTypenum> DimAdd<B> for A
where
    A::Typenum: Add<B::Typenum>,
    <A::Typenum as Add<B::Typenum>>::Output: FromTypenum,
{
    type Output = <<A::Typenum as Add<B::Typenum>>::Output as FromTypenum>::Const;
}

/// `Self − B` as a type; not implemented when `B` > `Self`.
pub trait DimSub<B> {
    /// The difference.
    type Output: DimName;
}

impl<A: ToTypenum, B: ToTypenum> DimSub<B> for A
where
    A::Typenum: Sub<B::Typenum>,
    <A::Typenum as Sub<B::Typenum>>::Output: FromTypenum,
{
    type Output = <<A::Typenum as Sub<B::Typenum>>::Output as FromTypenum>::Const;
}

/// `Self · B` as a type.
pub trait DimMul<B> {
    /// The product.
    type Output: DimName;
}

impl<A: ToTypenum, B: ToTypenum> DimMul<B> for A
where
    A::Typenum: Mul<B::Typenum>,
    <A::Typenum as Mul<B::Typenum>>::Output: FromTypenum,
{
    type Output = <<A::Typenum as Mul<B::Typenum>>::Output as FromTypenum>::Const;
}

/// `A + B` as a size type: `Sum<24, 22>` is `Const<46>`.
pub type Sum<const A: usize, const B: usize> = <Const<A> as DimAdd<Const<B>>>::Output;
/// `A − B` as a size type.
pub type Diff<const A: usize, const B: usize> = <Const<A> as DimSub<Const<B>>>::Output;
/// `A · B` as a size type.
pub type Prod<const A: usize, const B: usize> = <Const<A> as DimMul<Const<B>>>::Output;

impl<T: Real, const R: usize, const C: usize> Matrix<T, R, C> {
    /// `[self; b]`: `b`'s rows below `self`'s (`R + R2` rows, derived).
    #[inline]
    pub fn vstack<const R2: usize, const RO: usize>(&self, b: &Matrix<T, R2, C>) -> Matrix<T, RO, C>
    where
        Const<R>: DimAdd<Const<R2>, Output = Const<RO>>,
    {
        let mut out = Matrix::<T, RO, C>::zeros();
        out.data[..R].copy_from_slice(&self.data);
        out.data[R..].copy_from_slice(&b.data);
        out
    }

    /// `[self b]`: `b`'s columns right of `self`'s (`C + C2` columns, derived).
    #[inline]
    pub fn hstack<const C2: usize, const CO: usize>(&self, b: &Matrix<T, R, C2>) -> Matrix<T, R, CO>
    where
        Const<C>: DimAdd<Const<C2>, Output = Const<CO>>,
    {
        let mut out = Matrix::<T, R, CO>::zeros();
        for i in 0..R {
            out.data[i][..C].copy_from_slice(&self.data[i]);
            out.data[i][C..].copy_from_slice(&b.data[i]);
        }
        out
    }

    /// `[self 0; 0 b]` (`(R + R2) × (C + C2)`, derived).
    #[inline]
    pub fn block_diag<const R2: usize, const C2: usize, const RO: usize, const CO: usize>(
        &self,
        b: &Matrix<T, R2, C2>,
    ) -> Matrix<T, RO, CO>
    where
        Const<R>: DimAdd<Const<R2>, Output = Const<RO>>,
        Const<C>: DimAdd<Const<C2>, Output = Const<CO>>,
    {
        let mut out = Matrix::<T, RO, CO>::zeros();
        for i in 0..R {
            out.data[i][..C].copy_from_slice(&self.data[i]);
        }
        for i in 0..R2 {
            out.data[R + i][C..].copy_from_slice(&b.data[i]);
        }
        out
    }

    /// Kronecker product `self ⊗ b` (`(R · R2) × (C · C2)`, derived): block `(i, j)` is
    /// `self[(i, j)] · b`.
    #[inline]
    pub fn kron<const R2: usize, const C2: usize, const RO: usize, const CO: usize>(
        &self,
        b: &Matrix<T, R2, C2>,
    ) -> Matrix<T, RO, CO>
    where
        Const<R>: DimMul<Const<R2>, Output = Const<RO>>,
        Const<C>: DimMul<Const<C2>, Output = Const<CO>>,
    {
        let mut out = Matrix::<T, RO, CO>::zeros();
        for i in 0..R {
            for j in 0..C {
                let a = self.data[i][j];
                for k in 0..R2 {
                    for l in 0..C2 {
                        out.data[i * R2 + k][j * C2 + l] = a * b.data[k][l];
                    }
                }
            }
        }
        out
    }

    /// The first `R1` rows and the remaining `R − R1` (derived); `R1 > R` does not
    /// compile.
    #[inline]
    pub fn split_rows<const R1: usize, const R2: usize>(
        &self,
    ) -> (Matrix<T, R1, C>, Matrix<T, R2, C>)
    where
        Const<R>: DimSub<Const<R1>, Output = Const<R2>>,
    {
        let mut top = Matrix::<T, R1, C>::zeros();
        let mut bottom = Matrix::<T, R2, C>::zeros();
        top.data.copy_from_slice(&self.data[..R1]);
        bottom.data.copy_from_slice(&self.data[R1..]);
        (top, bottom)
    }

    /// The first `C1` columns and the remaining `C − C1` (derived); `C1 > C` does not
    /// compile.
    #[inline]
    pub fn split_cols<const C1: usize, const C2: usize>(
        &self,
    ) -> (Matrix<T, R, C1>, Matrix<T, R, C2>)
    where
        Const<C>: DimSub<Const<C1>, Output = Const<C2>>,
    {
        let mut left = Matrix::<T, R, C1>::zeros();
        let mut right = Matrix::<T, R, C2>::zeros();
        for i in 0..R {
            left.data[i].copy_from_slice(&self.data[i][..C1]);
            right.data[i].copy_from_slice(&self.data[i][C1..]);
        }
        (left, right)
    }

    /// The rows from `I` to the end (`R − I`, derived); `I > R` does not compile.
    #[inline]
    pub fn rows_from<const I: usize, const RO: usize>(&self) -> Matrix<T, RO, C>
    where
        Const<R>: DimSub<Const<I>, Output = Const<RO>>,
    {
        let mut out = Matrix::<T, RO, C>::zeros();
        out.data.copy_from_slice(&self.data[I..]);
        out
    }
}

impl<T: Real, const N: usize> Matrix<T, N, N> {
    /// The KKT matrix `[self Aᵀ; A 0]` of `min ½ xᵀ self x s.t. A x = b`
    /// (`(N + M)` square, derived).
    #[inline]
    pub fn kkt<const M: usize, const K: usize>(&self, a: &Matrix<T, M, N>) -> Matrix<T, K, K>
    where
        Const<N>: DimAdd<Const<M>, Output = Const<K>>,
    {
        let mut out = Matrix::<T, K, K>::zeros();
        for i in 0..N {
            out.data[i][..N].copy_from_slice(&self.data[i]);
        }
        for r in 0..M {
            out.data[N + r][..N].copy_from_slice(&a.data[r]);
            for j in 0..N {
                out.data[j][N + r] = a.data[r][j];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
