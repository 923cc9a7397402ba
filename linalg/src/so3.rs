//! SO(3) helpers on rotation matrices: hat, vee, exponential and logarithm maps.
//!
//! Equations: Rodrigues' formula `exp([φ]×) = I + sin θ/θ [φ]× + (1 − cos θ)/θ² [φ]×²`
//! and its inverse (Solà, Deray, Atchuthan 2018, "A micro Lie theory", Eqs. 143–145).
//! Small angles use Taylor series so that neither map divides by ~0.

use crate::{Matrix3, Real, Vector3};

// ANCHOR: so3_hat_vee
/// `[v]×`: the skew-symmetric matrix with `hat(v) · w = v × w`.
#[inline]
pub fn hat<T: Real>(v: &Vector3<T>) -> Matrix3<T> {
    let (x, y, z) = (v.data[0][0], v.data[1][0], v.data[2][0]);
    let o = T::ZERO;
    Matrix3::from_rows([[o, -z, y], [z, o, -x], [-y, x, o]])
}

/// Inverse of [`hat`]: reads the axial vector of the skew part of `m`
/// (`vee(m) = ½ (m₂₁ − m₁₂, m₀₂ − m₂₀, m₁₀ − m₀₁)`), so it is defined for any matrix.
#[inline]
pub fn vee<T: Real>(m: &Matrix3<T>) -> Vector3<T> {
    let d = &m.data;
    Vector3::new(
        (d[2][1] - d[1][2]) * T::HALF,
        (d[0][2] - d[2][0]) * T::HALF,
        (d[1][0] - d[0][1]) * T::HALF,
    )
}
// ANCHOR_END: so3_hat_vee

/// Threshold on θ² below which the series forms are used (≈ √ε in θ).
#[inline]
fn small_angle_sq<T: Real>() -> T {
    T::SQRT_EPSILON
}

// ANCHOR: so3_exp
/// Rotation matrix `exp([φ]×)` of the rotation vector `φ` (axis · angle, radians).
pub fn exp<T: Real>(phi: &Vector3<T>) -> Matrix3<T> {
    let t2 = phi.norm_squared();
    let (a, b) = if t2 < small_angle_sq() {
        // sin θ/θ ≈ 1 − θ²/6, (1 − cos θ)/θ² ≈ ½ − θ²/24
        (
            T::ONE - t2 / T::from_f64(6.0),
            T::HALF - t2 / T::from_f64(24.0),
        )
    } else {
        let t = t2.sqrt();
        let (s, c) = t.sin_cos();
        (s / t, (T::ONE - c) / t2)
    };
    let k = hat(phi);
    Matrix3::identity() + k * a + (k * k) * b
}
// ANCHOR_END: so3_exp

// ANCHOR: so3_log
/// Rotation vector `φ` with `exp([φ]×) = R`, angle in `[0, π]`.
///
/// Assumes `R` is a rotation (orthonormal, det 1); rounding that pushes the trace
/// outside [−1, 3] is clamped. Near θ = π the axis is read from the symmetric part.
pub fn log<T: Real>(r: &Matrix3<T>) -> Vector3<T> {
    let cos_t = ((r.trace() - T::ONE) * T::HALF).clamp(-T::ONE, T::ONE);
    let w = vee(r); // = sin θ · axis
    let sin_t = w.norm();
    let t = sin_t.atan2(cos_t);
    if t * t < small_angle_sq() {
        // θ/sin θ ≈ 1 + θ²/6
        return w * (T::ONE + t * t / T::from_f64(6.0));
    }
    if cos_t > T::from_f64(-0.9) {
        return w * (t / sin_t);
    }
    // Near π: R + Rᵀ = 2 cos θ I + 2 (1 − cos θ) a aᵀ. Take the largest diagonal for
    // the axis, then fix its sign with the skew part (w = sin θ · a).
    let d = &r.data;
    let one_m_c = T::ONE - cos_t;
    let mut k = 0;
    for i in 1..3 {
        if d[i][i] > d[k][k] {
            k = i;
        }
    }
    let mut a = Vector3::zeros();
    let akk = ((d[k][k] - cos_t) / one_m_c).max(T::ZERO).sqrt();
    for i in 0..3 {
        a.data[i][0] = if i == k {
            akk
        } else {
            (d[i][k] + d[k][i]) * T::HALF / (one_m_c * akk)
        };
    }
    if a.dot(&w) < T::ZERO {
        a = -a;
    }
    a.normalize() * t
}
// ANCHOR_END: so3_log

/// Projects a nearly orthonormal matrix back onto SO(3) by one Gram–Schmidt pass on its
/// columns (x, then y, z = x × y). Used after integrating rotation matrices.
pub fn orthonormalize<T: Real>(r: &Matrix3<T>) -> Matrix3<T> {
    let x = r.col(0).normalize();
    let y0 = r.col(1);
    let y = (y0 - x * x.dot(&y0)).normalize();
    let z = x.cross(&y);
    let mut out = Matrix3::zeros();
    out.set_col(0, &x);
    out.set_col(1, &y);
    out.set_col(2, &z);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_vee_roundtrip() {
        let v = Vector3::new(0.1f64, -0.2, 0.3);
        assert_eq!(vee(&hat(&v)), v);
        let w = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(hat(&v) * w, v.cross(&w));
    }

    #[test]
    fn exp_log_including_near_pi_and_zero() {
        for phi in [
            Vector3::new(0.0f64, 0.0, 0.0),
            Vector3::new(1e-9, 0.0, 0.0),
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(0.0, 0.0, core::f64::consts::PI - 1e-7),
            Vector3::new(2.0, 1.0, -1.5).normalize() * 3.1,
        ] {
            let r = exp(&phi);
            assert!((r * r.transpose() - Matrix3::identity()).amax() < 1e-12);
            let back = log(&r);
            assert!((back - phi).amax() < 1e-7, "{phi:?} -> {back:?}");
        }
    }
}
