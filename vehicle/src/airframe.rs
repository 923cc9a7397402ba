//! The physical description of an X-layout quadrotor: [`Airframe`], plain `f64`
//! configuration in SI units, with the Crazyflie 2.1 presets built from [`crate::cf21`].
//!
//! The simulator wraps it with the terms it adds (motor lag, aerodynamics), the
//! controller and the flatness map convert it once to their scalar type; none of them
//! holds a copy of the constants. With the `serde` feature it (de)serialises as plain
//! fields, unknown fields refused.
//!
//! Cannot express: rotor gyroscopic and inertia reaction torques, ground effect, battery
//! sag, thrust depending on airspeed.

use crate::cf21;
use linalg::Real;

/// Mass, inertia, geometry and motor limits of an X-layout quadrotor (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Airframe {
    /// Total mass \[kg\]. Sources: [`cf21::MASS_STOCK`], [`cf21::MASS_LOGGING`],
    /// [`cf21::MASS_FIRMWARE`].
    pub mass: f64,
    /// Inertia about the centre of mass, body frame, symmetric positive definite
    /// \[kg·m²\], rows. Source: [`cf21::INERTIA`] (Förster 2015).
    pub inertia: [[f64; 3]; 3],
    /// Centre → motor distance \[m\]; per-axis lever `arm_length/√2` (X layout).
    /// Source: [`cf21::ARM_LENGTH`] (firmware `ARM_LENGTH`).
    pub arm_length: f64,
    /// Thrust coefficient `kf` in `f = kf·rpm²` \[N/rpm²\]. Source:
    /// [`cf21::THRUST_COEFFICIENT`] (thrust-stand fit).
    pub thrust_coefficient: f64,
    /// Yaw torque per unit thrust κ \[m\]: `τz = κ(−f1 + f2 − f3 + f4)`. Source:
    /// [`cf21::THRUST2TORQUE`] (firmware `THRUST2TORQUE`).
    pub torque_to_thrust: f64,
    /// Maximum thrust of one motor \[N\] (PWM 65535); the rpm limit is
    /// `sqrt(max/kf)`. Source: [`cf21::THRUST_MAX`] (firmware `THRUST_MAX`).
    pub motor_max_thrust: f64,
    /// Gravitational acceleration \[m/s²\]. Source: [`cf21::GRAVITY`].
    pub gravity: f64,
}

impl Airframe {
    /// Crazyflie 2.1, stock: 27 g (Bitcraze datasheet), Förster 2015 inertia, 2.1+
    /// propellers.
    pub const fn crazyflie21_stock() -> Self {
        Self {
            mass: cf21::MASS_STOCK,
            inertia: cf21::INERTIA,
            arm_length: cf21::ARM_LENGTH,
            thrust_coefficient: cf21::THRUST_COEFFICIENT,
            torque_to_thrust: cf21::THRUST2TORQUE,
            motor_max_thrust: cf21::THRUST_MAX,
            gravity: cf21::GRAVITY,
        }
    }

    /// The configuration of the shared flight logs: 34.7 g with RPM deck, uSD deck and
    /// battery; inertia still Förster 2015 (the decks' contribution was not measured).
    pub const fn crazyflie21_logging() -> Self {
        Self {
            mass: cf21::MASS_LOGGING,
            ..Self::crazyflie21_stock()
        }
    }

    /// The vehicle the firmware's Lee controller assumes by default: 29 g
    /// (`ctrlLee.mass`).
    pub const fn crazyflie21_firmware() -> Self {
        Self {
            mass: cf21::MASS_FIRMWARE,
            ..Self::crazyflie21_stock()
        }
    }

    /// Per-axis lever arm `arm_length/√2` \[m\].
    pub fn lever(&self) -> f64 {
        self.arm_length * core::f64::consts::FRAC_1_SQRT_2
    }

    /// Maximum rotor speed \[rpm\], `sqrt(motor_max_thrust / kf)`.
    pub fn max_rpm(&self) -> f64 {
        <f64 as Real>::sqrt(self.motor_max_thrust / self.thrust_coefficient)
    }

    /// The diagonal of the inertia \[kg·m²\] (the principal moments when the body axes
    /// are principal, as for the presets).
    pub fn inertia_diag(&self) -> [f64; 3] {
        [self.inertia[0][0], self.inertia[1][1], self.inertia[2][2]]
    }

