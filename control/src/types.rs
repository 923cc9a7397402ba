//! Inputs and outputs of the controller: vehicle state, setpoints, command.

use linalg::{Quaternion, Real, Vector3};

/// The vehicle state the controller acts on (SI units, world frame z up).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VehicleState<T: Real> {
    /// Position in the world frame (m).
    pub position: Vector3<T>,
    /// Velocity in the world frame (m/s).
    pub velocity: Vector3<T>,
    /// Attitude, body → world (unit quaternion; re-normalised by the controller).
    pub attitude: Quaternion<T>,
    /// Angular velocity in the body frame (rad/s).
    pub angular_velocity: Vector3<T>,
}

impl<T: Real> VehicleState<T> {
    /// At rest at `position`, level, yaw 0.
    pub fn at_rest(position: Vector3<T>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            attitude: Quaternion::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.position.is_finite()
            && self.velocity.is_finite()
            && self.attitude.is_finite()
            && self.angular_velocity.is_finite()
    }
}

/// A full-state reference: flat outputs (position, yaw) and their derivatives.
///
/// `angular_velocity` / `angular_acceleration` are those of the *reference* attitude in
/// its own body frame, as a differential-flatness module computes them. When they are
/// `None` the controller derives them itself from acceleration, jerk, snap and the yaw
/// derivatives ([`crate::flat`]); when `snap` is `None` the angular acceleration
/// feed-forward is zero (the firmware's jerk-only approximation).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Reference<T: Real> {
    /// Position (m).
    pub position: Vector3<T>,
    /// Velocity (m/s).
    pub velocity: Vector3<T>,
    /// Acceleration (m/s²), used as feed-forward.
    pub acceleration: Vector3<T>,
    /// Jerk (m/s³), for the angular-velocity feed-forward.
    pub jerk: Vector3<T>,
    /// Snap (m/s⁴), for the angular-acceleration feed-forward; `None` if unknown.
    pub snap: Option<Vector3<T>>,
    /// Yaw ψ (rad).
    pub yaw: T,
    /// ψ̇ (rad/s).
    pub yaw_rate: T,
    /// ψ̈ (rad/s²).
    pub yaw_acceleration: T,
    /// Reference body angular velocity (rad/s), if precomputed by flatness.
    pub angular_velocity: Option<Vector3<T>>,
    /// Reference body angular acceleration (rad/s²), if precomputed by flatness.
    pub angular_acceleration: Option<Vector3<T>>,
}

impl<T: Real> Reference<T> {
    /// Hold a position with yaw ψ (all derivatives zero).
    pub fn hover(position: Vector3<T>, yaw: T) -> Self {
        Self {
            position,
            yaw,
            snap: Some(Vector3::zeros()),
            ..Self::default()
        }
    }

    /// True when every present entry is finite.
    pub fn is_finite(&self) -> bool {
        let opt = |v: &Option<Vector3<T>>| v.as_ref().is_none_or(|v| v.is_finite());
        self.position.is_finite()
            && self.velocity.is_finite()
            && self.acceleration.is_finite()
            && self.jerk.is_finite()
            && opt(&self.snap)
            && self.yaw.is_finite()
            && self.yaw_rate.is_finite()
            && self.yaw_acceleration.is_finite()
            && opt(&self.angular_velocity)
            && opt(&self.angular_acceleration)
    }
}

/// Attitude-only setpoint (manual flight, tests): desired attitude and collective thrust.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AttitudeSetpoint<T: Real> {
    /// Desired attitude, body → world.
    pub attitude: Quaternion<T>,
    /// Desired angular velocity in the desired body frame (rad/s).
    pub angular_velocity: Vector3<T>,
    /// Desired angular acceleration in the desired body frame (rad/s²).
    pub angular_acceleration: Vector3<T>,
    /// Collective thrust (N), passed through unchanged (then limited).
    pub thrust: T,
}

/// Rate-only setpoint: body angular velocity and collective thrust.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RateSetpoint<T: Real> {
    /// Desired body angular velocity (rad/s).
    pub angular_velocity: Vector3<T>,
    /// Collective thrust (N).
    pub thrust: T,
}

/// What the controller is asked to track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setpoint<T: Real> {
    /// Full position/yaw tracking (position and attitude loops).
    Position(Reference<T>),
    /// Attitude loop only.
    Attitude(AttitudeSetpoint<T>),
    /// Angular-rate loop only.
    Rate(RateSetpoint<T>),
}

impl<T: Real> Setpoint<T> {
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Setpoint::Position(r) => r.is_finite(),
            Setpoint::Attitude(a) => {
                a.attitude.is_finite()
                    && a.angular_velocity.is_finite()
                    && a.angular_acceleration.is_finite()
                    && a.thrust.is_finite()
            }
            Setpoint::Rate(r) => r.angular_velocity.is_finite() && r.thrust.is_finite(),
        }
    }
}

/// Why a step was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A state entry is NaN/∞, or the attitude quaternion has (near) zero norm.
    NonFiniteState,
    /// A setpoint entry is NaN/∞, or the attitude setpoint has (near) zero norm.
    NonFiniteSetpoint,
    /// `dt` is zero, negative or not finite.
    BadDt,
    /// The computation overflowed (e.g. absurd gains or state) to a non-finite value.
    NonFiniteOutput,
}

/// The controller's command: collective thrust and body torque (force/torque mode).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Command<T: Real> {
    /// Collective thrust along body z (N), within `[0, Params::max_thrust]`.
    pub thrust: T,
    /// Body torque (N·m).
    pub torque: Vector3<T>,
}

impl<T: Real> Command<T> {
    /// Zero thrust, zero torque (motors off).
    pub fn zero() -> Self {
        Self {
            thrust: T::ZERO,
            torque: Vector3::zeros(),
        }
    }
}

/// One step's result: the command actually to apply, and the fault if the inputs were
/// rejected (then `command` is the documented safe output, see [`crate::LeeController`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T: Real> {
    /// Command to apply (always finite).
    pub command: Command<T>,
    /// `Some` when this step's input was rejected.
    pub fault: Option<Fault>,
}
