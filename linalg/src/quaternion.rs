//! Unit quaternions for attitude (Hamilton convention).
//!
//! Stored `(w, x, y, z)`; `q ⊗ p` is the Hamilton product, and a unit `q` rotates
//! body-frame vectors into the world frame: `v_w = q ⊗ v_b ⊗ q*`. With this convention
//! `d/dt q = ½ q ⊗ (0, ω_b)` (Solà 2017, "Quaternion kinematics for the error-state
//! Kalman filter", Eq. 115), integrated exactly for constant ω over dt by
//! `q ⊗ exp(ω dt)` (Eq. 230).
//!
//! Euler angles are roll–pitch–yaw about body x, y, z applied as
//! `R = Rz(yaw) Ry(pitch) Rx(roll)` (the Crazyflie's and ROS's convention).

use crate::{so3, Matrix3, Real, Vector3};
use core::ops::{Mul, MulAssign, Neg};

/// A quaternion `w + x i + y j + z k`; attitude code keeps it at unit norm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion<T> {
    /// Scalar part.
    pub w: T,
    /// i component.
    pub x: T,
    /// j component.
    pub y: T,
    /// k component.
    pub z: T,
}

impl<T: Real> Default for Quaternion<T> {
    fn default() -> Self {
        Self::identity()
    }
}

