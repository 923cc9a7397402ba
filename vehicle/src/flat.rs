//! Attitude, body rates and body angular acceleration of a reference from its flat
//! outputs (position derivatives and yaw), for the Lee attitude construction.
//!
//! Differential flatness of the quadrotor (Mellinger & Kumar 2011, "Minimum snap
//! trajectory generation and control for quadrotors", Sec. III): with the thrust
//! acceleration `t = a + g e₃`, `z_b = t/‖t‖`, the yaw heading `x_c = (cos ψ, sin ψ, 0)`,
//! `y_b = z_b × x_c / ‖z_b × x_c‖` and `x_b = y_b × z_b` (the construction of Lee, Leok,
//! McClamroch 2010, Sec. IV, with z up). Differentiating `Ṙ = R Ω̂`:
//! `ω_x = −y_b·ż_b`, `ω_y = x_b·ż_b`, `ω_z = −x_b·ẏ_b`, and once more for `ω̇`, with
//! `ż_b = (j − (z_b·j) z_b)/‖t‖` (jerk j) and `z̈_b` from the snap.
//!
//! [`unit_derivs`] (a unit vector and its first two derivatives), [`heading_axes`] (the
//! regular construction of `x_b`, `y_b` from `z_b` and the heading), [`body_rates`],
//! [`x_axis_rate`] and [`body_acceleration`] are the one construction of this map and of
//! the fuller one in `planning::flatness`, which adds the fallbacks for the singular
//! cases, thrust, torques and motor forces.
//!
//! Cannot do: free fall (`‖t‖ ≈ 0`) or `z_b ∥ x_c` (heading undefined): returns `None`;
//! so do non-finite inputs and finite ones whose products overflow.

use linalg::{Matrix3, Real, Vector3};

/// Reference attitude and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatAttitude<T> {
    /// `R_ref = [x_b y_b z_b]`, body → world.
    pub rotation: Matrix3<T>,
    /// Mass-normalised collective thrust ‖a + g e₃‖ (m/s²).
    pub thrust_acc: T,
    /// Body angular velocity (rad/s).
    pub angular_velocity: Vector3<T>,
    /// Body angular acceleration (rad/s²); zero when snap is `None`.
    pub angular_acceleration: Vector3<T>,
}

/// A unit vector `e = u/‖u‖` and its first two time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDerivs<T> {
    /// `n = ‖u‖`.
    pub n: T,
    /// `e = u/n`.
    pub e: Vector3<T>,
    /// `ė = (u̇ − (e·u̇) e)/n`.
    pub de: Vector3<T>,
    /// `ë = (ü − n̈ e − 2ṅ ė)/n` with `ṅ = e·u̇`, `n̈ = ė·u̇ + e·ü`.
    pub dde: Vector3<T>,
}

/// `e = u/‖u‖` and its first two derivatives, given `u, u̇, ü` (formulas on
/// [`UnitDerivs`]); `None` if `‖u‖` is NaN or `≤ min_norm` (pass `min_norm ≥ 0`).
#[inline]
pub fn unit_derivs<T: Real>(
    u: &Vector3<T>,
    du: &Vector3<T>,
    ddu: &Vector3<T>,
    min_norm: T,
) -> Option<UnitDerivs<T>> {
    let n = u.norm();
    if n.is_nan() || n <= min_norm {
        return None;
    }
    let inv = T::ONE / n;
    let e = *u * inv;
    let dn = e.dot(du);
    let de = (*du - e * dn) * inv;
    let ddn = de.dot(du) + e.dot(ddu);
    let dde = (*ddu - e * ddn - de * (T::TWO * dn)) * inv;
    Some(UnitDerivs { n, e, de, dde })
}

