//! Mahony explicit complementary filter with gyro-bias integral.
//!
//! Mahony, Hamel, Pflimlin (2008), "Nonlinear complementary filters on the special
//! orthogonal group", IEEE TAC 53(5), Eq. (32) (explicit complementary filter with bias
//! correction), with the gravity direction as the only reference vector:
//! `e = â × v̂` (`â` measured, `v̂ = Rᵀ e_z` predicted direction of the specific force in
//! the body), `b ← b + k_I e dt`, `ω = ω_gyro + b + k_P e`, `q ← q ⊗ exp(ω dt)` (as a
//! renormalised first-order step).
//! Gains are given as the Crazyflie firmware's `twoKp`, `twoKi` (`k_P = twoKp / 2`).
//!
//! Cannot observe yaw (no magnetometer): yaw is integrated gyro. Linear acceleration is
//! taken as gravity, so attitude is biased during sustained acceleration.

use crate::error::{check_dt, FilterError};
use linalg::{Quaternion, Real, Vector3};

/// Mahony filter state.
#[derive(Clone, Copy, Debug)]
pub struct Mahony<T> {
    /// Proportional gain ×2 (firmware `twoKp`, default 0.8).
    pub two_kp: T,
    /// Integral gain ×2 (firmware `twoKi`, default 0.002).
    pub two_ki: T,
    q: Quaternion<T>,
    integral: Vector3<T>,
}

impl<T: Real> Default for Mahony<T> {
    fn default() -> Self {
        Self::new(T::from_f64(0.8), T::from_f64(0.002))
    }
}

