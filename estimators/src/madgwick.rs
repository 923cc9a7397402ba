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
        let h = T::HALF;
        // ½ q ⊗ (0, ω)
        let mut dw = h * (-x * gyro[0] - y * gyro[1] - z * gyro[2]);
        let mut dx = h * (w * gyro[0] + y * gyro[2] - z * gyro[1]);
        let mut dy = h * (w * gyro[1] - x * gyro[2] + z * gyro[0]);
        let mut dz = h * (w * gyro[2] + x * gyro[1] - y * gyro[0]);
        let a = acc.try_normalize();
        if a.is_none() && !acc.is_finite() {
            return Err(FilterError::NonFinite);
        }
        if let Some(a) = a {
            let two = T::TWO;
            let four = T::from_f64(4.0);
            // f = Rᵀ e_z − â  (Madgwick 2010, Eq. 25)
            let f1 = two * (x * z - w * y) - a[0];
            let f2 = two * (w * x + y * z) - a[1];
            let f3 = T::ONE - two * (x * x + y * y) - a[2];
            // ∇ = Jᵀ f  (Eq. 26)
            let gw = -two * y * f1 + two * x * f2;
            let gx = two * z * f1 + two * w * f2 - four * x * f3;
            let gy = -two * w * f1 + two * z * f2 - four * y * f3;
            let gz = two * x * f1 + two * y * f2;
            let n2 = gw * gw + gx * gx + gy * gy + gz * gz;
            if n2 > T::MIN_POSITIVE {
                let k = self.beta / n2.sqrt();
                dw -= k * gw;
                dx -= k * gx;
                dy -= k * gy;
                dz -= k * gz;
            }
        }
        let q = Quaternion::new(w + dw * dt, x + dx * dt, y + dy * dt, z + dz * dt);
        // A unit quaternion plus a bounded step cannot reach zero for dt ≤ 1 s and
        // finite rates below ~1e19 rad/s; normalise keeps the previous value otherwise.
        // A non-finite gyro always makes the new quaternion non-finite.
        match q.try_normalize() {
            Some(q) => self.q = q,
            None if !gyro.is_finite() => return Err(FilterError::NonFinite),
            None => {}
        }
        Ok(())
    }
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
