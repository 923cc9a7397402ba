//! Gains, vehicle parameters and options of the Lee controller.
//!
//! Units. The firmware's `controller_lee.c` multiplies its position gains by the mass,
//! so `Kpos_P`, `Kpos_D`, `Kpos_I` are *accelerations per error* (1/s², 1/s, 1/s³), not
//! forces; they are kept so here: the desired force is
//! `m (−kp∘eₓ − kd∘eᵥ − ki∘∫eₓ + a_ref + g e₃)`. The attitude gains are torques.

use linalg::{Real, Vector3};
use vehicle::Airframe;

/// Controller gains. `Default` = the firmware's `ctrlLee` defaults (CRAZYFLIE.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeeGains<T> {
    /// Position gain kₓ (1/s²). Firmware `Kpos_P` (params `ctrlLee.Kpos_Px/_Py/_Pz`), 7.
    pub kp: Vector3<T>,
    /// Velocity gain kᵥ (1/s). Firmware `Kpos_D` (`ctrlLee.Kpos_Dx/_Dy/_Dz`), 4.
    pub kd: Vector3<T>,
    /// Position integral gain (1/s³). Firmware `Kpos_I` (`ctrlLee.Kpos_Ix/_Iy/_Iz`), 0.
    pub ki: Vector3<T>,
    /// Clamp of each component of ∫eₓ (m·s). No firmware equivalent (the firmware never
    /// clamps); ignored in [`FeedForward::FirmwareCompat`].
    pub i_pos_limit: Vector3<T>,
    /// Conditional integration, position part (m): eₓ is integrated only while
    /// ‖eₓ‖ ≤ this and ‖eᵥ‖ ≤ `i_vel_zone`, so transients (steps, recoveries) do not
    /// charge the integrator while a steady offset (e.g. a mass error) still does. No
    /// firmware equivalent; ignored in [`FeedForward::FirmwareCompat`].
    pub i_pos_zone: T,
    /// Conditional integration, velocity part (m/s); see `i_pos_zone`.
    pub i_vel_zone: T,
    /// Attitude gain k_R (N·m/rad). Firmware `KR` (`ctrlLee.KR_x/_y/_z`),
    /// (0.007, 0.007, 0.008).
    pub kr: Vector3<T>,
    /// Angular-rate gain k_Ω (N·m·s/rad). Firmware `Komega` (`ctrlLee.Kw_x/_y/_z`),
    /// (0.00115, 0.00115, 0.002).
    pub kw: Vector3<T>,
    /// Attitude integral gain k_I on ∫e_R (N·m/(rad·s)). Firmware `KI`
    /// (`ctrlLee.KI_x/_y/_z`), 0.03.
    pub ki_att: Vector3<T>,
    /// Clamp of each component of ∫e_R (rad·s), both modes.
    pub i_att_limit: Vector3<T>,
}

fn v3<T: Real>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::from_f64(x), T::from_f64(y), T::from_f64(z))
}

impl<T: Real> Default for LeeGains<T> {
    fn default() -> Self {
        Self::firmware()
    }
}

impl<T: Real> LeeGains<T> {
    /// The firmware's `ctrlLee` defaults, plus the integral clamps rfr adds.
    pub fn firmware() -> Self {
        Self {
            kp: v3(7.0, 7.0, 7.0),
            kd: v3(4.0, 4.0, 4.0),
            ki: v3(0.0, 0.0, 0.0),
            i_pos_limit: v3(0.2, 0.2, 0.2),
            i_pos_zone: T::from_f64(0.1),
            i_vel_zone: T::from_f64(0.1),
            kr: v3(0.007, 0.007, 0.008),
            kw: v3(0.00115, 0.00115, 0.002),
            ki_att: v3(0.03, 0.03, 0.03),
            i_att_limit: v3(0.05, 0.05, 0.05),
        }
    }

