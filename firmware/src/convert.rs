//! The one place where the Crazyflie firmware's units and frames meet rfr's SI
//! conventions (CRAZYFLIE.md). Log-side conversions (deg/s, G, mm, raw deck flow, the
//! x, y, z, w order) are `estimators::units` and are reused here; this module adds the
//! `state_t` / `setpoint_t` side: legacy inverted pitch, G with gravity removed, the
//! legacy thrust unit, and the flow queue's (already flipped) axes.
//!
//! Frames: world z up, body x forward / y left / z up on both sides. The firmware's
//! `state_t.attitude.pitch` (and the legacy attitude / rate setpoints) use the opposite
//! pitch sign (legacy positive = nose up). Cannot: convert the legacy `control_t` mode
//! (int16 attitude commands); rfr writes force/torque mode only.

use crate::abi::{RfrAttitude, RfrAxis3, RfrFlow, RfrQuaternion};
use control::power::THRUST_MAX;
use control::Mixer;
use estimators::units;
use linalg::{Matrix3, Quaternion, Real, Vector3};

/// Degrees → radians.
#[inline]
pub fn rad(deg: f32) -> f32 {
    deg * (core::f32::consts::PI / 180.0)
}

/// Radians → degrees.
#[inline]
pub fn deg(rad: f32) -> f32 {
    rad * (180.0 / core::f32::consts::PI)
}

/// Largest |angle| (deg) a setpoint may carry; beyond it [`angle_rad`] returns NaN, so
/// the controller refuses the setpoint (counted in `ctrl_faults`). f32 spacing at 1e6° is
/// 0.06°: larger values carry no usable angle, and libm's `sinf`/`cosf` would take their
/// large-argument reduction (`rem_pio2_large`, ≈0.8 KB of stack on the M4) on them.
pub const MAX_SETPOINT_ANGLE_DEG: f32 = 1.0e6;

/// A setpoint angle (deg) → rad wrapped to [−π, π] (±1 mrad of rounding at the largest
/// accepted inputs), so every later `sin`/`cos` of it stays on libm's short path; NaN
/// for non-finite input or |deg| > [`MAX_SETPOINT_ANGLE_DEG`].
#[inline]
pub fn angle_rad(deg: f32) -> f32 {
    // Written so that NaN takes the second branch.
    if Real::abs(deg) <= MAX_SETPOINT_ANGLE_DEG {
        let r = rad(deg);
        let tau = core::f32::consts::TAU;
        r - tau * Real::round(r / tau)
    } else {
        f32::NAN
    }
}

/// Largest |gyro axis| (deg/s) accepted: the BMI088's largest full scale, ±2000 °/s
/// (Bosch BMI088 datasheet, 2018, gyroscope range table; the firmware configures it),
/// plus 25 % for the driver's bias and scale correction. Larger values are not
/// measurements, and they would feed libm's large-argument path in the prediction.
pub const MAX_GYRO_DEG_S: f32 = 2500.0;

/// Largest |accelerometer axis| (G) accepted: the BMI088's largest full scale, ±24 g
/// (same datasheet), plus 25 %.
pub const MAX_ACC_G: f32 = 30.0;

fn within(a: &RfrAxis3, lim: f32) -> bool {
    // A NaN fails the comparison.
    [a.x, a.y, a.z].iter().all(|v| Real::abs(*v) <= lim)
}

/// A gyro queue entry is finite and within [`MAX_GYRO_DEG_S`].
#[inline]
pub fn gyro_in_range(a: &RfrAxis3) -> bool {
    within(a, MAX_GYRO_DEG_S)
}

/// An accelerometer queue entry is finite and within [`MAX_ACC_G`].
#[inline]
pub fn acc_in_range(a: &RfrAxis3) -> bool {
    within(a, MAX_ACC_G)
}

/// `sensorData_t.gyro` (deg/s) → body rate (rad/s).
#[inline]
pub fn gyro(a: &RfrAxis3) -> Vector3<f32> {
    units::gyro_from_deg_s([a.x, a.y, a.z])
}

/// Accelerometer (G) → specific force (m/s²).
#[inline]
pub fn acc(a: &RfrAxis3) -> Vector3<f32> {
    units::acc_from_g([a.x, a.y, a.z])
}

/// ToF range in mm (`range.zrange`) → m. Queue entries are already in m.
#[inline]
pub fn range_m(mm: f32) -> f32 {
    units::range_from_mm(mm)
}

/// A flow queue entry → the MEKF's model pixels `(dpx, dpy, std)`.
///
/// The deck driver has already swapped and negated the deck's axes before enqueueing
/// (`accpx = −deltaY`, `accpy = −deltaX`), so only the [`units::FLOW_RESOLUTION`] scale
/// remains; raw deck counts from a log go through [`units::flow_from_deck`] instead.
/// The larger of the two std values is used (the MEKF takes one).
#[inline]
pub fn flow(f: &RfrFlow) -> (f32, f32, f32) {
    let k = units::FLOW_RESOLUTION as f32;
    let std = units::flow_std_from_deck(f.std_dev_x.max(f.std_dev_y));
    (f.dpixelx * k, f.dpixely * k, std)
}

