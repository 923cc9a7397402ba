//! Crazyflie 2.1 power distribution: thrust/torque → four motor forces → PWM.
//!
//! Motor layout (X configuration, CRAZYFLIE.md): M1 front-right (+x, −y), M2 back-right
//! (−x, −y), M3 back-left (−x, +y), M4 front-left (+x, +y), each at lever
//! `l = 0.707106781 · 0.046 m` per axis; yaw torque `κ (−f₁ + f₂ − f₃ + f₄)` with
//! `κ = 0.0069929 m`. Hence `τx = l(−f₁ − f₂ + f₃ + f₄)`, `τy = l(−f₁ + f₂ + f₃ − f₄)`,
//! and the firmware's inverse with `r = τx/4l`, `p = τy/4l`, `y = τz/4κ`:
//! `f₁ = T/4 − r − p − y`, `f₂ = T/4 − r + p + y`, `f₃ = T/4 + r + p − y`,
//! `f₄ = T/4 + r − p + y`. Each force is clamped at ≥ 0, mapped to PWM as
//! `f / THRUST_MAX · 65535`, and if any exceeds 65535 all are shifted down by the
//! excess (torques kept, thrust lost).
//!
//! [`Mixing::YawPriority`] (the default) first scales the yaw part down — as far as
//! needed, possibly to zero — so that the clamp at zero and the shift cannot distort
//! roll and pitch; the firmware itself does not do this ([`Mixing::Firmware`]).
//!
//! Cannot do: a roll/pitch demand that alone exceeds the motors' range is still
//! distorted by the clamp; there is no "air mode" (thrust is never raised).

use linalg::{Real, Vector3};
use vehicle::{Airframe, XMixer};

pub use vehicle::cf21::{ARM_LENGTH, THRUST2TORQUE, THRUST_MAX};
pub use vehicle::motor::{compensate, MIN_COMPENSATION_VOLTAGE, VMOTOR2THRUST};

/// Geometry and limits of the mixer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixer<T> {
    /// Per-axis lever arm `0.707106781 · ARM_LENGTH` (m).
    pub arm: T,
    /// Yaw torque per unit thrust κ (m).
    pub thrust_to_torque: T,
    /// Force at PWM 65535 (N).
    pub thrust_max: T,
    /// Saturation strategy.
    pub mixing: Mixing,
}

/// How saturation is resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mixing {
    /// Exactly the firmware: clamp at 0, then shift down on overflow.
    Firmware,
    /// Reduce the yaw torque first so that roll/pitch survive, then as the firmware.
    #[default]
    YawPriority,
}

/// Result of the power distribution.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MixerOutput<T: Real> {
    /// Motor forces (N) after saturation, before the truncation to integer PWM (what
    /// `pwm` encodes at nominal voltage, to within one PWM step of 1.8 µN).
    pub forces: [T; 4],
    /// PWM duty 0..65535 sent to the motors (battery-compensated if requested).
    pub pwm: [u16; 4],
    /// Fraction of the requested yaw torque kept (1 = all; `YawPriority` only).
    pub yaw_scale: T,
    /// True when a clamp, shift or yaw reduction changed the request.
    pub saturated: bool,
}

/// Sign of (r, p, y) in each motor's force.
const SIGNS: [[i8; 3]; 4] = [[-1, -1, -1], [-1, 1, 1], [1, 1, -1], [1, -1, 1]];

impl<T: Real> Default for Mixer<T> {
    fn default() -> Self {
        Self::crazyflie()
    }
}

impl<T: Real> Mixer<T> {
    /// The mixer of `airframe` (lever `arm/√2`, κ, motor limit), yaw-priority mixing.
    pub fn from_airframe(airframe: &Airframe) -> Self {
        Self {
            arm: T::from_f64(airframe.lever()),
            thrust_to_torque: T::from_f64(airframe.torque_to_thrust),
            thrust_max: T::from_f64(airframe.motor_max_thrust),
            mixing: Mixing::YawPriority,
        }
    }

    /// The Crazyflie 2.1 with 2.1+ propellers ([`Airframe::crazyflie21_stock`]),
    /// yaw-priority mixing.
    pub fn crazyflie() -> Self {
        Self::from_airframe(&Airframe::crazyflie21_stock())
    }

    /// Thrust and torque produced by four motor forces (the forward map).
    pub fn wrench(&self, f: &[T; 4]) -> (T, Vector3<T>) {
        XMixer {
            lever: self.arm,
            kappa: self.thrust_to_torque,
        }
        .wrench(f)
    }

