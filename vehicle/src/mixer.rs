//! The X-layout mixer of the Crazyflie: four motor forces ↔ collective thrust and body
//! torque (motor layout in the crate docs).
//!
//! Forward map (the rigid-body wrench), with lever `l = arm/√2` and κ the yaw torque
//! per unit thrust:
//!
//! * `T  = f1 + f2 + f3 + f4`
//! * `τx = l(−f1 − f2 + f3 + f4)`, `τy = l(−f1 + f2 + f3 − f4)`, `τz = κ(−f1 + f2 − f3 + f4)`.
//!
//! Inverse (the firmware's power distribution before any clamping), with
//! `r = τx/(4l)`, `p = τy/(4l)`, `y = τz/(4κ)`:
//! `f1 = T/4 − r − p − y`, `f2 = T/4 − r + p + y`, `f3 = T/4 + r + p − y`,
//! `f4 = T/4 + r − p + y`. [`XMixer::forces`] divides as the firmware does;
//! [`InverseX::forces`] multiplies by precomputed `1/(4l)`, `1/(4κ)` (two divisions
//! fewer per call, results within an ulp or two of the dividing form). Neither clamps:
//! the saturating power distribution of the flight code is `control::power`.

use crate::cf21;
use linalg::{Real, Vector3};

/// Geometry of the X mixer: lever and torque-to-thrust ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct XMixer<T> {
    /// Per-axis lever arm `arm/√2` \[m\].
    pub lever: T,
    /// Yaw torque per unit thrust κ \[m\] (0: the yaw torque cannot be produced).
    pub kappa: T,
}

impl<T: Real> XMixer<T> {
    /// The Crazyflie 2.1 with 2.1+ propellers: lever [`cf21::LEVER`], κ
    /// [`cf21::THRUST2TORQUE`].
    pub fn crazyflie21() -> Self {
        Self {
            lever: T::from_f64(cf21::LEVER),
            kappa: T::from_f64(cf21::THRUST2TORQUE),
        }
    }

    /// Thrust \[N\] and body torque \[N·m\] of four motor forces M1..M4 \[N\] (the forward
    /// map of the module docs).
    #[inline]
    pub fn wrench(&self, f: &[T; 4]) -> (T, Vector3<T>) {
        let l = self.lever;
        (
            f[0] + f[1] + f[2] + f[3],
            Vector3::new(
                l * (-f[0] - f[1] + f[2] + f[3]),
                l * (-f[0] + f[1] + f[2] - f[3]),
                self.kappa * (-f[0] + f[1] - f[2] + f[3]),
            ),
        )
    }

    /// Motor forces M1..M4 \[N\] that produce `thrust` \[N\] and `torque` \[N·m\] exactly
    /// (the firmware's power distribution without clamping; forces may be negative or
    /// above the motor limit — callers clamp). With κ = 0 the yaw torque is ignored.
    #[inline]
    pub fn forces(&self, thrust: T, torque: &Vector3<T>) -> [T; 4] {
        let q = T::from_f64(0.25);
        let t = thrust * q;
        let r = q * torque[0] / self.lever;
        let p = q * torque[1] / self.lever;
        let y = if self.kappa > T::ZERO {
            q * torque[2] / self.kappa
        } else {
            T::ZERO
        };
        [t - r - p - y, t - r + p + y, t + r + p - y, t + r - p + y]
    }
}

impl<T: Real> Default for XMixer<T> {
    /// [`XMixer::crazyflie21`].
    fn default() -> Self {
        Self::crazyflie21()
    }
}

/// The inverse X mixer with its reciprocals precomputed: `1/(4l)` and `1/(4κ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseX<T> {
    quarter_inv_lever: T,
    quarter_inv_kappa: T,
}

impl<T: Real> InverseX<T> {
    /// From the lever `l` \[m\] and κ \[m\], both > 0 (not checked: callers validate).
    pub fn new(lever: T, kappa: T) -> Self {
        let quarter = T::from_f64(0.25);
        Self {
            quarter_inv_lever: quarter / lever,
            quarter_inv_kappa: quarter / kappa,
        }
    }

    /// Motor forces M1..M4 \[N\] for `thrust` \[N\] and `torque` \[N·m\], unclamped (module
    /// docs).
    #[inline]
    pub fn forces(&self, thrust: T, torque: &Vector3<T>) -> [T; 4] {
        let t = thrust * T::from_f64(0.25);
        let r = torque[0] * self.quarter_inv_lever;
        let p = torque[1] * self.quarter_inv_lever;
        let y = torque[2] * self.quarter_inv_kappa;
        [t - r - p - y, t - r + p + y, t + r + p - y, t + r - p + y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tolerances::*;

    /// Motor positions of the crate docs: force at (x, y) gives τ = (y f, −x f); M1 at
    /// (+l, −l) gives (−l f, −l f); its yaw reaction is −κ f.
    #[test]
    fn layout_signs() {
        let m = XMixer::<f64>::crazyflie21();
        let (t, tau) = m.wrench(&[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(t, 1.0);
        assert_eq!((tau[0], tau[1], tau[2]), (-m.lever, -m.lever, -m.kappa));
        assert!((m.lever - 0.046 / 2f64.sqrt()).abs() < F64_IDENTITY);
        let (_, tau) = m.wrench(&[0.0, 0.0, 1.0, 0.0]);
        assert_eq!((tau[0], tau[1], tau[2]), (m.lever, m.lever, -m.kappa));
    }

    #[test]
    fn inverse_round_trips() {
        let m = XMixer::<f64>::crazyflie21();
        let inv = InverseX::new(m.lever, m.kappa);
        let tau = Vector3::new(2e-3, -1.5e-3, 4e-4);
        for f in [m.forces(0.3, &tau), inv.forces(0.3, &tau)] {
            let (t, w) = m.wrench(&f);
            assert!((t - 0.3).abs() < F64_IDENTITY);
            assert!((w - tau).amax() < F64_IDENTITY * 1e-2);
        }
    }

    #[test]
    fn zero_kappa_ignores_yaw() {
        let m = XMixer {
            kappa: 0.0,
            ..XMixer::<f64>::crazyflie21()
        };
        let a = m.forces(0.3, &Vector3::new(1e-3, 0.0, 5e-3));
        let b = m.forces(0.3, &Vector3::new(1e-3, 0.0, 0.0));
        assert_eq!(a, b);
    }

    #[test]
    fn f32_matches_f64() {
        let m64 = XMixer::<f64>::crazyflie21();
        let m32 = XMixer::<f32>::crazyflie21();
        let a = m64.forces(0.3, &Vector3::new(2e-3, -1.5e-3, 4e-4));
        let b = m32.forces(0.3, &Vector3::new(2e-3, -1.5e-3, 4e-4));
        for i in 0..4 {
            assert!((a[i] - b[i] as f64).abs() < F32_VS_F64_REL * 0.3);
        }
    }
}
