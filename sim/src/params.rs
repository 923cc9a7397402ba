//! Physical parameter sets of the Crazyflie 2.1, in SI units, each value with its source.
//!
//! The values are the constants of [`vehicle::cf21`]; this module adds the plain,
//! serde-able configuration type the simulator and system identification exchange.
//!
//! [`QuadrotorParams`] is plain configuration (`f64`, serde-able, TOML with the `std`
//! feature); [`crate::Quadrotor::new`] validates it and builds the typed model for
//! `f32` or `f64`. Sources are the table "Physical parameters" of the project's
//! CRAZYFLIE.md design notes, which collects them from the Bitcraze datasheet, the
//! crazyflie-firmware platform defaults, the shared thrust-stand data and
//! Förster 2015 (J. Förster, "System Identification of the Crazyflie 2.0 Nano
//! Quadrocopter", BSc thesis, ETH Zürich, 2015).
//!
//! What a parameter set cannot express: rotor gyroscopic and inertia reaction torques,
//! ground effect, battery sag, thrust depending on airspeed. Those are not modelled.

/// Quadrotor parameters (SI units). Aerodynamic coefficients default to zero; the
/// `flightlog` system identification fits them and writes a file of this type.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct QuadrotorParams {
    /// Total mass \[kg\].
    pub mass: f64,
    /// Inertia about the centre of mass, body frame, symmetric positive definite
    /// \[kg·m²\], rows. Source: Förster 2015 (diagonal (16.571710, 16.655602, 29.261652)e-6).
    pub inertia: [[f64; 3]; 3],
    /// Centre → motor distance \[m\]; per-axis lever `arm_length/√2` (X layout).
    /// Source: crazyflie-firmware platform defaults (`ARM_LENGTH` 0.046).
    pub arm_length: f64,
    /// Thrust coefficient `kf` in `f = kf·rpm²` \[N/rpm²\]. Source: fit to the shared
    /// thrust-stand CSV (≈2.2e-10, stock 2.1 propellers); hover balance on the shared
    /// flights agrees.
    pub thrust_coefficient: f64,
    /// Yaw torque per unit thrust κ \[m\]: `τz = κ(−f1 + f2 − f3 + f4)`. Source:
    /// crazyflie-firmware platform defaults (`THRUST2TORQUE` 0.0069929, 2.1+ props; the
    /// legacy props' 0.005964552 is from Förster 2015).
    pub torque_to_thrust: f64,
    /// Maximum thrust of one motor \[N\]; the rpm limit is `sqrt(max/kf)`. Source:
    /// firmware `THRUST_MAX` 0.12 N / thrust stand (≈12.5 g at PWM 64000).
    pub motor_max_thrust: f64,
    /// First-order motor time constant \[s\] (rotor speed follows its command as
    /// `ṙpm = (cmd − rpm)/τ`); 0 = instantaneous. Source: none in the design notes —
    /// default 0 until system identification fits it.
    pub motor_time_constant: f64,
    /// Gravitational acceleration \[m/s²\]. Source: firmware `GRAVITY_MAGNITUDE` 9.81.
    pub gravity: f64,
    /// Linear drag, body frame: `F_b = −diag(d) v_b` \[N/(m/s)\]. Default 0 (sysid).
    pub linear_drag: [f64; 3],
    /// Moment from body-frame horizontal velocity (rotor drag / blade flapping):
    /// `τ = M [v_bx, v_by]ᵀ` \[N·m/(m/s)\], 3 rows × 2 columns. Default 0 (sysid).
    pub velocity_moment: [[f64; 2]; 3],
    /// Constant body torque offset (centre-of-mass offset, motor mismatch) \[N·m\].
    /// Default 0 (sysid).
    pub torque_offset: [f64; 3],
}

use vehicle::cf21;

impl QuadrotorParams {
    /// Crazyflie 2.1, stock: 27 g (Bitcraze datasheet; the firmware default is 29 g),
    /// Förster 2015 inertia, no aerodynamic terms.
    pub fn crazyflie21_stock() -> Self {
        Self {
            mass: cf21::MASS_STOCK,
            inertia: cf21::INERTIA,
            arm_length: cf21::ARM_LENGTH,
            thrust_coefficient: cf21::THRUST_COEFFICIENT,
            torque_to_thrust: cf21::THRUST2TORQUE,
            motor_max_thrust: cf21::THRUST_MAX,
            motor_time_constant: 0.0,
            gravity: cf21::GRAVITY,
            linear_drag: [0.0; 3],
            velocity_moment: [[0.0; 2]; 3],
            torque_offset: [0.0; 3],
        }
    }

    /// The configuration of the shared flight logs: 34.7 g with RPM deck, uSD deck and
    /// battery (data README); inertia still Förster 2015 (the decks' contribution was
    /// not measured — a known approximation), no aerodynamic terms until sysid.
    pub fn crazyflie21_logging() -> Self {
        Self {
            mass: cf21::MASS_LOGGING,
            ..Self::crazyflie21_stock()
        }
    }

    /// Per-axis lever arm `arm_length/√2` \[m\].
    pub fn lever(&self) -> f64 {
        self.arm_length * core::f64::consts::FRAC_1_SQRT_2
    }

    /// Maximum rotor speed \[rpm\], `sqrt(motor_max_thrust / kf)`.
    pub fn max_rpm(&self) -> f64 {
        libm_sqrt(self.motor_max_thrust / self.thrust_coefficient)
    }

    /// Checks every field: finite, mass/arm/kf/max thrust positive, κ/τ/g/drag not
    /// negative, inertia symmetric positive definite.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("mass", self.mass)?;
        positive("arm_length", self.arm_length)?;
        positive("thrust_coefficient", self.thrust_coefficient)?;
        positive("motor_max_thrust", self.motor_max_thrust)?;
        non_negative("torque_to_thrust", self.torque_to_thrust)?;
        non_negative("motor_time_constant", self.motor_time_constant)?;
        non_negative("gravity", self.gravity)?;
        for d in self.linear_drag {
            non_negative("linear_drag", d)?;
        }
        for row in self.velocity_moment {
            for v in row {
                finite("velocity_moment", v)?;
            }
        }
        for v in self.torque_offset {
            finite("torque_offset", v)?;
        }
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

    /// Inverse of the inertia (adjugate / determinant); `None` unless validated.
    pub(crate) fn inertia_inverse(&self) -> Option<[[f64; 3]; 3]> {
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

impl Default for QuadrotorParams {
    /// [`QuadrotorParams::crazyflie21_logging`].
    fn default() -> Self {
        Self::crazyflie21_logging()
    }
}

fn det3(j: &[[f64; 3]; 3]) -> f64 {
    j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0])
}

fn libm_sqrt(x: f64) -> f64 {
    <f64 as linalg::Real>::sqrt(x)
}

fn finite(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParamError::NonFinite { field })
    }
}
fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::NotPositive { field })
    }
}
fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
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

#[cfg(feature = "std")]
impl std::error::Error for ParamError {}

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