/// `quaternion_t` (x, y, z, w) → linalg (w, x, y, z).
#[inline]
pub fn quat_from_abi(q: &RfrQuaternion) -> Quaternion<f32> {
    units::quat_from_xyzw([q.x, q.y, q.z, q.w])
}

/// linalg quaternion → `quaternion_t` (x, y, z, w).
#[inline]
pub fn quat_to_abi(q: &Quaternion<f32>) -> RfrQuaternion {
    RfrQuaternion {
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    }
}

// ANCHOR: legacy_euler
/// Attitude → `state_t.attitude` (deg) with the legacy inverted pitch.
pub fn legacy_euler_deg(q: &Quaternion<f32>, timestamp: u32) -> RfrAttitude {
    let (r, p, y) = q.to_euler();
    RfrAttitude {
        timestamp,
        roll: deg(r),
        pitch: -deg(p),
        yaw: deg(y),
    }
}
// ANCHOR_END: legacy_euler

/// Legacy attitude setpoint (deg, inverted pitch) → attitude quaternion (angles through
/// [`angle_rad`]: a NaN quaternion, refused by the controller, for absurd ones).
pub fn quat_from_legacy_euler_deg(a: &RfrAttitude) -> Quaternion<f32> {
    Quaternion::from_euler(angle_rad(a.roll), -angle_rad(a.pitch), angle_rad(a.yaw))
}

/// Legacy rate setpoint (deg/s, inverted pitch) → body rate (rad/s).
pub fn rate_from_legacy_deg_s(a: &RfrAttitude) -> Vector3<f32> {
    Vector3::new(rad(a.roll), -rad(a.pitch), rad(a.yaw))
}

// ANCHOR: acc_world_g
/// Body specific force (m/s²) → `state_t.acc`: world frame, in G, gravity removed
/// (`R a / g − e₃`; zero at rest).
pub fn acc_world_g(r: &Matrix3<f32>, specific_force: &Vector3<f32>) -> Vector3<f32> {
    let g = units::GRAVITY as f32;
    let a = *r * *specific_force;
    Vector3::new(a[0] / g, a[1] / g, a[2] / g - 1.0)
}
// ANCHOR_END: acc_world_g

/// Legacy `setpoint_t.thrust` (0..65535 ≙ four motors at `THRUST_MAX`) → N.
#[inline]
pub fn thrust_from_legacy(t: f32) -> f32 {
    t * ((4.0 * THRUST_MAX) as f32 / 65535.0)
}

/// The ToF deck driver's range std (m) at range `d` (m), the firmware's
/// `0.0025·(1 + exp(k·(d − 2.5)))` (`estimators::mekf::tof_std`).
#[inline]
pub fn tof_std(d: f32) -> f32 {
    estimators::mekf::tof_std(d)
}

/// Collective thrust (N) and body torque (N·m) → motor forces (N) in the firmware's
/// motor order M1 front-right, M2 back-right, M3 back-left, M4 front-left (the
/// firmware's power distribution, `control::power`), for the `rfr.m1..m4` logs.
#[inline]
pub fn motor_forces(mixer: &Mixer<f32>, thrust: f32, torque: &Vector3<f32>) -> [f32; 4] {
    mixer.distribute(thrust, torque, None).forces
}