impl<T: Real> Quaternion<T> {
    /// From components `(w, x, y, z)`.
    #[inline]
    pub const fn new(w: T, x: T, y: T, z: T) -> Self {
        Self { w, x, y, z }
    }
    /// The identity rotation `(1, 0, 0, 0)`.
    #[inline]
    pub fn identity() -> Self {
        Self::new(T::ONE, T::ZERO, T::ZERO, T::ZERO)
    }
    /// From `[w, x, y, z]`.
    #[inline]
    pub fn from_array(a: [T; 4]) -> Self {
        Self::new(a[0], a[1], a[2], a[3])
    }
    /// As `[w, x, y, z]`.
    #[inline]
    pub fn to_array(&self) -> [T; 4] {
        [self.w, self.x, self.y, self.z]
    }
    /// Vector part `(x, y, z)`.
    #[inline]
    pub fn vector(&self) -> Vector3<T> {
        Vector3::new(self.x, self.y, self.z)
    }
    /// Rotation of `angle` radians about `axis`; a zero or non-finite axis gives the
    /// identity.
    pub fn from_axis_angle(axis: &Vector3<T>, angle: T) -> Self {
        match axis.try_normalize() {
            Some(a) => {
                let (s, c) = (angle * T::HALF).sin_cos();
                Self::new(c, a.x() * s, a.y() * s, a.z() * s)
            }
            None => Self::identity(),
        }
    }
    // ANCHOR: quat_exp_log
    /// Exponential map from a rotation vector `φ` (axis · angle) to a unit quaternion:
    /// `(cos(θ/2), sin(θ/2) φ/θ)`, with the Taylor series near θ = 0.
    pub fn exp(phi: &Vector3<T>) -> Self {
        let t2 = phi.norm_squared();
        let (c, k) = if t2 < T::SQRT_EPSILON {
            // cos(θ/2) ≈ 1 − θ²/8, sin(θ/2)/θ ≈ ½ − θ²/48
            (
                T::ONE - t2 / T::from_f64(8.0),
                T::HALF - t2 / T::from_f64(48.0),
            )
        } else {
            let t = t2.sqrt();
            let (s, c) = (t * T::HALF).sin_cos();
            (c, s / t)
        };
        Self::new(c, phi.x() * k, phi.y() * k, phi.z() * k).normalize()
    }
    /// Logarithm map: the rotation vector of the shortest rotation (angle ≤ π);
    /// `q` and `−q` give the same result.
    pub fn log(&self) -> Vector3<T> {
        let q = if self.w < T::ZERO { -*self } else { *self };
        let v = q.vector();
        let s = v.norm();
        if s < T::SQRT_EPSILON {
            // θ = 2 atan2(s, w) ≈ 2 s / w
            return v * (T::TWO / q.w.max(T::EPSILON));
        }
        let t = T::TWO * s.atan2(q.w);
        v * (t / s)
    }
    // ANCHOR_END: quat_exp_log
    /// Squared norm.
    #[inline]
    pub fn norm_squared(&self) -> T {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }
    /// Norm.
    #[inline]
    pub fn norm(&self) -> T {
        self.norm_squared().sqrt()
    }
    /// 4-D dot product.
    #[inline]
    pub fn dot(&self, o: &Self) -> T {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// True unless a component is NaN or ±∞.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// Unit copy; `None` for a zero, subnormal-norm or non-finite quaternion.
    #[inline]
    pub fn try_normalize(&self) -> Option<Self> {
        let n = self.norm();
        // `MIN_POSITIVE < n ≤ MAX`: finite and normal, as one integer range test.
        if n.in_open_closed(T::MIN_POSITIVE, T::MAX) {
            let k = T::ONE / n;
            Some(Self::new(self.w * k, self.x * k, self.y * k, self.z * k))
        } else {
            None
        }
    }
    /// Unit copy; a zero or non-finite quaternion becomes the identity (documented
    /// fallback — use [`Self::try_normalize`] to detect it).
    #[inline]
    pub fn normalize(&self) -> Self {
        self.try_normalize().unwrap_or_else(identity_fallback)
    }
    /// Conjugate `(w, −x, −y, −z)`: the inverse rotation of a unit quaternion.
    #[inline]
    pub fn conjugate(&self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }
    /// Multiplicative inverse `q* / |q|²`; `None` for a zero or non-finite quaternion.
    #[inline]
    pub fn try_inverse(&self) -> Option<Self> {
        let n2 = self.norm_squared();
        if n2.is_finite() && n2 > T::MIN_POSITIVE {
            let c = self.conjugate();
            let k = T::ONE / n2;
            Some(Self::new(c.w * k, c.x * k, c.y * k, c.z * k))
        } else {
            None
        }
    }
    /// Rotates a vector from body to world: `q ⊗ v ⊗ q*` for unit `q`.
    /// Uses `v + 2w (u × v) + 2 u × (u × v)` with `u` the vector part (15 mul, 15 add).
    #[inline]
    pub fn rotate(&self, v: &Vector3<T>) -> Vector3<T> {
        let u = self.vector();
        let t = u.cross(v) * T::TWO;
        *v + t * self.w + u.cross(&t)
    }
    /// Rotates a vector from world to body: `q* ⊗ v ⊗ q`.
    #[inline]
    pub fn inverse_rotate(&self, v: &Vector3<T>) -> Vector3<T> {
        self.conjugate().rotate(v)
    }
    /// Rotation matrix (body → world) of a unit quaternion.
    pub fn to_rotation_matrix(&self) -> Matrix3<T> {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        let two = T::TWO;
        let (xx, yy, zz) = (x * x, y * y, z * z);
        let (xy, xz, yz) = (x * y, x * z, y * z);
        let (wx, wy, wz) = (w * x, w * y, w * z);
        Matrix3::from_rows([
            [T::ONE - two * (yy + zz), two * (xy - wz), two * (xz + wy)],
            [two * (xy + wz), T::ONE - two * (xx + zz), two * (yz - wx)],
            [two * (xz - wy), two * (yz + wx), T::ONE - two * (xx + yy)],
        ])
    }
    /// Unit quaternion of a rotation matrix (Shepperd's method: the largest of the four
    /// squared components is computed first, so there is no cancellation). The result
    /// has `w ≥ 0`.
    pub fn from_rotation_matrix(r: &Matrix3<T>) -> Self {
        let d = &r.data;
        let tr = d[0][0] + d[1][1] + d[2][2];
        let quarter = T::from_f64(0.25);
        let q = if tr > d[0][0] && tr > d[1][1] && tr > d[2][2] {
            let s = (T::ONE + tr).max(T::ZERO).sqrt() * T::TWO; // 4w
            Self::new(
                quarter * s,
                (d[2][1] - d[1][2]) / s,
                (d[0][2] - d[2][0]) / s,
                (d[1][0] - d[0][1]) / s,
            )
        } else if d[0][0] > d[1][1] && d[0][0] > d[2][2] {
            let s = (T::ONE + d[0][0] - d[1][1] - d[2][2]).max(T::ZERO).sqrt() * T::TWO; // 4x
            Self::new(
                (d[2][1] - d[1][2]) / s,
                quarter * s,
                (d[0][1] + d[1][0]) / s,
                (d[0][2] + d[2][0]) / s,
            )
        } else if d[1][1] > d[2][2] {
            let s = (T::ONE + d[1][1] - d[0][0] - d[2][2]).max(T::ZERO).sqrt() * T::TWO; // 4y
            Self::new(
                (d[0][2] - d[2][0]) / s,
                (d[0][1] + d[1][0]) / s,
                quarter * s,
                (d[1][2] + d[2][1]) / s,
            )
        } else {
            let s = (T::ONE + d[2][2] - d[0][0] - d[1][1]).max(T::ZERO).sqrt() * T::TWO; // 4z
            Self::new(
                (d[1][0] - d[0][1]) / s,
                (d[0][2] + d[2][0]) / s,
                (d[1][2] + d[2][1]) / s,
                quarter * s,
            )
        };
        let q = q.normalize();
        if q.w < T::ZERO {
            -q
        } else {
            q
        }
    }
    /// Integrates a constant body angular velocity `omega` (rad/s) over `dt` (s) exactly:
    /// `q ⊗ exp(ω dt)`, then re-normalises.
    #[inline]
    pub fn integrate(&self, omega: &Vector3<T>, dt: T) -> Self {
        (*self * Self::exp(&(*omega * dt))).normalize()
    }
    /// Roll–pitch–yaw `(φ, θ, ψ)` with `R = Rz(ψ) Ry(θ) Rx(φ)`.
    pub fn from_euler(roll: T, pitch: T, yaw: T) -> Self {
        let (sr, cr) = (roll * T::HALF).sin_cos();
        let (sp, cp) = (pitch * T::HALF).sin_cos();
        let (sy, cy) = (yaw * T::HALF).sin_cos();
        Self::new(
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        )
    }
    /// Roll–pitch–yaw of a unit quaternion; pitch in [−π/2, π/2] (its sine is clamped,
    /// so rounding near gimbal lock cannot produce NaN).
    pub fn to_euler(&self) -> (T, T, T) {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        let roll = (T::TWO * (w * x + y * z)).atan2(T::ONE - T::TWO * (x * x + y * y));
        let pitch = (T::TWO * (w * y - z * x)).clamp(-T::ONE, T::ONE).asin();
        let yaw = (T::TWO * (w * z + x * y)).atan2(T::ONE - T::TWO * (y * y + z * z));
        (roll, pitch, yaw)
    }
    /// Spherical linear interpolation along the shortest arc, `t ∈ [0, 1]`
    /// (Shoemake 1985, "Animating rotation with quaternion curves", SIGGRAPH).
    ///
    /// The angle Ω between the 4-vectors is `2 atan2(|b − a|, |b + a|)`, accurate at
    /// every angle (an `acos` of the dot product loses half the digits near Ω = 0).
    /// For Ω² < ε the weights `sin(tΩ)/sin Ω` equal `t` to rounding and are replaced
    /// by it. Inputs are assumed unit; the result is re-normalised.
    pub fn slerp(&self, other: &Self, t: T) -> Self {
        let o = if self.dot(other) < T::ZERO {
            -*other
        } else {
            *other
        };
        let diff = Self::new(o.w - self.w, o.x - self.x, o.y - self.y, o.z - self.z);
        let sum = Self::new(o.w + self.w, o.x + self.x, o.y + self.y, o.z + self.z);
        let omega = T::TWO * diff.norm().atan2(sum.norm());
        let (a, b) = if omega * omega < T::EPSILON {
            (T::ONE - t, t)
        } else {
            let s = omega.sin();
            (((T::ONE - t) * omega).sin() / s, (t * omega).sin() / s)
        };
        Self::new(
            self.w * a + o.w * b,
            self.x * a + o.x * b,
            self.y * a + o.y * b,
            self.z * a + o.z * b,
        )
        .normalize()
    }
    /// Rotation angle between two attitudes in [0, π] (q and −q are the same attitude).
    ///
    /// Computed as `2 atan2(|v|, |w|)` of the relative rotation `q* ⊗ p`, which keeps full
    /// relative precision for tiny angles (an `acos` of the dot product reads 0 below
    /// ≈ 1e-8 rad in f64 and ≈ 5e-4 rad in f32).
    pub fn angle_to(&self, other: &Self) -> T {
        let d = self.conjugate() * *other;
        T::TWO * d.vector().norm().atan2(d.w.abs())
    }
    /// Rotation vector of the rotation matrix exp map, for symmetry with [`so3::log`].
    pub fn to_rotation_vector(&self) -> Vector3<T> {
        self.log()
    }
    /// Quaternion from a rotation vector via the matrix exponential (for tests).
    pub fn from_rotation_vector(phi: &Vector3<T>) -> Self {
        let _ = so3::hat(phi);
        Self::exp(phi)
    }
}

impl<T: Real> Mul for Quaternion<T> {
    type Output = Self;
    /// Hamilton product.
    #[inline]
    fn mul(self, q: Self) -> Self {
        let p = self;
        Self::new(
            p.w * q.w - p.x * q.x - p.y * q.y - p.z * q.z,
            p.w * q.x + p.x * q.w + p.y * q.z - p.z * q.y,
            p.w * q.y - p.x * q.z + p.y * q.w + p.z * q.x,
            p.w * q.z + p.x * q.y - p.y * q.x + p.z * q.w,
        )
    }
}
impl<T: Real> MulAssign for Quaternion<T> {
    #[inline]
    fn mul_assign(&mut self, q: Self) {
        *self = *self * q;
    }
}
impl<T: Real> Neg for Quaternion<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.w, -self.x, -self.y, -self.z)
    }
}
impl<T: Real> Mul<Vector3<T>> for Quaternion<T> {
    type Output = Vector3<T>;
    /// Rotates the vector (same as [`Quaternion::rotate`]).
    #[inline]
    fn mul(self, v: Vector3<T>) -> Vector3<T> {
        self.rotate(&v)
    }
}