/// The heading axes of the Lee construction: `y_b = (z_b × x_c)/‖z_b × x_c‖` with its
/// first two derivatives, and `x_b = y_b × z_b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingAxes<T> {
    /// `x_b`.
    pub x: Vector3<T>,
    /// `y_b`.
    pub y: Vector3<T>,
    /// `ẏ_b`.
    pub dy: Vector3<T>,
    /// `ÿ_b`.
    pub ddy: Vector3<T>,
}

/// The regular construction shared by every flatness map of the Lee attitude: from the
/// thrust axis `z` (`z_b` and its derivatives, from [`unit_derivs`] of `a + g e₃`) and
/// the heading `x_c = (cos ψ, sin ψ, 0)` given as `(sin ψ, cos ψ)`, ψ̇, ψ̈, the axes
/// `x_b`, `y_b` and `y_b`'s derivatives. `None` if `‖z_b × x_c‖` is NaN or
/// `≤ min_sin` (`z_b` along the heading).
#[inline(always)]
pub fn heading_axes<T: Real>(
    z: &UnitDerivs<T>,
    (sy, cy): (T, T),
    yaw_rate: T,
    yaw_acc: T,
    min_sin: T,
) -> Option<HeadingAxes<T>> {
    let xc = Vector3::new(cy, sy, T::ZERO);
    let perp = Vector3::new(-sy, cy, T::ZERO);
    let dxc = perp * yaw_rate;
    let ddxc = perp * yaw_acc - xc * (yaw_rate * yaw_rate);

    let yv = z.e.cross(&xc);
    let dyv = z.de.cross(&xc) + z.e.cross(&dxc);
    let ddyv = z.dde.cross(&xc) + z.de.cross(&dxc) * T::TWO + z.e.cross(&ddxc);
    let y = unit_derivs(&yv, &dyv, &ddyv, min_sin)?;
    Some(HeadingAxes {
        x: y.e.cross(&z.e),
        y: y.e,
        dy: y.de,
        ddy: y.dde,
    })
}

/// Body angular velocity from `RᵀṘ = ω̂` with `R = [x_b y_b z_b]`: `ω_x = −y_b·ż_b`,
/// `ω_y = x_b·ż_b`, `ω_z = −x_b·ẏ_b`.
#[inline(always)]
pub fn body_rates<T: Real>(
    x: &Vector3<T>,
    y: &Vector3<T>,
    dy: &Vector3<T>,
    dz: &Vector3<T>,
) -> Vector3<T> {
    Vector3::new(-y.dot(dz), x.dot(dz), -x.dot(dy))
}

/// `ẋ_b = ẏ_b × z_b + y_b × ż_b`, the derivative of `x_b = y_b × z_b` (which every
/// construction here satisfies, the fallbacks of `planning::flatness` included).
#[inline(always)]
pub fn x_axis_rate<T: Real>(
    y: &Vector3<T>,
    dy: &Vector3<T>,
    z: &Vector3<T>,
    dz: &Vector3<T>,
) -> Vector3<T> {
    dy.cross(z) + y.cross(dz)
}

/// Body angular acceleration from differentiating the three entries of [`body_rates`]:
/// `ω̇_x = −(ẏ_b·ż_b + y_b·z̈_b)`, `ω̇_y = ẋ_b·ż_b + x_b·z̈_b`, `ω̇_z = −(ẋ_b·ẏ_b + x_b·ÿ_b)`,
/// with `dx` = [`x_axis_rate`].
#[inline(always)]
pub fn body_acceleration<T: Real>(
    x: &Vector3<T>,
    dx: &Vector3<T>,
    y: &Vector3<T>,
    dy: &Vector3<T>,
    ddy: &Vector3<T>,
    dz: &Vector3<T>,
    ddz: &Vector3<T>,
) -> Vector3<T> {
    Vector3::new(
        -(dy.dot(dz) + y.dot(ddz)),
        dx.dot(dz) + x.dot(ddz),
        -(dx.dot(dy) + x.dot(ddy)),
    )
}