    // ANCHOR: distribute
    /// Thrust (N) and torque (N·m) → motor forces and PWM. `battery_voltage` (V), if
    /// given and ≥ [`MIN_COMPENSATION_VOLTAGE`], turns on battery compensation.
    /// Non-finite inputs give all motors off (`saturated` set): never NaN to motors.
    pub fn distribute(
        &self,
        thrust: T,
        torque: &Vector3<T>,
        battery_voltage: Option<T>,
    ) -> MixerOutput<T> {
        if !(thrust.is_finite() && torque.is_finite()) {
            return MixerOutput {
                saturated: true,
                ..MixerOutput::default()
            };
        }
        let quarter = T::from_f64(0.25);
        let base = thrust * quarter;
        let rpy = [
            quarter * torque[0] / self.arm,
            quarter * torque[1] / self.arm,
            quarter * torque[2] / self.thrust_to_torque,
        ];
        let sgn = |s: i8, v: T| if s > 0 { v } else { -v };
        let mut rp = [T::ZERO; 4];
        let mut yw = [T::ZERO; 4];
        for i in 0..4 {
            rp[i] = base + sgn(SIGNS[i][0], rpy[0]) + sgn(SIGNS[i][1], rpy[1]);
            yw[i] = sgn(SIGNS[i][2], rpy[2]);
        }
        let mut yaw_scale = T::ONE;
        if self.mixing == Mixing::YawPriority {
            yaw_scale = yaw_fit(&rp, &yw, self.thrust_max);
        }
        let mut saturated = yaw_scale < T::ONE;
        // Clamp at zero, PWM scale, shift down on overflow (the firmware's order).
        let full = T::from_f64(vehicle::motor::PWM_MAX);
        let to_pwm = full / self.thrust_max;
        let mut pwm_f = [T::ZERO; 4];
        let mut highest = T::ZERO;
        for i in 0..4 {
            let f = rp[i] + yw[i] * yaw_scale;
            if f < T::ZERO {
                saturated = true;
            }
            pwm_f[i] = f.max(T::ZERO) * to_pwm;
            highest = highest.max(pwm_f[i]);
        }
        if highest > full {
            saturated = true;
            let excess = highest - full;
            for p in pwm_f.iter_mut() {
                *p = (*p - excess).max(T::ZERO);
            }
        }
        let mut out = MixerOutput {
            yaw_scale,
            saturated,
            ..MixerOutput::default()
        };
        let vbat = battery_voltage
            .filter(|v| v.is_finite() && *v >= T::from_f64(MIN_COMPENSATION_VOLTAGE));
        for i in 0..4 {
            out.forces[i] = pwm_f[i] / to_pwm;
            let duty = match vbat {
                Some(v) => compensate(out.forces[i], v) * full,
                None => pwm_f[i],
            };
            out.pwm[i] = pwm_to_u16(duty);
        }
        out
    }
    // ANCHOR_END: distribute
}

/// Largest λ ∈ [0, 1] such that `rp + λ·yw` has no motor below 0 (where `rp` has none)
/// and a spread (max − min) within `f_max`, so the shift-down keeps every torque.
/// With `yw = ±y` (M2, M4 one sign, M1, M3 the other), the constraints are linear in λ:
/// `rpᵢ − λ|y| ≥ 0` for the motors whose yaw part is negative, and
/// `max_{P} rp − min_{N} rp + 2λ|y| ≤ f_max` (P: positive yaw part, N: negative);
/// pairs within one group do not depend on λ.
fn yaw_fit<T: Real>(rp: &[T; 4], yw: &[T; 4], f_max: T) -> T {
    let ay = yw[0].abs();
    if ay <= T::ZERO {
        return T::ONE;
    }
    // groups by the sign of the yaw part: (0, 2) and (1, 3)
    let (p, n) = if yw[1] > T::ZERO {
        ((1, 3), (0, 2))
    } else {
        ((0, 2), (1, 3))
    };
    let p_max = rp[p.0].max(rp[p.1]);
    let n_min = rp[n.0].min(rp[n.1]);
    let inv = T::ONE / ay;
    let mut lam = (f_max - (p_max - n_min)) * inv * T::HALF;
    if n_min >= T::ZERO {
        lam = lam.min(n_min * inv);
    }
    lam.clamp(T::ZERO, T::ONE)
}