    /// Checks every field: finite; mass, arm, kf and max thrust positive; κ and g not
    /// negative; inertia symmetric (to 1e-9 of its trace) and positive definite.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("mass", self.mass)?;
        positive("arm_length", self.arm_length)?;
        positive("thrust_coefficient", self.thrust_coefficient)?;
        positive("motor_max_thrust", self.motor_max_thrust)?;
        non_negative("torque_to_thrust", self.torque_to_thrust)?;
        non_negative("gravity", self.gravity)?;
        let j = &self.inertia;
        for row in j {
            for v in row {
                finite("inertia", *v)?;
            }
        }
        let scale = j[0][0].abs() + j[1][1].abs() + j[2][2].abs();
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            if (j[a][b] - j[b][a]).abs() > 1e-9 * scale {
                return Err(ParamError::InertiaNotSymmetric);
            }
        }
        // Sylvester's criterion on the leading minors.
        let m1 = j[0][0];
        let m2 = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let m3 = det3(j);
        if !(m1 > 0.0 && m2 > 0.0 && m3 > 0.0) {
            return Err(ParamError::InertiaNotPositiveDefinite);
        }
        Ok(())
    }

    /// Inverse of the inertia (adjugate / determinant); `None` unless its determinant is
    /// finite and positive.
    pub fn inertia_inverse(&self) -> Option<[[f64; 3]; 3]> {
        let j = &self.inertia;
        let d = det3(j);
        if !(d.is_finite() && d > 0.0) {
            return None;
        }
        let c = |r0: usize, c0: usize, r1: usize, c1: usize| {
            j[r0][c0] * j[r1][c1] - j[r0][c1] * j[r1][c0]
        };
        Some([
            [c(1, 1, 2, 2) / d, -c(0, 1, 2, 2) / d, c(0, 1, 1, 2) / d],
            [-c(1, 0, 2, 2) / d, c(0, 0, 2, 2) / d, -c(0, 0, 1, 2) / d],
            [c(1, 0, 2, 1) / d, -c(0, 0, 2, 1) / d, c(0, 0, 1, 1) / d],
        ])
    }
}

impl Default for Airframe {
    /// [`Airframe::crazyflie21_logging`].
    fn default() -> Self {
        Self::crazyflie21_logging()
    }
}

fn det3(j: &[[f64; 3]; 3]) -> f64 {
    j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0])
}

/// `Ok` if `v` is finite, else [`ParamError::NonFinite`] naming `field`.
pub fn finite(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParamError::NonFinite { field })
    }
}

/// `Ok` if `v` is finite and > 0, else the error naming `field`.
pub fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::NotPositive { field })
    }
}

/// `Ok` if `v` is finite and ≥ 0, else the error naming `field`.
pub fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::Negative { field })
    }
}

/// An invalid parameter value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamError {
    /// The field holds NaN or ±∞.
    NonFinite {
        /// Field name.
        field: &'static str,
    },
    /// The field must be > 0.
    NotPositive {
        /// Field name.
        field: &'static str,
    },
    /// The field must be ≥ 0.
    Negative {
        /// Field name.
        field: &'static str,
    },
    /// `inertia` is not symmetric (relative tolerance 1e-9 of its trace).
    InertiaNotSymmetric,
    /// `inertia` is not positive definite.
    InertiaNotPositiveDefinite,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::NonFinite { field } => write!(f, "parameter `{field}` is not finite"),
            ParamError::NotPositive { field } => write!(f, "parameter `{field}` must be > 0"),
            ParamError::Negative { field } => write!(f, "parameter `{field}` must be >= 0"),
            ParamError::InertiaNotSymmetric => f.write_str("parameter `inertia` is not symmetric"),
            ParamError::InertiaNotPositiveDefinite => {
                f.write_str("parameter `inertia` is not positive definite")
            }
        }
    }
}

impl core::error::Error for ParamError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_differ_only_in_mass() {
        for a in [
            Airframe::crazyflie21_stock(),
            Airframe::crazyflie21_logging(),
            Airframe::crazyflie21_firmware(),
        ] {
            assert_eq!(a.validate(), Ok(()));
            assert_eq!(
                Airframe {
                    mass: cf21::MASS_STOCK,
                    ..a
                },
                Airframe::crazyflie21_stock()
            );
        }
        assert_eq!(Airframe::crazyflie21_stock().lever(), cf21::LEVER);
    }

    #[test]
    fn bad_values_are_named() {
        let a = Airframe {
            mass: -1.0,
            ..Airframe::default()
        };
        assert_eq!(a.validate(), Err(ParamError::NotPositive { field: "mass" }));
        let mut b = Airframe::default();
        b.inertia[0][1] = 1e-6;
        assert_eq!(b.validate(), Err(ParamError::InertiaNotSymmetric));
    }
}