impl<T: Real> Mahony<T> {
    /// Filter at identity attitude with the given gains.
    pub fn new(two_kp: T, two_ki: T) -> Self {
        Self {
            two_kp,
            two_ki,
            q: Quaternion::identity(),
            integral: Vector3::zeros(),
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
    /// Integral (gyro-bias correction) term, rad/s.
    pub fn integral(&self) -> Vector3<T> {
        self.integral
    }
    // ANCHOR: mahony_update
    /// One step with gyro (rad/s) and accelerometer (any unit, direction used) over `dt`.
    /// A zero accelerometer vector skips the correction (free fall); non-finite input or
    /// a bad `dt` is refused and leaves the state unchanged.
    ///
    /// The attitude is integrated as `q + ½ dt q ⊗ (0, ω)` renormalised (the Crazyflie
    /// firmware's `sensfusion6UpdateQ`, without its approximate inverse square root):
    /// against the exponential map the turned angle is short by |ω dt|³/12 per step,
    /// below f32 rounding at the filter's rates. Non-finite input is detected from
    /// the result (a NaN or infinity in the gyro, the gains' product or the step
    /// reaches the new quaternion), so the hot path has two finiteness checks, not six.
    pub fn update(
        &mut self,
        gyro: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<(), FilterError> {
        check_dt(dt)?;
        let Quaternion { w, x, y, z } = self.q;
        let n2 = acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2];
        // Finite and above the smallest normal, as one range test of the bits.
        let (ox, oy, oz, integral) = if n2.in_open_closed(T::MIN_POSITIVE, T::MAX) {
            // Half the third row of R(q) (the predicted direction of the specific force
            // in the body), so e/2 = â × (v̂/2) with â = a / |a| folded into one scale,
            // and k_P e = twoKp (e/2), k_I e dt = twoKi dt (e/2). Halving is exact in
            // binary floating point: every rounded result is the former one's half
            // (bit for bit, unless an intermediate is subnormal), at three additions
            // and two multiplications less.
            let hx = x * z - w * y;
            let hy = y * z + w * x;
            let hz = T::HALF - (x * x + y * y);
            let k = T::ONE / n2.sqrt();
            let ex = (acc[1] * hz - acc[2] * hy) * k;
            let ey = (acc[2] * hx - acc[0] * hz) * k;
            let ez = (acc[0] * hy - acc[1] * hx) * k;
            // The gyro and the integral are read only now, so they do not hold FPU
            // registers through the error computation (no callee-saved spills).
            let mut integral = self.integral;
            if self.two_ki > T::ZERO {
                let ki = self.two_ki * dt;
                integral = Vector3::new(
                    integral[0] + ex * ki,
                    integral[1] + ey * ki,
                    integral[2] + ez * ki,
                );
            }
            let kp = self.two_kp;
            (
                gyro[0] + integral[0] + ex * kp,
                gyro[1] + integral[1] + ey * kp,
                gyro[2] + integral[2] + ez * kp,
                integral,
            )
        } else if !acc.is_finite() {
            return Err(FilterError::NonFinite);
        } else {
            (gyro[0], gyro[1], gyro[2], self.integral)
        };
        // q + ½ dt q ⊗ (0, ω); renormalised below, the step turns by 2 atan(|ω| dt / 2)
        // = |ω| dt − |ω dt|³/12 + …: 1e-10 rad at 1 rad/s and 1 kHz, below f32 rounding.
        let h = T::HALF * dt;
        let (ox, oy, oz) = (ox * h, oy * h, oz * h);
        let qw = w - x * ox - y * oy - z * oz;
        let qx = x + w * ox + y * oz - z * oy;
        let qy = y + w * oy - x * oz + z * ox;
        let qz = z + w * oz + x * oy - y * ox;
        let m2 = qw * qw + qx * qx + qy * qy + qz * qz;
        if !m2.in_open_closed(T::MIN_POSITIVE, T::MAX) {
            return Err(FilterError::NonFinite);
        }
        let k = T::ONE / m2.sqrt();
        self.q = Quaternion::new(qw * k, qx * k, qy * k, qz * k);
        self.integral = integral;
        Ok(())
    }
    // ANCHOR_END: mahony_update
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::println;

    #[test]
    fn converges_to_tilt_and_refuses_bad_input() {
        let mut f = Mahony::<f64>::new(2.0, 0.0);
        let truth = Quaternion::from_euler(0.3, -0.2, 0.0);
        let g = truth.inverse_rotate(&Vector3::new(0.0, 0.0, 9.81));
        for _ in 0..5000 {
            f.update(&Vector3::zeros(), &g, 0.002).unwrap();
        }
        let (r, p, _) = f.attitude().to_euler();
        let tol = crate::tolerances::COMPLEMENTARY_CONVERGED_RAD;
        assert!((r - 0.3).abs() < tol && (p + 0.2).abs() < tol, "{r} {p}");
        let before = f.attitude();
        assert_eq!(
            f.update(&Vector3::new(f64::NAN, 0.0, 0.0), &g, 0.002),
            Err(FilterError::NonFinite)
        );
        assert_eq!(
            f.update(&Vector3::zeros(), &g, 0.0),
            Err(FilterError::InvalidTimeStep)
        );
        assert_eq!(f.attitude(), before);
        assert_eq!(
            f.set_attitude(Quaternion::new(0.0, 0.0, 0.0, 0.0)),
            Err(FilterError::InvalidQuaternion)
        );
    }

    /// The update as it was before the first-order integration: normalised
    /// accelerometer, full rotation matrix, exponential map (the accuracy oracle).
    fn former<T: Real>(m: &mut Mahony<T>, gyro: &Vector3<T>, acc: &Vector3<T>, dt: T) {
        let mut omega = *gyro;
        if let Some(a) = acc.try_normalize() {
            let r = m.q.to_rotation_matrix();
            let v = Vector3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]);
            let e = a.cross(&v);
            if m.two_ki > T::ZERO {
                m.integral += e * (m.two_ki * T::HALF * dt);
            }
            omega = omega + m.integral + e * (m.two_kp * T::HALF);
        }
        m.q = m.q.integrate(&omega, dt);
    }

    fn angle_deg(a: Quaternion<f32>, b: Quaternion<f64>) -> f64 {
        let a = Quaternion::new(
            f64::from(a.w),
            f64::from(a.x),
            f64::from(a.y),
            f64::from(a.z),
        );
        let d = a.conjugate() * b;
        (2.0 * d.w.abs().min(1.0).acos()).to_degrees()
    }

