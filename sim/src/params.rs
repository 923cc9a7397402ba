//! Physical parameter sets of the Crazyflie 2.1, in SI units, each value with its source.
//!
//! [`QuadrotorParams`] is the simulator's configuration: the vehicle's
//! [`vehicle::Airframe`] (mass, inertia, geometry, motor limits — its docs give units and
//! sources) plus what only the plant model has: the motor time constant and the
//! aerodynamic terms that system identification fits. It is plain `f64` configuration,
//! serde-able as one flat table (TOML with the `std` feature);
//! [`crate::Quadrotor::new`] validates it and builds the typed model for `f32` or `f64`.
//!
//! What a parameter set cannot express: rotor gyroscopic and inertia reaction torques,
//! ground effect, battery sag, thrust depending on airspeed. Those are not modelled.

pub use vehicle::ParamError;
use vehicle::{airframe, Airframe};

/// Quadrotor parameters (SI units). Aerodynamic coefficients default to zero; the
/// `flightlog` system identification fits them and writes a file of this type.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(from = "flat::Flat", into = "flat::Flat"))]
pub struct QuadrotorParams {
    /// The vehicle: mass, inertia, arm, thrust coefficient, κ, motor limit, gravity.
    pub airframe: Airframe,
    /// First-order motor time constant \[s\] (rotor speed follows its command as
    /// `ṙpm = (cmd − rpm)/τ`); 0 = instantaneous. Source: none in the design notes —
    /// default 0 until system identification fits it.
    pub motor_time_constant: f64,
    /// Linear drag, body frame: `F_b = −diag(d) v_b` \[N/(m/s)\]. Default 0 (sysid).
    pub linear_drag: [f64; 3],
    /// Moment from body-frame horizontal velocity (rotor drag / blade flapping):
    /// `τ = M [v_bx, v_by]ᵀ` \[N·m/(m/s)\], 3 rows × 2 columns. Default 0 (sysid).
    pub velocity_moment: [[f64; 2]; 3],
    /// Constant body torque offset (centre-of-mass offset, motor mismatch) \[N·m\].
    /// Default 0 (sysid).
    pub torque_offset: [f64; 3],
}

impl QuadrotorParams {
    /// `airframe` with no motor lag and no aerodynamic terms.
    pub const fn with_airframe(airframe: Airframe) -> Self {
        Self {
            airframe,
            motor_time_constant: 0.0,
            linear_drag: [0.0; 3],
            velocity_moment: [[0.0; 2]; 3],
            torque_offset: [0.0; 3],
        }
    }

    /// Crazyflie 2.1, stock ([`Airframe::crazyflie21_stock`]: 27 g, Förster 2015
    /// inertia), no aerodynamic terms.
    pub fn crazyflie21_stock() -> Self {
        Self::with_airframe(Airframe::crazyflie21_stock())
    }

    /// The configuration of the shared flight logs ([`Airframe::crazyflie21_logging`]:
    /// 34.7 g), no aerodynamic terms until sysid.
    pub fn crazyflie21_logging() -> Self {
        Self::with_airframe(Airframe::crazyflie21_logging())
    }

    /// Per-axis lever arm `arm_length/√2` \[m\].
    pub fn lever(&self) -> f64 {
        self.airframe.lever()
    }

    /// Maximum rotor speed \[rpm\], `sqrt(motor_max_thrust / kf)`.
    pub fn max_rpm(&self) -> f64 {
        self.airframe.max_rpm()
    }

    /// Checks every field: the airframe ([`Airframe::validate`]), then the motor time
    /// constant and drag not negative, the other aerodynamic terms finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.airframe.validate()?;
        airframe::non_negative("motor_time_constant", self.motor_time_constant)?;
        for d in self.linear_drag {
            airframe::non_negative("linear_drag", d)?;
        }
        for row in self.velocity_moment {
            for v in row {
                airframe::finite("velocity_moment", v)?;
            }
        }
        for v in self.torque_offset {
            airframe::finite("torque_offset", v)?;
        }
        Ok(())
    }

    /// Inverse of the inertia (adjugate / determinant); `None` unless validated.
    pub(crate) fn inertia_inverse(&self) -> Option<[[f64; 3]; 3]> {
        self.airframe.inertia_inverse()
    }
}

