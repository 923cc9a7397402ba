//! Shared helpers for the flightlog integration tests.
#![allow(dead_code)]

pub mod mutate;
pub mod tolerances;

use std::path::PathBuf;

/// Path of a shared file under the policy of [`testkit::data`]: `None` (skip) when
/// `RFR_DATA` is unset; a failure when it is set but the file is missing, or when `CI` is
/// set without it.
pub fn data_file(rel: &str) -> Option<PathBuf> {
    testkit::data_file(rel, rel)
}

/// The shared flight logs.
pub const FLIGHTS: [&str; 3] = [
    "crazyflie/flights/jana00",
    "crazyflie/flights/jana10",
    "crazyflie/flights/jana20",
];

/// The shared estimator log.
pub const MEKF: &str = "crazyflie/mekf/fr00";
