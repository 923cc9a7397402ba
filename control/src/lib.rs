//! Lee geometric controller on SE(3) and Crazyflie power distribution.
//!
//! * [`LeeController`] — position, attitude-only and rate-only modes
//!   ([`Setpoint`]), force/torque output ([`Command`], N and N·m), full feed-forward of
//!   Lee, Leok, McClamroch 2010 or the firmware's version ([`FeedForward`]);
//! * [`flat`] — reference attitude, body rates and angular acceleration from jerk/snap;
//! * [`power`] — thrust/torque → motor forces → PWM as the Crazyflie firmware does,
//!   with optional yaw-first desaturation and battery compensation.
//!
//! Everything is `no_std`, allocation-free, generic over [`linalg::Real`], and never
//! returns NaN: bad input yields a documented safe output and a [`Fault`].
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod flat;
mod gains;
mod lee;
pub mod power;
#[doc(hidden)]
pub mod tolerances;
mod types;

pub use gains::{Config, FeedForward, LeeGains, Params};
pub use lee::{level_attitude, Diagnostics, LeeController};
pub use power::{Mixer, MixerOutput, Mixing};
pub use types::{
    AttitudeSetpoint, Command, Fault, Output, RateSetpoint, Reference, Setpoint, VehicleState,
};

#[cfg(test)]
mod tests;