impl Default for QuadrotorParams {
    /// [`QuadrotorParams::crazyflie21_logging`].
    fn default() -> Self {
        Self::crazyflie21_logging()
    }
}

/// The file format: every field in one flat table, in this order (the physical
/// constants first), so a parameter file reads as before the airframe was split out.
#[cfg(feature = "serde")]
mod flat {
    use super::{Airframe, QuadrotorParams};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct Flat {
        mass: f64,
        inertia: [[f64; 3]; 3],
        arm_length: f64,
        thrust_coefficient: f64,
        torque_to_thrust: f64,
        motor_max_thrust: f64,
        motor_time_constant: f64,
        gravity: f64,
        linear_drag: [f64; 3],
        velocity_moment: [[f64; 2]; 3],
        torque_offset: [f64; 3],
    }

    impl From<Flat> for QuadrotorParams {
        fn from(f: Flat) -> Self {
            Self {
                airframe: Airframe {
                    mass: f.mass,
                    inertia: f.inertia,
                    arm_length: f.arm_length,
                    thrust_coefficient: f.thrust_coefficient,
                    torque_to_thrust: f.torque_to_thrust,
                    motor_max_thrust: f.motor_max_thrust,
                    gravity: f.gravity,
                },
                motor_time_constant: f.motor_time_constant,
                linear_drag: f.linear_drag,
                velocity_moment: f.velocity_moment,
                torque_offset: f.torque_offset,
            }
        }
    }

    impl From<QuadrotorParams> for Flat {
        fn from(p: QuadrotorParams) -> Self {
            let a = p.airframe;
            Self {
                mass: a.mass,
                inertia: a.inertia,
                arm_length: a.arm_length,
                thrust_coefficient: a.thrust_coefficient,
                torque_to_thrust: a.torque_to_thrust,
                motor_max_thrust: a.motor_max_thrust,
                motor_time_constant: p.motor_time_constant,
                gravity: a.gravity,
                linear_drag: p.linear_drag,
                velocity_moment: p.velocity_moment,
                torque_offset: p.torque_offset,
            }
        }
    }
}

#[cfg(feature = "std")]
mod io {
    use super::{ParamError, QuadrotorParams};
    use std::path::Path;
    use std::string::{String, ToString};

    /// Why a parameter file could not be loaded or written.
    #[derive(Debug)]
    pub enum LoadError {
        /// Reading or writing the file failed.
        Io(std::io::Error),
        /// The TOML text did not parse into [`QuadrotorParams`] (missing/unknown field,
        /// wrong type); the message names the location.
        Toml(String),
        /// It parsed, but a value is invalid.
        Invalid(ParamError),
    }

    impl core::fmt::Display for LoadError {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            match self {
                LoadError::Io(e) => write!(f, "parameter file: {e}"),
                LoadError::Toml(e) => write!(f, "parameter file: {e}"),
                LoadError::Invalid(e) => write!(f, "parameter file: {e}"),
            }
        }
    }

    impl std::error::Error for LoadError {}

    impl QuadrotorParams {
        /// Parses and validates TOML text (all fields required, unknown fields refused).
        pub fn from_toml_str(s: &str) -> Result<Self, LoadError> {
            let p: QuadrotorParams =
                toml::from_str(s).map_err(|e| LoadError::Toml(e.to_string()))?;
            p.validate().map_err(LoadError::Invalid)?;
            Ok(p)
        }
        /// TOML text of these parameters (round-trips through [`Self::from_toml_str`]).
        pub fn to_toml_string(&self) -> Result<String, LoadError> {
            toml::to_string(self).map_err(|e| LoadError::Toml(e.to_string()))
        }
        /// Loads and validates a TOML file.
        pub fn load(path: &Path) -> Result<Self, LoadError> {
            let s = std::fs::read_to_string(path).map_err(LoadError::Io)?;
            Self::from_toml_str(&s)
        }
        /// Validates, then writes a TOML file.
        pub fn save(&self, path: &Path) -> Result<(), LoadError> {
            self.validate().map_err(LoadError::Invalid)?;
            let s = self.to_toml_string()?;
            std::fs::write(path, s).map_err(LoadError::Io)
        }
    }
}

#[cfg(feature = "std")]
pub use io::LoadError;
