//! Attitude, body rates and body angular acceleration of a reference from its flat
//! outputs (position derivatives and yaw), for the Lee attitude construction.
//!
//! The map lives in the `vehicle` crate ([`vehicle::flat`], with its derivation and
//! tests); this module keeps the path `control::flat` the controller's users know.

pub(crate) use vehicle::flat::flat_attitude_sc;
pub use vehicle::flat::{flat_attitude, FlatAttitude};
