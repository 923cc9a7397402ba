//! Madgwick gradient-descent orientation filter (IMU version).
//!
//! Madgwick (2010), "An efficient orientation filter for inertial and inertial/magnetic
//! sensor arrays", Eqs. (25)–(26): objective `f(q) = Rᵀ(q) e_z − â` and its Jacobian
//! `J`; fusion (Sec. 3.3, Eq. 33 with β): `q̇ = ½ q ⊗ (0, ω) − β ∇/‖∇‖`, `∇ = Jᵀ f`,
//! integrated with one explicit Euler step and re-normalised.
//!
//! Cannot observe yaw (no magnetometer) and has no gyro-bias estimate.

use crate::error::{check_dt, FilterError};
use linalg::{Quaternion, Real, Vector3};

/// Madgwick filter state.
#[derive(Clone, Copy, Debug)]
pub struct Madgwick<T> {
    /// Gradient step gain β (rad/s; firmware default 0.01).
    pub beta: T,
    q: Quaternion<T>,
}

impl<T: Real> Default for Madgwick<T> {
    fn default() -> Self {
        Self::new(T::from_f64(0.01))
    }
}

impl<T: Real> Madgwick<T> {
    /// Filter at identity attitude.
    pub fn new(beta: T) -> Self {
        Self {
            beta,
            q: Quaternion::identity(),
        }
    }
    /// Sets the attitude (normalised); a zero or non-finite quaternion is refused.
    pub fn set_attitude(&mut self, q: Quaternion<T>) -> Result<(), FilterError> {
        self.q = q.try_normalize().ok_or(FilterError::InvalidQuaternion)?;
        Ok(())
    }
    /// Attitude estimate (body → world).
    pub fn attitude(&self) -> Quaternion<T> {
        self.q
    }
    // ANCHOR: madgwick_update
    /// One step with gyro (rad/s) and accelerometer (direction used) over `dt`. A zero
    /// accelerometer skips the correction; non-finite input or a bad `dt` is refused.
    pub fn update(
        &mut self,
        gyro: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<(), FilterError> {
        check_dt(dt)?;
        // Non-finite input is detected where it surfaces (a refused accelerometer
        // normalisation, a non-finite new quaternion) instead of six tests per call.
        let Quaternion { w, x, y, z } = self.q;
        // acc.try_normalize() and q.try_normalize() below, with their test (norm finite
        // and above the smallest normal) as one range test of the bits: the same
        // arithmetic, eight instructions less per normalisation on the M4.
        let n = (acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt();
        let normal = n.in_open_closed(T::MIN_POSITIVE, T::MAX);
        if !normal && !acc.is_finite() {
            return Err(FilterError::NonFinite);
        }
        // The correction step −β ∇/‖∇‖ first, the gyro's ½ q ⊗ (0, ω) after it: fewer
        // values live at once (no callee-saved FPU registers on the M4).
        let mut s = [T::ZERO; 4];
        if normal {
            let a = *acc * (T::ONE / n);
            let two = T::TWO;
            // f = Rᵀ e_z − â  (Madgwick 2010, Eq. 25)
            let f1 = two * (x * z - w * y) - a[0];
            let f2 = two * (w * x + y * z) - a[1];
            let f3 = T::ONE - two * (x * x + y * y) - a[2];
            // ∇/2 = Jᵀ f / 2  (Eq. 26). The factor 2 leaves ∇/‖∇‖ unchanged and scaling
            // by 2 is exact, so every result below is bit for bit the one of the full
            // ∇ (unless an intermediate is subnormal): ‖∇‖² = 4 n2, ‖∇‖ = 2 √n2.
            let f3x2 = f3 + f3;
            let gw = x * f2 - y * f1;
            let gx = z * f1 + w * f2 - x * f3x2;
            let gy = z * f2 - w * f1 - y * f3x2;
            let gz = x * f1 + y * f2;
            let n2 = gw * gw + gx * gx + gy * gy + gz * gz;
            // ‖∇‖² > MIN_POSITIVE
            if n2 > T::MIN_POSITIVE * T::from_f64(0.25) {
                let k = self.beta / n2.sqrt();
                s = [k * gw, k * gx, k * gy, k * gz];
            }
        }
        let h = T::HALF;
        // ½ q ⊗ (0, ω)
        let dw = h * (-x * gyro[0] - y * gyro[1] - z * gyro[2]) - s[0];
        let dx = h * (w * gyro[0] + y * gyro[2] - z * gyro[1]) - s[1];
        let dy = h * (w * gyro[1] - x * gyro[2] + z * gyro[0]) - s[2];
        let dz = h * (w * gyro[2] + x * gyro[1] - y * gyro[0]) - s[3];
        let q = Quaternion::new(w + dw * dt, x + dx * dt, y + dy * dt, z + dz * dt);
        // A unit quaternion plus a bounded step cannot reach zero for dt ≤ 1 s and
        // finite rates below ~1e19 rad/s; the previous value is kept otherwise.
        // A non-finite gyro always makes the new quaternion non-finite.
        let n = q.norm();
        if n.in_open_closed(T::MIN_POSITIVE, T::MAX) {
            let k = T::ONE / n;
            self.q = Quaternion::new(q.w * k, q.x * k, q.y * k, q.z * k);
        } else if !gyro.is_finite() {
            return Err(FilterError::NonFinite);
        }
        Ok(())
    }
    // ANCHOR_END: madgwick_update
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_tilt() {
        let mut f = Madgwick::<f64>::new(0.5);
        let truth = Quaternion::from_euler(-0.25, 0.15, 0.0);
        let g = truth.inverse_rotate(&Vector3::new(0.0, 0.0, 9.81));
        for _ in 0..10000 {
            f.update(&Vector3::zeros(), &g, 0.002).unwrap();
        }
        let (r, p, _) = f.attitude().to_euler();
        assert!(
            (r + 0.25).abs() < crate::tolerances::COMPLEMENTARY_CONVERGED_RAD
                && (p - 0.15).abs() < crate::tolerances::COMPLEMENTARY_CONVERGED_RAD,
            "{r} {p}"
        );
    }

    #[test]
    fn pure_rotation_matches_exact_integration() {
        // β = 0: the filter is the gyro integrator; first-order Euler steps of a constant
        // rate agree with the exact exponential to O(dt) over the run.
        let mut f = Madgwick::<f64>::new(0.0);
        let w = Vector3::new(0.3, -0.2, 0.5);
        for _ in 0..1000 {
            f.update(&w, &Vector3::zeros(), 0.001).unwrap();
        }
        let exact = Quaternion::exp(&(w * 1.0));
        assert!(f.attitude().angle_to(&exact) < crate::tolerances::EULER_INTEGRATION_RAD);
    }
}