/// True when every value is finite.
#[inline]
pub fn finite(xs: &[f32]) -> bool {
    xs.iter().all(|x| Real::is_finite(*x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tolerances::CONVERSION_REL;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= CONVERSION_REL.value * b.abs().max(1.0)
    }

    #[test]
    fn degrees_and_radians() {
        assert!(close(rad(180.0), core::f32::consts::PI));
        assert!(close(deg(core::f32::consts::FRAC_PI_2), 90.0));
        let w = gyro(&RfrAxis3 {
            x: 90.0,
            y: -45.0,
            z: 0.0,
        });
        assert!(close(w[0], core::f32::consts::FRAC_PI_2));
        assert!(close(w[1], -core::f32::consts::FRAC_PI_4));
    }

    #[test]
    fn g_and_mm() {
        let a = acc(&RfrAxis3 {
            x: 0.0,
            y: 0.5,
            z: 1.0,
        });
        assert!(close(a[2], 9.81) && close(a[1], 4.905));
        assert!(close(range_m(1250.0), 1.25));
        // At rest, level: +1 G specific force on body z → zero acceleration in state_t.
        let rest = acc_world_g(&Matrix3::identity(), &Vector3::new(0.0, 0.0, 9.81));
        assert!(rest[2].abs() < 1e-6 && rest[0] == 0.0);
        // Upside down at rest: body −z carries +1 G → still zero world acceleration.
        let flip = Quaternion::from_euler(core::f32::consts::PI, 0.0, 0.0).to_rotation_matrix();
        let r = acc_world_g(&flip, &Vector3::new(0.0, 0.0, -9.81));
        assert!(r[2].abs() < 1e-5, "{r:?}");
        // Free fall (zero specific force) → −1 G.
        let ff = acc_world_g(&Matrix3::identity(), &Vector3::zeros());
        assert_eq!(ff[2], -1.0);
    }

    #[test]
    fn quaternion_order_round_trip() {
        let q = RfrQuaternion {
            x: 0.1,
            y: 0.2,
            z: 0.3,
            w: 0.9,
        };
        let l = quat_from_abi(&q);
        assert_eq!((l.w, l.x, l.y, l.z), (0.9, 0.1, 0.2, 0.3));
        assert_eq!(quat_to_abi(&l), q);
    }

    #[test]
    fn legacy_pitch_is_inverted() {
        // Nose down by 10° is a positive right-handed pitch about body y (x forward,
        // z up) and the legacy value is its negative: −10.
        let q = Quaternion::from_euler(0.0, rad(10.0), 0.0);
        let nose = q.rotate(&Vector3::new(1.0, 0.0, 0.0));
        assert!(nose[2] < 0.0, "positive pitch lowers the nose");
        let a = legacy_euler_deg(&q, 7);
        assert!(close(a.pitch, -10.0) && a.roll.abs() < 1e-5 && a.timestamp == 7);
        // Round trip through the legacy setpoint path, with roll and yaw.
        let b = RfrAttitude {
            timestamp: 0,
            roll: 5.0,
            pitch: -12.0,
            yaw: 30.0,
        };
        let back = legacy_euler_deg(&quat_from_legacy_euler_deg(&b), 0);
        assert!(close(back.roll, 5.0) && close(back.pitch, -12.0) && close(back.yaw, 30.0));
        let w = rate_from_legacy_deg_s(&b);
        assert!(close(w[1], rad(12.0)) && close(w[2], rad(30.0)));
    }

    #[test]
    fn setpoint_angles_wrap_and_absurd_ones_are_nan() {
        let pi = core::f32::consts::PI;
        assert_eq!(angle_rad(0.0), 0.0);
        assert!(close(angle_rad(90.0), pi / 2.0));
        assert!(close(angle_rad(-90.0 - 360.0 * 5.0), -pi / 2.0));
        assert!(close(angle_rad(270.0), -pi / 2.0));
        // The largest accepted angle lands within [−π, π] to the documented 1 mrad.
        for d in [MAX_SETPOINT_ANGLE_DEG, -MAX_SETPOINT_ANGLE_DEG, 999_999.9] {
            assert!(angle_rad(d).abs() <= pi + 1e-3, "{d}");
        }
        for d in [1.0001e6, -1e30, f32::INFINITY, f32::NAN] {
            assert!(angle_rad(d).is_nan(), "{d}");
        }
    }

    #[test]
    fn flow_queue_entries_are_already_in_body_axes() {
        // What the deck driver does (swap + negate) followed by this module must equal
        // the raw-deck conversion of estimators::units.
        let (dx, dy) = (13.0_f32, -4.0_f32);
        let queued = RfrFlow {
            timestamp: 0,
            dpixelx: -dy,
            dpixely: -dx,
            std_dev_x: 2.0,
            std_dev_y: 2.0,
            dt: 0.01,
        };
        let (px, py, std) = flow(&queued);
        let (ex, ey) = units::flow_from_deck(dx, dy);
        assert_eq!((px, py), (ex, ey));
        assert!(close(std, 0.2));
    }

    #[test]
    fn motor_order_is_the_firmwares() {
        let m = Mixer::crazyflie();
        let t = 0.3;
        // +roll (left side up) → the left motors M3, M4 push harder.
        let f = motor_forces(&m, t, &Vector3::new(1e-3, 0.0, 0.0));
        assert!(f[2] > f[0] && f[3] > f[1] && f[2] > f[1]);
        // +pitch (nose down) → the rear motors M2, M3.
        let f = motor_forces(&m, t, &Vector3::new(0.0, 1e-3, 0.0));
        assert!(f[1] > f[0] && f[2] > f[3]);
        // +yaw → M2, M4 (the pair whose reaction torque is +z).
        let f = motor_forces(&m, t, &Vector3::new(0.0, 0.0, 1e-4));
        assert!(f[1] > f[0] && f[3] > f[2]);
        let sum: f32 = f.iter().sum();
        assert!(close(sum, t));
    }

    #[test]
    fn legacy_thrust_unit() {
        assert!(close(thrust_from_legacy(65535.0), 0.48));
        assert_eq!(thrust_from_legacy(0.0), 0.0);
    }
}
