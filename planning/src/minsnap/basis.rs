//! The degree-7 Bernstein basis on the normalised piece time τ = t / T ∈ [0, 1].
//!
//! Why Bernstein and not monomials in t: the decision variables become the eight
//! control points of each piece, which have the units and the size of positions (metres),
//! whatever the piece duration. The rows of the evaluation matrix are non-negative and sum
//! to one, and the snap Hessian on [0, 1] is a small, fixed, well-scaled matrix
//! (Farouki & Rajan 1988, "Algorithms for polynomials in Bernstein form", show the
//! Bernstein basis is optimally conditioned among non-negative bases). The monomial basis
//! in t has columns spanning T⁰…T⁷ and a Hilbert-like Gram matrix — in f32 the OSQP
//! iterations on it stall. Time derivatives are τ-derivatives times T⁻ʳ.
//!
//! Limits: degree is fixed to 7 (the Crazyflie `poly4d`); derivatives above 7 are zero.

use linalg::Real;

/// Polynomial degree of every piece.
pub const DEGREE: usize = 7;
/// Coefficients (control points) per piece and axis.
pub const NCOEF: usize = DEGREE + 1;

/// Binomial coefficient C(n, k) for n ≤ 14 (exact in i64).
pub(crate) const fn binom(n: usize, k: usize) -> i64 {
    if k > n {
        return 0;
    }
    let mut r: i64 = 1;
    let mut i = 0;
    while i < k {
        r = r * (n - i) as i64 / (i + 1) as i64;
        i += 1;
    }
    r
}

/// 7! / (7 − r)!, the factor of the r-th derivative of a degree-7 Bernstein form.
pub(crate) const fn falling(r: usize) -> i64 {
    let mut f: i64 = 1;
    let mut i = 0;
    while i < r && i <= DEGREE {
        f *= (DEGREE - i) as i64;
        i += 1;
    }
    f
}

fn from_i64<T: Real>(v: i64) -> T {
    T::from_f64(v as f64)
}

/// Bernstein polynomials of degree `m ≤ 7` at τ (entries `m+1..` are zero), by the
/// de Casteljau recurrence B^d_k = (1−τ) B^{d−1}_k + τ B^{d−1}_{k−1} (stable for
/// τ ∈ \[0,1\]).
pub fn bernstein<T: Real>(m: usize, tau: T) -> [T; NCOEF] {
    let mut b = [T::ZERO; NCOEF];
    b[0] = T::ONE;
    let s = T::ONE - tau;
    for d in 1..=m.min(DEGREE) {
        let mut k = d;
        while k > 0 {
            b[k] = s * b[k] + tau * b[k - 1];
            k -= 1;
        }
        b[0] = s * b[0];
    }
    b
}

/// The row `w` with dʳp/dτʳ(τ) = Σᵢ wᵢ bᵢ for control points `b` (Farouki & Rajan 1988,
/// eq. 9: the r-th derivative is 7!/(7−r)! times the degree-(7−r) form of the r-th forward
/// differences). Order > 7 gives zeros.
pub fn derivative_row<T: Real>(tau: T, r: usize) -> [T; NCOEF] {
    let mut w = [T::ZERO; NCOEF];
    if r > DEGREE {
        return w;
    }
    let m = DEGREE - r;
    let b = bernstein::<T>(m, tau);
    let f = from_i64::<T>(falling(r));
    for k in 0..=m {
        for j in 0..=r {
            let sign = if (r - j) % 2 == 0 { 1 } else { -1 };
            let c = from_i64::<T>(sign * binom(r, j));
            w[k + j] += f * c * b[k];
        }
    }
    w
}

// ANCHOR: snap_hessian
/// ∫₀¹ (d⁴p/dτ⁴)² dτ = bᵀ H b for the control points `b` of one piece (closed form):
/// H = (7!/3!)² Δ₄ᵀ G₃ Δ₄ with Δ₄ the 4th forward-difference operator and G₃ the degree-3
/// Bernstein Gram matrix, G₃\[k\]\[l\] = C(3,k) C(3,l) / (7 · C(6,k+l)) (Farouki & Rajan 1988).
/// The time-domain cost of a piece of duration T is T⁻⁷ bᵀ H b.
pub fn snap_hessian_unit<T: Real>() -> [[T; NCOEF]; NCOEF] {
    // Δ₄: 4×8, row k = the differences feeding B³_k.
    let mut d = [[0i64; NCOEF]; 4];
    for (k, row) in d.iter_mut().enumerate() {
        for j in 0..=4 {
            let sign = if (4 - j) % 2 == 0 { 1 } else { -1 };
            row[k + j] = sign * binom(4, j);
        }
    }
    let f = falling(4) as f64;
    let mut h = [[T::ZERO; NCOEF]; NCOEF];
    for i in 0..NCOEF {
        for j in 0..NCOEF {
            let mut s = 0.0f64;
            for k in 0..4 {
                for l in 0..4 {
                    let g = (binom(3, k) * binom(3, l)) as f64 / (7 * binom(6, k + l)) as f64;
                    s += (d[k][i] * d[l][j]) as f64 * g;
                }
            }
            h[i][j] = T::from_f64(f * f * s);
        }
    }
    h
}
// ANCHOR_END: snap_hessian

