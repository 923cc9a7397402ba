//! Single polynomials in ascending-power form and their derivatives.
//!
//! `p(t) = c₀ + c₁ t + … + c_{N−1} t^{N−1}`, the coefficient order of the Crazyflie's
//! `poly4d` and of the Crazyswarm CSV. Evaluation of the value and the first `K`
//! derivatives uses Horner's scheme extended to derivatives (Knuth, TAOCP vol. 2,
//! 4.6.4, "evaluation of derivatives"): `N·(K+1)` multiply-adds, no powers of `t`.

use linalg::Real;

/// A polynomial with `N` coefficients (degree `N − 1`), ascending powers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polynomial<T, const N: usize> {
    /// `coeffs[i]` multiplies `tⁱ`.
    pub coeffs: [T; N],
}

impl<T: Real, const N: usize> Default for Polynomial<T, N> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<T: Real, const N: usize> Polynomial<T, N> {
    /// The zero polynomial.
    #[inline]
    pub fn zero() -> Self {
        Self {
            coeffs: [T::ZERO; N],
        }
    }

    /// The constant polynomial `c`.
    #[inline]
    pub fn constant(c: T) -> Self {
        let mut p = Self::zero();
        if let Some(c0) = p.coeffs.first_mut() {
            *c0 = c;
        }
        p
    }

    /// Wraps ascending coefficients.
    #[inline]
    pub const fn new(coeffs: [T; N]) -> Self {
        Self { coeffs }
    }

    /// `p(t)` (Horner).
    #[inline]
    pub fn eval(&self, t: T) -> T {
        let mut acc = T::ZERO;
        for c in self.coeffs.iter().rev() {
            acc = acc * t + *c;
        }
        acc
    }

    // ANCHOR: poly_eval_derivatives
    /// `[p(t), p′(t), …, p⁽ᴷ⁻¹⁾(t)]`: the value and the first `K − 1` derivatives.
    ///
    /// Extended Horner: after the loop `b[k] = p⁽ᵏ⁾(t) / k!`; the factorials are applied
    /// at the end. `K = 5` gives position … snap.
    #[inline]
    pub fn eval_derivatives<const K: usize>(&self, t: T) -> [T; K] {
        let mut b = [T::ZERO; K];
        for c in self.coeffs.iter().rev() {
            // Downward so that b[k-1] is still the previous iteration's value.
            for k in (1..K).rev() {
                b[k] = b[k] * t + b[k - 1];
            }
            if let Some(b0) = b.first_mut() {
                *b0 = *b0 * t + *c;
            }
        }
        let mut fact = T::ONE;
        for k in 2..K {
            fact *= T::from_i32(k as i32);
            b[k] *= fact;
        }
        b
    }
    // ANCHOR_END: poly_eval_derivatives

    /// The derivative `p′`, kept at `N` coefficients (the top one becomes 0).
    pub fn derivative(&self) -> Self {
        let mut d = Self::zero();
        for i in 1..N {
            d.coeffs[i - 1] = self.coeffs[i] * T::from_i32(i as i32);
        }
        d
    }

    /// `q(t) = p(t / s)`: the same curve traversed `s` times as long
    /// (`s < 1` is faster). Coefficient `i` is divided by `sⁱ`.
    pub fn stretched(&self, s: T) -> Self {
        let inv = T::ONE / s;
        let mut f = T::ONE;
        let mut q = *self;
        for c in q.coeffs.iter_mut() {
            *c *= f;
            f *= inv;
        }
        q
    }

    /// True if every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.coeffs.iter().all(|c| c.is_finite())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::tolerances::POLY_EVAL_REL_F64 as TOL;

    #[test]
    fn horner_derivatives_match_closed_form() {
        // p(t) = 1 + 2t − 3t² + 0.5t³ + 4t⁴ − t⁵ + 0.25t⁶ + 0.1t⁷
        let c = [1.0, 2.0, -3.0, 0.5, 4.0, -1.0, 0.25, 0.1];
        let p = Polynomial::<f64, 8>::new(c);
        for &t in &[-1.3, 0.0, 0.4, 1.7] {
            let d: [f64; 5] = p.eval_derivatives(t);
            for k in 0..5 {
                // Σ_{i≥k} c_i · i!/(i−k)! · t^{i−k}
                let mut expect = 0.0;
                for (i, ci) in c.iter().enumerate().skip(k) {
                    let falling: f64 = ((i - k + 1)..=i).map(|m| m as f64).product();
                    expect += ci * falling * t.powi((i - k) as i32);
                }
                assert!(
                    (d[k] - expect).abs() <= TOL * (1.0 + expect.abs()),
                    "k={k} t={t}: {} vs {expect}",
                    d[k]
                );
            }
            assert!((d[0] - p.eval(t)).abs() <= TOL * (1.0 + d[0].abs()));
        }
    }

    #[test]
    fn derivative_polynomial_agrees_with_eval_derivatives() {
        let p = Polynomial::<f64, 8>::new([0.3, -1.0, 2.0, 0.7, -0.2, 0.05, 1.5, -0.4]);
        let dp = p.derivative();
        let d: [f64; 2] = p.eval_derivatives(0.77);
        assert!((dp.eval(0.77) - d[1]).abs() < TOL);
        assert_eq!(dp.coeffs[7], 0.0);
    }

    #[test]
    fn stretched_traverses_same_curve() {
        let p = Polynomial::<f64, 8>::new([0.3, -1.0, 2.0, 0.7, -0.2, 0.05, 1.5, -0.4]);
        let s = 0.6;
        let q = p.stretched(s);
        for &t in &[0.0, 0.2, 0.5] {
            assert!((q.eval(t * s) - p.eval(t)).abs() < crate::tolerances::TRAJ_IDENTITY_F64);
            let dq: [f64; 3] = q.eval_derivatives(t * s);
            let dp: [f64; 3] = p.eval_derivatives(t);
            assert!((dq[1] * s - dp[1]).abs() < crate::tolerances::TRAJ_IDENTITY_F64);
            assert!((dq[2] * s * s - dp[2]).abs() < crate::tolerances::TRAJ_IDENTITY_F64);
        }
    }
}
