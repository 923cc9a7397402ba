//! The complementary filters against their former updates, bit for bit: the integer
//! range tests (dt, norms) and the exact power-of-two rescalings of the Cortex-M4
//! rewrite change no result and no refusal, on random steps that include zero, tiny,
//! huge and non-finite inputs and bad time steps, in f32 and f64.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::{FilterError, Madgwick, Mahony};
use linalg::{Quaternion, Real, Vector3};

/// Mahony's update as it was (float comparisons, full-size error vector).
fn mahony_former<T: Real>(
    q: &mut Quaternion<T>,
    integral: &mut Vector3<T>,
    (two_kp, two_ki): (T, T),
    gyro: &Vector3<T>,
    acc: &Vector3<T>,
    dt: T,
) -> Result<(), FilterError> {
    if !(dt > T::ZERO && dt <= T::ONE) {
        return Err(FilterError::InvalidTimeStep);
    }
    let Quaternion { w, x, y, z } = *q;
    let (mut ox, mut oy, mut oz) = (gyro[0], gyro[1], gyro[2]);
    let mut int = *integral;
    let n2 = acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2];
    if n2.is_finite() {
        if n2 > T::MIN_POSITIVE {
            let two = T::TWO;
            let vx = two * (x * z - w * y);
            let vy = two * (y * z + w * x);
            let vz = T::ONE - two * (x * x + y * y);
            let k = T::ONE / n2.sqrt();
            let ex = (acc[1] * vz - acc[2] * vy) * k;
            let ey = (acc[2] * vx - acc[0] * vz) * k;
            let ez = (acc[0] * vy - acc[1] * vx) * k;
            if two_ki > T::ZERO {
                let ki = two_ki * T::HALF * dt;
                int = Vector3::new(int[0] + ex * ki, int[1] + ey * ki, int[2] + ez * ki);
            }
            let kp = two_kp * T::HALF;
            ox = ox + int[0] + ex * kp;
            oy = oy + int[1] + ey * kp;
            oz = oz + int[2] + ez * kp;
        }
    } else if !acc.is_finite() {
        return Err(FilterError::NonFinite);
    }
    let h = T::HALF * dt;
    let (ox, oy, oz) = (ox * h, oy * h, oz * h);
    let qw = w - x * ox - y * oy - z * oz;
    let qx = x + w * ox + y * oz - z * oy;
    let qy = y + w * oy - x * oz + z * ox;
    let qz = z + w * oz + x * oy - y * ox;
    let m2 = qw * qw + qx * qx + qy * qy + qz * qz;
    if !(m2.is_finite() && m2 > T::MIN_POSITIVE) {
        return Err(FilterError::NonFinite);
    }
    let k = T::ONE / m2.sqrt();
    *q = Quaternion::new(qw * k, qx * k, qy * k, qz * k);
    *integral = int;
    Ok(())
}

/// Madgwick's update as it was (`try_normalize`, full-size gradient).
fn madgwick_former<T: Real>(
    q: &mut Quaternion<T>,
    beta: T,
    gyro: &Vector3<T>,
    acc: &Vector3<T>,
    dt: T,
) -> Result<(), FilterError> {
    if !(dt > T::ZERO && dt <= T::ONE) {
        return Err(FilterError::InvalidTimeStep);
    }
    let Quaternion { w, x, y, z } = *q;
    let h = T::HALF;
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
        let f1 = two * (x * z - w * y) - a[0];
        let f2 = two * (w * x + y * z) - a[1];
        let f3 = T::ONE - two * (x * x + y * y) - a[2];
        let gw = -two * y * f1 + two * x * f2;
        let gx = two * z * f1 + two * w * f2 - four * x * f3;
        let gy = -two * w * f1 + two * z * f2 - four * y * f3;
        let gz = two * x * f1 + two * y * f2;
        let n2 = gw * gw + gx * gx + gy * gy + gz * gz;
        if n2 > T::MIN_POSITIVE {
            let k = beta / n2.sqrt();
            dw -= k * gw;
            dx -= k * gx;
            dy -= k * gy;
            dz -= k * gz;
        }
    }
    let next = Quaternion::new(w + dw * dt, x + dx * dt, y + dy * dt, z + dz * dt);
    match next.try_normalize() {
        Some(n) => *q = n,
        None if !gyro.is_finite() => return Err(FilterError::NonFinite),
        None => {}
    }
    Ok(())
}

fn bits<T: Real>(q: Quaternion<T>) -> [u64; 4] {
    [q.w, q.x, q.y, q.z].map(|v| v.to_f64().to_bits())
}

fn same_as_former<T: Real>(seed: u64) {
    let mut rng = testkit::XorShift::new(seed);
    let mut r = |k: f64| T::from_f64(rng.symmetric() * k);
    let (mut m, mut mq, mut mi) = (
        Mahony::<T>::default(),
        Quaternion::identity(),
        Vector3::zeros(),
    );
    let (mut g, mut gq) = (Madgwick::<T>::default(), Quaternion::identity());
    let gains = (m.two_kp, m.two_ki);
    let mut ok = 0;
    for i in 0..100_000 {
        // Accelerometer scales: normal, zero, below the smallest normal norm, overflowing.
        let s = [10.0, 0.0, 1e-20, 1e20, 3.0][i % 5];
        let mut acc = Vector3::new(
            r(s),
            r(s),
            r(s) + T::from_f64(if s == 0.0 { 0.0 } else { 9.81 }),
        );
        let mut gyro = Vector3::new(r(5.0), r(5.0), r(5.0));
        if i % 101 == 0 {
            acc[i % 3] = [T::NAN, T::INFINITY, T::NEG_INFINITY][i % 3];
        }
        if i % 97 == 0 {
            gyro[i % 3] = [T::NAN, T::INFINITY, T::NEG_INFINITY][i % 3];
        }
        let dt = T::from_f64(
            [
                1e-3,
                0.0,
                -0.0,
                -1e-3,
                1.0,
                1.0 + 1e-6,
                1e-30,
                2e-3,
                1e-3,
                1e-3,
            ][i % 10],
        );
        let dt = if i % 89 == 0 { T::NAN } else { dt };
        let a = m.update(&gyro, &acc, dt);
        let b = mahony_former(&mut mq, &mut mi, gains, &gyro, &acc, dt);
        assert_eq!(a, b, "Mahony result, step {i}");
        assert_eq!(bits(m.attitude()), bits(mq), "Mahony attitude, step {i}");
        let (ia, ib) = (m.integral(), mi);
        assert_eq!(
            [ia[0], ia[1], ia[2]].map(|v| v.to_f64().to_bits()),
            [ib[0], ib[1], ib[2]].map(|v| v.to_f64().to_bits()),
            "Mahony integral, step {i}"
        );
        let a = g.update(&gyro, &acc, dt);
        let b = madgwick_former(&mut gq, g.beta, &gyro, &acc, dt);
        assert_eq!(a, b, "Madgwick result, step {i}");
        assert_eq!(bits(g.attitude()), bits(gq), "Madgwick attitude, step {i}");
        ok += usize::from(a.is_ok());
    }
    assert!(ok > 50_000, "{ok} accepted steps");
}

#[test]
fn mahony_and_madgwick_match_their_former_updates_f32() {
    same_as_former::<f32>(0x5eed_0001);
}

#[test]
fn mahony_and_madgwick_match_their_former_updates_f64() {
    same_as_former::<f64>(0x5eed_0002);
}