    /// RMS angles (deg) along an IMU sequence: the new f32 filter against the former
    /// f32 filter, and each against the former update in f64 (the rounding-free
    /// reference). The former f32 filter is itself ≈0.01° RMS from its f64 twin on these
    /// inputs (rounding accumulating in the unobservable yaw), so the check is that the
    /// new filter is no further from the reference than the former by more than 0.01°.
    fn rms_vs_former(
        imu: impl Iterator<Item = (Vector3<f64>, Vector3<f64>, f64)>,
    ) -> (f64, f64, f64, usize) {
        let (mut a, mut b) = (Mahony::<f32>::default(), Mahony::<f32>::default());
        let mut r = Mahony::<f64>::default();
        let (mut ab, mut ar, mut br, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        for (g, acc, dt) in imu {
            let v32 = |v: &Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
            let (g32, a32) = (v32(&g), v32(&acc));
            if a.update(&g32, &a32, dt as f32).is_err() {
                continue;
            }
            former(&mut b, &g32, &a32, dt as f32);
            former(&mut r, &g, &acc, dt);
            let rb = b.attitude();
            let rb = Quaternion::new(
                f64::from(rb.w),
                f64::from(rb.x),
                f64::from(rb.y),
                f64::from(rb.z),
            );
            ab += angle_deg(a.attitude(), rb).powi(2);
            ar += angle_deg(a.attitude(), r.attitude()).powi(2);
            br += angle_deg(b.attitude(), r.attitude()).powi(2);
            n += 1;
        }
        let k = 1.0 / n.max(1) as f64;
        ((ab * k).sqrt(), (ar * k).sqrt(), (br * k).sqrt(), n)
    }

    /// 60 s of 1 kHz IMU of a body turning at up to ≈2 rad/s (aggressive flight) with
    /// accelerometer noise:
    /// the first-order update stays within 0.01° RMS of the exponential map.
    #[test]
    fn first_order_matches_former_update_synthetic() {
        let mut rng = testkit::XorShift::new(0x1234_5678);
        let mut truth = Quaternion::<f64>::identity();
        let imu = (0..60_000).map(move |k| {
            let t = k as f64 * 1e-3;
            let w = Vector3::new(
                3.0 * (0.7 * t).sin(),
                2.0 * (1.3 * t).cos(),
                1.5 * (0.4 * t).sin(),
            );
            truth = truth.integrate(&w, 1e-3);
            let noise = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
            let a = truth.inverse_rotate(&Vector3::new(0.0, 0.0, 9.81)) + noise * 0.5;
            (w, a, 1e-3)
        });
        let (ab, ar, br, n) = rms_vs_former(imu);
        println!("synthetic: new vs former {ab:.5} deg RMS; vs f64: new {ar:.5}, former {br:.5}");
        assert_eq!(n, 60_000);
        let tol = crate::tolerances::COMPLEMENTARY_VS_FORMER_DEG;
        assert!(
            ar <= br + tol,
            "new {ar} vs former {br} deg RMS from the f64 reference"
        );
    }

    /// The same on the real IMU of every mocap flight (`fixedFrequency`: gyro in deg/s,
    /// accelerometer in g, timestamps in µs, about 100 Hz).
    #[test]
    fn first_order_matches_former_update_real_logs() {
        let Some(dir) = testkit::data_dir("Mahony vs former update") else {
            return;
        };
        for name in ["jana00", "jana01", "jana10", "jana20", "jana23"] {
            let path = dir.join("crazyflie/flights").join(name);
            let log = flightlog::Log::from_file(&path).expect("log");
            let ff = log.get_event("fixedFrequency").expect("fixedFrequency");
            let col = |c: &str| ff.get(c).expect("column");
            let (gx, gy, gz) = (col("gyro.x"), col("gyro.y"), col("gyro.z"));
            let (ax, ay, az) = (col("acc.x"), col("acc.y"), col("acc.z"));
            let ts = &ff.timestamps;
            let deg = core::f64::consts::PI / 180.0;
            let imu = (1..ts.len()).map(|i| {
                let dt = ts[i].saturating_sub(ts[i - 1]) as f64 * 1e-6;
                let g = Vector3::new(gx[i] * deg, gy[i] * deg, gz[i] * deg);
                (g, Vector3::new(ax[i], ay[i], az[i]), dt)
            });
            let (ab, ar, br, n) = rms_vs_former(imu);
            println!(
                "{name}: new vs former {ab:.5} deg RMS; vs f64: new {ar:.5}, former {br:.5} ({n} steps)"
            );
            assert!(n > 1000, "{name}: {n} steps");
            let tol = crate::tolerances::COMPLEMENTARY_VS_FORMER_DEG;
            assert!(
                ar <= br + tol,
                "{name}: new {ar} vs former {br} deg RMS from f64"
            );
        }
    }
}