/// Monomial coefficients in local time t ∈ [0, T] (ascending powers, the `poly4d`
/// layout) of the Bernstein form with control points `b` on a piece of duration `dur`.
pub fn to_monomial<T: Real>(b: &[T; NCOEF], dur: T) -> [T; NCOEF] {
    // p(τ) = Σ_k b_k C(7,k) τ^k (1−τ)^{7−k} = Σ_j a_j τ^j with
    // a_j = C(7,j) Σ_{k≤j} (−1)^{j−k} C(j,k) b_k; then c_j = a_j / T^j.
    let mut c = [T::ZERO; NCOEF];
    let inv = T::ONE / dur;
    let mut scale = T::ONE;
    for j in 0..NCOEF {
        let mut s = T::ZERO;
        for k in 0..=j {
            let sign = if (j - k) % 2 == 0 { 1 } else { -1 };
            s += from_i64::<T>(sign * binom(j, k)) * b[k];
        }
        c[j] = from_i64::<T>(binom(DEGREE, j)) * s * scale;
        scale *= inv;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval_bern(b: &[f64; 8], tau: f64) -> f64 {
        let w = bernstein::<f64>(7, tau);
        (0..8).map(|i| w[i] * b[i]).sum()
    }

    #[test]
    fn derivative_rows_match_finite_differences() {
        let b = [0.3, -1.0, 2.0, 0.5, -0.7, 1.1, 0.0, 0.9];
        for r in 1..=4usize {
            for &tau in &[0.0, 0.3, 0.77, 1.0] {
                let w = derivative_row::<f64>(tau, r);
                let exact: f64 = (0..8).map(|i| w[i] * b[i]).sum();
                // r-th derivative from the (r−1)-th row by a central difference
                let h = 1e-5;
                let wm = derivative_row::<f64>(tau - h, r - 1);
                let wp = derivative_row::<f64>(tau + h, r - 1);
                let fd: f64 = (0..8).map(|i| (wp[i] - wm[i]) * b[i]).sum::<f64>() / (2.0 * h);
                assert!(
                    (exact - fd).abs() < 1e-4 * (1.0 + exact.abs()),
                    "r={r} tau={tau}"
                );
            }
        }
        // order 0 row is evaluation
        let w = derivative_row::<f64>(0.4, 0);
        let v: f64 = (0..8).map(|i| w[i] * b[i]).sum();
        assert!((v - eval_bern(&b, 0.4)).abs() < 1e-14);
    }

    #[test]
    fn hessian_matches_quadrature() {
        let b = [0.3, -1.0, 2.0, 0.5, -0.7, 1.1, 0.0, 0.9];
        let h = snap_hessian_unit::<f64>();
        let mut quad = 0.0;
        for i in 0..8 {
            for j in 0..8 {
                quad += b[i] * h[i][j] * b[j];
            }
        }
        // Gauss–Legendre would be exact; use a fine midpoint rule instead (snap² is degree 6).
        let n = 20000;
        let mut s = 0.0;
        for k in 0..n {
            let tau = (k as f64 + 0.5) / n as f64;
            let w = derivative_row::<f64>(tau, 4);
            let v: f64 = (0..8).map(|i| w[i] * b[i]).sum();
            s += v * v / n as f64;
        }
        assert!((quad - s).abs() < 1e-6 * s, "{quad} vs {s}");
    }

    #[test]
    fn monomial_conversion_evaluates_the_same() {
        let b = [0.3, -1.0, 2.0, 0.5, -0.7, 1.1, 0.0, 0.9];
        let dur = 1.7;
        let c = to_monomial(&b, dur);
        for &tau in &[0.0, 0.25, 0.6, 1.0] {
            let t: f64 = tau * dur;
            let m: f64 = (0..8).rev().fold(0.0, |acc, j| acc * t + c[j]);
            assert!((m - eval_bern(&b, tau)).abs() < 1e-12);
        }
    }
}