/// PWM value to `u16` by truncation (like the firmware's cast), NaN → 0.
#[inline]
fn pwm_to_u16<T: Real>(p: T) -> u16 {
    let p = p.clamp(T::ZERO, T::from_f64(65535.0)).to_f32();
    p as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tolerances::*;

    fn mixer(m: Mixing) -> Mixer<f64> {
        Mixer {
            mixing: m,
            ..Mixer::crazyflie()
        }
    }

    /// Motor positions of CRAZYFLIE.md: a positive roll torque (τx, right side down →
    /// left side up) raises M3, M4 (left, +y); positive pitch (nose down in z-up, x
    /// forward: τy > 0 pushes the front down) raises M2, M3 (back); positive yaw raises
    /// M2 and M4 (whose reaction torques are +z).
    #[test]
    fn layout_signs() {
        let m = mixer(Mixing::Firmware);
        let t = 0.3;
        let base = m.distribute(t, &Vector3::zeros(), None).forces;
        let roll = m.distribute(t, &Vector3::new(1e-3, 0.0, 0.0), None).forces;
        let pitch = m.distribute(t, &Vector3::new(0.0, 1e-3, 0.0), None).forces;
        let yaw = m.distribute(t, &Vector3::new(0.0, 0.0, 1e-4), None).forces;
        let gt = |f: &[f64; 4], i: usize| f[i] > base[i];
        assert_eq!(
            [gt(&roll, 0), gt(&roll, 1), gt(&roll, 2), gt(&roll, 3)],
            [false, false, true, true]
        );
        assert_eq!(
            [gt(&pitch, 0), gt(&pitch, 1), gt(&pitch, 2), gt(&pitch, 3)],
            [false, true, true, false]
        );
        assert_eq!(
            [gt(&yaw, 0), gt(&yaw, 1), gt(&yaw, 2), gt(&yaw, 3)],
            [false, true, false, true]
        );
        // Torque arm: force at (x, y) gives τ = (y f, −x f); check M1 at (+l, −l).
        let l = m.arm;
        let (_, tau) = m.wrench(&[1.0, 0.0, 0.0, 0.0]);
        assert!((tau[0] - (-l)).abs() < F64_IDENTITY && (tau[1] - (-l)).abs() < F64_IDENTITY);
        assert!((l - 0.046 / 2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn unsaturated_round_trip_and_pwm_scale() {
        for mix in [Mixing::Firmware, Mixing::YawPriority] {
            let m = mixer(mix);
            let tau = Vector3::new(2e-3, -1.5e-3, 4e-4);
            let out = m.distribute(0.3, &tau, None);
            assert!(!out.saturated);
            assert_eq!(out.yaw_scale, 1.0);
            let (t, w) = m.wrench(&out.forces);
            // each force is truncated to the PWM grid: error ≤ 4 quanta in thrust
            assert!((t - 0.3).abs() <= 4.0 * PWM_QUANTUM_N);
            assert!((w[0] - tau[0]).abs() <= 4.0 * PWM_QUANTUM_N * m.arm);
            assert!((w[2] - tau[2]).abs() <= 4.0 * PWM_QUANTUM_N * m.thrust_to_torque);
            for i in 0..4 {
                let expect = (out.forces[i] / THRUST_MAX * 65535.0) as u16;
                assert!(out.pwm[i].abs_diff(expect) <= 1);
            }
        }
        // full thrust, no torque: every motor at 65535
        let out = mixer(Mixing::Firmware).distribute(0.48, &Vector3::zeros(), None);
        assert_eq!(out.pwm, [65535; 4]);
    }

    #[test]
    fn clamp_at_zero_and_shift_down() {
        let m = mixer(Mixing::Firmware);
        // zero thrust with roll torque: M1, M2 would be negative → 0
        let out = m.distribute(0.0, &Vector3::new(1e-3, 0.0, 0.0), None);
        assert!(out.saturated);
        assert_eq!(out.pwm[0], 0);
        assert_eq!(out.pwm[1], 0);
        assert!(out.pwm[2] > 0 && out.pwm[3] > 0);
        // overflow: full thrust plus roll: shifted so that the top motor is 65535, and
        // the roll torque is kept exactly (to PWM quanta) while thrust drops
        let tau = Vector3::new(3e-3, 0.0, 0.0);
        let out = m.distribute(0.48, &tau, None);
        assert!(out.saturated);
        assert_eq!(out.pwm.iter().max(), Some(&65535));
        let (t, w) = m.wrench(&out.forces);
        assert!(t < 0.48);
        assert!((w[0] - tau[0]).abs() <= 4.0 * PWM_QUANTUM_N * m.arm);
        // negative thrust request: all off
        assert_eq!(m.distribute(-1.0, &Vector3::zeros(), None).pwm, [0; 4]);
    }

    /// Saturation at low thrust with large roll and yaw demands: the firmware clamp
    /// distorts the roll torque; yaw-priority keeps roll exactly and gives up yaw.
    #[test]
    fn yaw_is_sacrificed_before_roll_pitch() {
        let tau = Vector3::new(1.5e-3, 1.0e-3, 1.2e-3);
        let thrust = 0.12;
        let fw = mixer(Mixing::Firmware).distribute(thrust, &tau, None);
        let yp = mixer(Mixing::YawPriority).distribute(thrust, &tau, None);
        let m = mixer(Mixing::Firmware);
        let (_, w_fw) = m.wrench(&fw.forces);
        let (t_yp, w_yp) = m.wrench(&yp.forces);
        let q = 4.0 * PWM_QUANTUM_N * m.arm;
        assert!(fw.saturated && yp.saturated);
        assert!(yp.yaw_scale > 0.0 && yp.yaw_scale < 1.0, "{}", yp.yaw_scale);
        assert!((w_yp[0] - tau[0]).abs() <= q && (w_yp[1] - tau[1]).abs() <= q);
        assert!((t_yp - thrust).abs() <= 4.0 * PWM_QUANTUM_N);
        assert!(
            (w_yp[2] - yp.yaw_scale * tau[2]).abs() <= 4.0 * PWM_QUANTUM_N * m.thrust_to_torque
        );
        let roll_err_fw = (w_fw[0] - tau[0]).abs().max((w_fw[1] - tau[1]).abs());
        assert!(
            roll_err_fw > 10.0 * q,
            "firmware mixing should distort roll/pitch here"
        );
        // at the top as well: thrust is shifted down, yaw reduced only if the spread
        // is too large
        let big = Vector3::new(0.0, 0.0, 4.0e-3);
        let yp = mixer(Mixing::YawPriority).distribute(0.45, &big, None);
        let (_, w) = m.wrench(&yp.forces);
        assert!(yp.yaw_scale < 1.0);
        assert!(w[0].abs() <= q && w[1].abs() <= q);
    }

    #[test]
    fn battery_compensation() {
        let c = VMOTOR2THRUST;
        let thrust = |v: f64| ((c[3] * v + c[2]) * v + c[1]) * v + c[0];
        for vbat in [3.0, 3.7, 4.2] {
            for k in 1..20 {
                let v = vbat * k as f64 / 20.0;
                let f = thrust(v);
                if f <= 0.0 {
                    assert_eq!(compensate(f, vbat), 0.0);
                    continue;
                }
                let duty = compensate(f, vbat);
                assert!((duty - v / vbat).abs() < COMPENSATION_INVERSE, "{vbat} {v}");
            }
        }
        // Same force needs a larger duty at a lower battery voltage.
        let m = mixer(Mixing::Firmware);
        let lo = m.distribute(0.3, &Vector3::zeros(), Some(3.2)).pwm[0];
        let hi = m.distribute(0.3, &Vector3::zeros(), Some(4.1)).pwm[0];
        assert!(lo > hi);
        // broken voltage reading → no compensation
        let none = m.distribute(0.3, &Vector3::zeros(), None).pwm;
        assert_eq!(m.distribute(0.3, &Vector3::zeros(), Some(0.5)).pwm, none);
        assert_eq!(
            m.distribute(0.3, &Vector3::zeros(), Some(f64::NAN)).pwm,
            none
        );
    }

    #[test]
    fn non_finite_request_turns_motors_off() {
        for mix in [Mixing::Firmware, Mixing::YawPriority] {
            let m = mixer(mix);
            let a = m.distribute(f64::NAN, &Vector3::zeros(), None);
            let b = m.distribute(0.3, &Vector3::new(0.0, f64::INFINITY, 0.0), Some(3.7));
            for o in [a, b] {
                assert_eq!(o.pwm, [0; 4]);
                assert!(o.saturated);
            }
        }
    }

    #[test]
    fn f32_matches_f64() {
        let m64 = mixer(Mixing::YawPriority);
        let m32 = Mixer::<f32>::crazyflie();
        let tau = Vector3::new(1.5e-3, 1.0e-3, 1.2e-3);
        let a = m64.distribute(0.12, &tau, Some(3.7));
        let b = m32.distribute(0.12, &Vector3::new(1.5e-3, 1.0e-3, 1.2e-3), Some(3.7));
        for i in 0..4 {
            assert!(a.pwm[i].abs_diff(b.pwm[i]) <= 2, "{:?} {:?}", a.pwm, b.pwm);
        }
    }
}