    // ANCHOR: gains_tuned
    /// The gains rfr's closed-loop tests use (docs/control.md gives the reasons): kp 16,
    /// kd 8 (ωn 4 rad/s, ζ 1), ki 10 with a 0.15 m·s clamp, k_R 0.024, k_Ω 0.0011
    /// (yaw 0.0016), k_I 0.02 with a 0.025 rad·s clamp. Tuned in simulation with perfect
    /// state only, against an e_R twice Lee's: k_R, k_I doubled and the ∫e_R clamp
    /// halved give bit for bit the same commands as that tuning.
    pub fn tuned() -> Self {
        Self {
            kp: v3(16.0, 16.0, 16.0),
            kd: v3(8.0, 8.0, 8.0),
            ki: v3(10.0, 10.0, 10.0),
            i_pos_limit: v3(0.15, 0.15, 0.15),
            i_pos_zone: T::from_f64(0.1),
            i_vel_zone: T::from_f64(0.1),
            kr: v3(0.024, 0.024, 0.024),
            kw: v3(0.0011, 0.0011, 0.0016),
            ki_att: v3(0.02, 0.02, 0.02),
            i_att_limit: v3(0.025, 0.025, 0.025),
        }
    }
    // ANCHOR_END: gains_tuned
}

/// Rigid-body parameters the controller assumes (its model, not necessarily the truth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<T> {
    /// Mass (kg). Firmware `ctrlLee.mass`.
    pub mass: T,
    /// Principal moments of inertia (kg·m²), body axes.
    pub inertia: Vector3<T>,
    /// Gravity (m/s²).
    pub gravity: T,
    /// Largest collective thrust the controller commands (N): 4 × THRUST_MAX = 0.48 N
    /// for the Crazyflie 2.1.
    pub max_thrust: T,
    /// Smallest vertical component of the commanded force per mass (m/s²); default
    /// 0.3 g, i.e. the controller asks for at most 0.7 g downwards. Without it a
    /// vehicle far above its reference gets a force pointing down and Lee's b₃d = F/‖F‖
    /// commands a flip. Full mode only.
    pub min_vertical_acc: T,
    /// Tangent of the largest tilt of the commanded force from vertical; default
    /// tan 60° = √3 (a tangent, so the step needs no trigonometry). Full mode only.
    pub max_tilt_tan: T,
}

impl<T: Real> Params<T> {
    /// The controller's model of `airframe`: its mass, the diagonal of its inertia (the
    /// controller assumes principal body axes), its gravity, four times its motor limit;
    /// the default force limits (0.3 g vertical, 60° tilt).
    pub fn from_airframe(airframe: &Airframe) -> Self {
        let [jx, jy, jz] = airframe.inertia_diag();
        Self {
            mass: T::from_f64(airframe.mass),
            inertia: v3(jx, jy, jz),
            gravity: T::from_f64(airframe.gravity),
            max_thrust: T::from_f64(4.0 * airframe.motor_max_thrust),
            min_vertical_acc: T::from_f64(0.3 * airframe.gravity),
            max_tilt_tan: T::from_f64(1.7320508075688772),
        }
    }

    /// Crazyflie 2.1 ([`Airframe::crazyflie21_stock`]: Förster 2015 inertia,
    /// 4 × 0.12 N thrust) with the given mass.
    pub fn crazyflie(mass: T) -> Self {
        Self {
            mass,
            ..Self::from_airframe(&Airframe::crazyflie21_stock())
        }
    }
}

impl<T: Real> Default for Params<T> {
    /// [`Airframe::crazyflie21_firmware`]: the firmware's default mass 0.029 kg.
    fn default() -> Self {
        Self::from_airframe(&Airframe::crazyflie21_firmware())
    }
}

/// Which version of the Lee controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FeedForward {
    /// Lee, Leok, McClamroch 2010, Eq. (16) in full (with −J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d)),
    /// Ω_d, Ω̇_d from flatness, clamped position integral, tilt-preserving thrust limit.
    #[default]
    Full,
    /// What the Crazyflie firmware's `controller_lee.c` does: Ω_d from the jerk with the
    /// *commanded* thrust (Mellinger & Kumar 2011 h_ω form), Ω̇_d = 0, no
    /// −J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d) term, position integral never clamped, thrust
    /// only clipped to `[0, max_thrust]`. Kept to show the difference in tests.
    FirmwareCompat,
}

/// Options besides the gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Full controller or firmware-compatible behaviour.
    pub feed_forward: FeedForward,
    /// After a rejected step the last valid command is held for this many consecutive
    /// rejected steps (50 = 0.1 s at 500 Hz), then the output is zero thrust and torque.
    pub fault_hold_steps: u32,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            feed_forward: FeedForward::Full,
            fault_hold_steps: 50,
        }
    }
}