/// The identity as [`Quaternion::normalize`]'s fallback, out of line: inlined, the
/// optimiser set the result registers to the identity before every normalisation's
/// test (six moves on the common path).
#[cold]
#[inline(never)]
fn identity_fallback<T: Real>() -> Quaternion<T> {
    Quaternion::identity()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_matches_matrix() {
        let a = Quaternion::from_euler(0.1f64, -0.4, 2.0);
        let b = Quaternion::from_euler(-1.0f64, 0.3, 0.2);
        let m = (a * b).to_rotation_matrix() - a.to_rotation_matrix() * b.to_rotation_matrix();
        assert!(m.amax() < 1e-12);
        let v = Vector3::new(0.3, -2.0, 1.0);
        assert!((a.rotate(&v) - a.to_rotation_matrix() * v).amax() < 1e-12);
    }

    #[test]
    fn euler_roundtrip_and_convention() {
        let (r, p, y) = (0.2f64, -0.3, 1.2);
        let q = Quaternion::from_euler(r, p, y);
        let (r2, p2, y2) = q.to_euler();
        assert!((r - r2).abs() < 1e-12 && (p - p2).abs() < 1e-12 && (y - y2).abs() < 1e-12);
        // Pure yaw of 90° turns body x into world y.
        let q = Quaternion::from_euler(0.0f64, 0.0, core::f64::consts::FRAC_PI_2);
        let v = q.rotate(&Vector3::new(1.0, 0.0, 0.0));
        assert!((v - Vector3::new(0.0, 1.0, 0.0)).amax() < 1e-12);
    }

    #[test]
    fn angle_to_resolves_tiny_angles() {
        let a = Quaternion::from_euler(0.3f64, -0.2, 1.0);
        for angle in [1e-10, 1e-6, 0.5, 3.0] {
            let b = a * Quaternion::from_axis_angle(&Vector3::new(1.0, 2.0, -1.0), angle);
            assert!(
                (a.angle_to(&b) - angle).abs() <= 1e-9 * angle.max(1e-3),
                "{angle}"
            );
            assert!((a.angle_to(&-b) - angle).abs() <= 1e-9 * angle.max(1e-3));
        }
        let a32 = Quaternion::<f32>::identity();
        let b32 = Quaternion::from_axis_angle(&Vector3::new(0.0, 0.0, 1.0), 1e-5f32);
        assert!((a32.angle_to(&b32) - 1e-5).abs() < 1e-9);
    }

    #[test]
    fn degenerate_inputs_are_defined() {
        let z = Quaternion::new(0.0f32, 0.0, 0.0, 0.0);
        assert_eq!(z.normalize(), Quaternion::identity());
        assert!(z.try_inverse().is_none());
        let n = Quaternion::new(f32::NAN, 0.0, 0.0, 0.0);
        assert!(n.try_normalize().is_none());
    }
}
