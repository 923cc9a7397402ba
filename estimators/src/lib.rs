//! Mahony, Madgwick and the multiplicative EKF (MEKF) of the Crazyflie.
//!
//! * [`mahony::Mahony`] — explicit complementary filter with gyro-bias integral
//!   (Mahony, Hamel, Pflimlin 2008), the firmware's default gains;
//! * [`madgwick::Madgwick`] — gradient-descent orientation filter (Madgwick 2010);
//! * [`mekf::Mekf`] — the Crazyflie's 9-state error-state Kalman filter (position world,
//!   velocity body, attitude error) with code-generated Jacobians ([`generated`], from
//!   `codegen/rfr_codegen/mekf.py`), scalar Joseph-form updates, gating and the
//!   attitude reset of Mueller, Hehn, D'Andrea (2015);
//! * [`units`] — the one place where Crazyflie log/firmware units become SI.
//!
//! Everything is `no_std`, allocation-free and generic over [`linalg::Real`] (the
//! replays of real logs are the `mission` crate's). None of the filters estimate accelerometer bias or use the
//! magnetometer; the complementary filters estimate attitude only.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod error;
#[rustfmt::skip]
#[allow(missing_docs)]
pub mod generated;
pub mod madgwick;
pub mod mahony;
pub mod mekf;
#[doc(hidden)]
pub mod tolerances;
pub mod units;

pub use error::FilterError;
pub use madgwick::Madgwick;
pub use mahony::Mahony;
pub use mekf::{Mekf, MekfConfig, UpdateOutcome};