/// ‖a + g e₃‖ \[m/s²\] and ‖z_b × x_c‖ at or below which [`flat_attitude`] returns
/// `None` (`planning::flatness` has its own, larger thresholds and fallbacks there).
const MIN_NORM: f64 = 1e-6;

/// Flatness map for the reference `(a, j, s, ψ, ψ̇, ψ̈)` with gravity `g` (z up).
///
/// With `snap = None` the second derivatives are computed with zero snap and ψ̈ but the
/// returned angular acceleration is set to zero (jerk-only feed-forward).
pub fn flat_attitude<T: Real>(
    acc: &Vector3<T>,
    jerk: &Vector3<T>,
    snap: Option<&Vector3<T>>,
    yaw: T,
    yaw_rate: T,
    yaw_acc: T,
    gravity: T,
) -> Option<FlatAttitude<T>> {
    flat_attitude_sc(acc, jerk, snap, yaw.sin_cos(), yaw_rate, yaw_acc, gravity)
}

/// [`flat_attitude`] with `(sin ψ, cos ψ)` already computed (the controller needs them
/// too). Not inlined: its temporaries get their own short-lived frame (stack budget).
#[inline(never)]
pub fn flat_attitude_sc<T: Real>(
    acc: &Vector3<T>,
    jerk: &Vector3<T>,
    snap: Option<&Vector3<T>>,
    sin_cos_yaw: (T, T),
    yaw_rate: T,
    yaw_acc: T,
    gravity: T,
) -> Option<FlatAttitude<T>> {
    let t = *acc + Vector3::new(T::ZERO, T::ZERO, gravity);
    let zero = Vector3::zeros();
    let s = snap.copied().unwrap_or(zero);
    let min = T::from_f64(MIN_NORM);
    let zb = unit_derivs(&t, jerk, &s, min)?;
    let HeadingAxes { x, y, dy, ddy } = heading_axes(&zb, sin_cos_yaw, yaw_rate, yaw_acc, min)?;
    let (z, dz, ddz) = (zb.e, zb.de, zb.dde);
    let dx = x_axis_rate(&y, &dy, &z, &dz);

    let w = body_rates(&x, &y, &dy, &dz);
    let dw = if snap.is_some() {
        body_acceleration(&x, &dx, &y, &dy, &ddy, &dz, &ddz)
    } else {
        zero
    };
    // NaN/∞ inputs, or finite ones whose products overflow, would otherwise come back
    // inside a `Some` (the fault tests of `control` feed both).
    if !(x.is_finite() && y.is_finite() && z.is_finite() && w.is_finite() && dw.is_finite()) {
        return None;
    }
    let mut r = Matrix3::zeros();
    r.set_col(0, &x);
    r.set_col(1, &y);
    r.set_col(2, &z);
    Some(FlatAttitude {
        rotation: r,
        thrust_acc: zb.n,
        angular_velocity: w,
        angular_acceleration: dw,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tolerances::*;
    use linalg::so3;

    /// A smooth test trajectory: position derivatives 0..4 and yaw derivatives 0..2.
    fn traj(t: f64) -> ([Vector3<f64>; 5], [f64; 3]) {
        // x = A sin(w t), y = B sin(2 w t), z = C cos(w t)
        let (a, b, c, w) = (0.8, 0.5, 0.3, 1.7);
        let mut d = [Vector3::zeros(); 5];
        for k in 0..5 {
            let wk = w.powi(k as i32);
            let w2k = (2.0 * w).powi(k as i32);
            let ph = k as f64 * core::f64::consts::FRAC_PI_2;
            d[k] = Vector3::new(
                a * wk * (w * t + ph).sin(),
                b * w2k * (2.0 * w * t + ph).sin(),
                c * wk * (w * t + ph).cos(),
            );
        }
        let yaw = [
            0.4 * (0.9 * t).sin(),
            0.36 * (0.9 * t).cos(),
            -0.324 * (0.9 * t).sin(),
        ];
        (d, yaw)
    }

    fn eval(t: f64) -> FlatAttitude<f64> {
        let (d, y) = traj(t);
        flat_attitude(&d[2], &d[3], Some(&d[4]), y[0], y[1], y[2], 9.81).unwrap()
    }

    #[test]
    fn rotation_is_orthonormal_and_thrust_aligned() {
        for i in 0..50 {
            let t = i as f64 * 0.13;
            let fa = eval(t);
            let r = fa.rotation;
            assert!((r.transpose_mul(&r) - Matrix3::identity()).amax() < F64_IDENTITY);
            assert!((r.determinant() - 1.0).abs() < F64_IDENTITY);
            let (d, _) = traj(t);
            let tv = d[2] + Vector3::new(0.0, 0.0, 9.81);
            assert!((r.col(2) * fa.thrust_acc - tv).amax() < F64_IDENTITY * 10.0);
        }
    }

    /// ω and ω̇ against central differences of R(t) (ω = vee(log(R(t−h)ᵀ R(t+h)))/2h).
    #[test]
    fn rates_match_finite_differences() {
        let h = 1e-4;
        for i in 0..40 {
            let t = 0.05 + i as f64 * 0.17;
            let fa = eval(t);
            let num_w =
                so3::log(&eval(t - h).rotation.transpose_mul(&eval(t + h).rotation)) * (0.5 / h);
            let err_w = (num_w - fa.angular_velocity).amax();
            assert!(err_w < FLAT_RATE_FD, "t={t} ω err {err_w}");
            let num_dw = (eval(t + h).angular_velocity - eval(t - h).angular_velocity) * (0.5 / h);
            let err_dw = (num_dw - fa.angular_acceleration).amax();
            assert!(err_dw < FLAT_ACC_FD, "t={t} ω̇ err {err_dw}");
            // the trajectory is aggressive enough that these are not trivially zero
            assert!(fa.angular_velocity.amax() > 1e-3 || i == 0);
        }
    }

    #[test]
    fn jerk_only_gives_zero_angular_acceleration_and_same_rates() {
        let (d, y) = traj(0.7);
        let a = flat_attitude(&d[2], &d[3], None, y[0], y[1], y[2], 9.81).unwrap();
        let b = eval(0.7);
        assert_eq!(a.angular_acceleration, Vector3::zeros());
        assert_eq!(a.angular_velocity, b.angular_velocity);
    }

    #[test]
    fn free_fall_and_vertical_heading_are_rejected() {
        let z = Vector3::zeros();
        let ff = Vector3::new(0.0, 0.0, -9.81);
        assert!(flat_attitude(&ff, &z, None, 0.0, 0.0, 0.0, 9.81).is_none());
        // thrust along +x and heading x: z_b ∥ x_c
        let side = Vector3::new(1.0, 0.0, -9.81);
        assert!(flat_attitude(&side, &z, None, 0.0, 0.0, 0.0, 9.81).is_none());
    }

    #[test]
    fn f32_matches_f64() {
        let (d, y) = traj(1.3);
        let c = |v: &Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
        let a64 = flat_attitude(&d[2], &d[3], Some(&d[4]), y[0], y[1], y[2], 9.81).unwrap();
        let a32 = flat_attitude(
            &c(&d[2]),
            &c(&d[3]),
            Some(&c(&d[4])),
            y[0] as f32,
            y[1] as f32,
            y[2] as f32,
            9.81,
        )
        .unwrap();
        let scale_w = a64.angular_velocity.amax().max(1.0);
        let scale_dw = a64.angular_acceleration.amax().max(1.0);
        for i in 0..3 {
            let ew = (a32.angular_velocity[i] as f64 - a64.angular_velocity[i]).abs();
            let edw = (a32.angular_acceleration[i] as f64 - a64.angular_acceleration[i]).abs();
            assert!(ew < F32_VS_F64_REL * scale_w, "{ew}");
            assert!(edw < F32_VS_F64_REL * scale_dw, "{edw}");
        }
    }
}
