//! The one description of the Bitcraze Crazyflie 2.1 that the rest of rfr shares:
//!
//! * [`cf21`] — its physical constants in SI units, each with its source;
//! * [`airframe`] — [`Airframe`], the one parameter type built from them (mass,
//!   inertia, arm, κ, motor limit and thrust coefficient) that `sim`, `control` and
//!   `planning` start from;
//! * [`mixer`] — the X-layout mixer: motor forces → thrust and body torque
//!   ([`XMixer::wrench`]) and back ([`XMixer::forces`], [`InverseX::forces`]);
//! * [`motor`] — the motor maps: `f = kf·rpm²`, force ↔ PWM, the firmware's
//!   thrust(volts) cubic and its inverse for battery compensation;
//! * [`flat`] — differential flatness of the Lee attitude construction: rotation, body
//!   rates and angular acceleration from the flat outputs, and the unit-vector
//!   derivatives every flatness map is built from.
//!
//! `sim` (the plant), `control` (the flight controller and power distribution) and
//! `planning` (the full flatness map of a trajectory) build on it, so a second vehicle
//! is a second constant set here, not an edit in three crates. `no_std`, no heap, no
//! panics; generic over [`linalg::Real`] where it computes.
//!
//! Frames: world z up; body x forward, y left, z up. Motors seen from above: M1
//! front-right (+x, −y), M2 back-right (−x, −y), M3 back-left (−x, +y), M4 front-left
//! (+x, +y); M1 and M3 spin so that their reaction torque is −z, M2 and M4 +z.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod airframe;
pub mod cf21;
pub mod flat;
pub mod mixer;
pub mod motor;
#[cfg(test)]
mod tolerances;

pub use airframe::{Airframe, ParamError};
pub use flat::{flat_attitude, unit_derivs, FlatAttitude, UnitDerivs};
pub use mixer::{InverseX, XMixer};
