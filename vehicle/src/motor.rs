//! Motor maps of the Crazyflie 2.1: rotor speed ↔ thrust (`f = kf·rpm²`, the
//! simulator's motor model), the PWM scale (force `f` ↔ duty `f / THRUST_MAX · 65535`,
//! the firmware's linear map) and the firmware's thrust(volts) cubic with its inverse,
//! which turns a force into a duty cycle at a given battery voltage.

use linalg::Real;

/// Largest PWM duty value (16-bit timer compare, firmware `UINT16_MAX`).
pub const PWM_MAX: f64 = 65535.0;

/// Cubic fit thrust(V) = Σ cₖ Vᵏ of one motor \[N against motor volts\], firmware
/// `VMOTOR2THRUST0..3`.
pub const VMOTOR2THRUST: [f64; 4] = [-0.024765, 0.065238, -0.026793, 0.0067768];

/// Battery compensation is skipped below this supply voltage \[V\], as the firmware
/// does (a reading this low means a broken measurement, not a flat battery).
pub const MIN_COMPENSATION_VOLTAGE: f64 = 2.0;

// ANCHOR: motor_maps
/// Thrust of one rotor \[N\] at `rpm` \[rpm\] with thrust coefficient `kf` \[N/rpm²\]:
/// `kf·rpm²` (no clamping).
#[inline]
pub fn thrust_from_rpm<T: Real>(kf: T, rpm: T) -> T {
    kf * rpm * rpm
}

/// Rotor speed \[rpm\] for thrust `force` \[N\] ≥ 0: `sqrt(force/kf)` (no clamping).
#[inline]
pub fn rpm_from_thrust<T: Real>(kf: T, force: T) -> T {
    (force / kf).sqrt()
}
// ANCHOR_END: motor_maps

/// Duty cycle (0..1) that makes a motor produce `force` \[N\] at supply voltage `vbat`
/// \[V\]: solves thrust(V) = force on the firmware's cubic (strictly increasing: its
/// derivative's discriminant is negative), returns `V / vbat` clipped to \[0, 1\].
/// Newton's method from the linear guess, bracketed by bisection, at most 8 iterations
/// (stops when the residual is within 4 ε of the force; typically 3).
/// A force ≤ 0 gives duty 0 (the fit is negative below ≈0.4 V: motor off).
pub fn compensate<T: Real>(force: T, vbat: T) -> T {
    let c = VMOTOR2THRUST.map(T::from_f64);
    let thrust = |v: T| ((c[3] * v + c[2]) * v + c[1]) * v + c[0];
    let slope = |v: T| (T::from_f64(3.0) * c[3] * v + T::TWO * c[2]) * v + c[1];
    if force <= T::ZERO {
        return T::ZERO;
    }
    if force >= thrust(vbat) {
        return T::ONE;
    }
    let (mut lo, mut hi) = (T::ZERO, vbat);
    let mut v = vbat * (force - c[0]) / (thrust(vbat) - c[0]);
    let tol = T::EPSILON * T::from_f64(4.0) * force;
    for _ in 0..8 {
        let r = thrust(v) - force;
        if r.abs() <= tol {
            break;
        }
        if r > T::ZERO {
            hi = v;
        } else {
            lo = v;
        }
        let next = v - r / slope(v);
        v = if next >= lo && next <= hi {
            next
        } else {
            (lo + hi) * T::HALF
        };
    }
    (v / vbat).clamp(T::ZERO, T::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tolerances::*;

    /// Duty against the cubic: on a grid of motor voltages the duty found for the
    /// cubic's thrust is `V / vbat`, and duty grows with force (the inverse is monotone).
    #[test]
    fn compensation_inverts_the_cubic() {
        let [c0, c1, c2, c3] = VMOTOR2THRUST;
        let vbat = 3.9;
        let mut last = 0.0;
        for k in 0..=40 {
            let v = 0.5 + 3.3 * k as f64 / 40.0;
            let f = c0 + v * (c1 + v * (c2 + v * c3));
            let duty = compensate(f, vbat);
            assert!(
                (duty - v / vbat).abs() < COMPENSATION_INVERSE,
                "{v}: {duty}"
            );
            assert!(duty > last);
            last = duty;
        }
        assert_eq!(compensate(-1e-3, vbat), 0.0);
        assert_eq!(compensate(1.0, vbat), 1.0);
    }

    #[test]
    fn rpm_round_trip() {
        let kf = crate::cf21::THRUST_COEFFICIENT;
        let rpm = rpm_from_thrust(kf, 0.085);
        assert!((thrust_from_rpm(kf, rpm) - 0.085).abs() < F64_IDENTITY);
    }
}
