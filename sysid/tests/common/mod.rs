//! Shared helpers: locating RFR_DATA and running the identification once per test binary.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::OnceLock;
use sysid::report::{self, FlightValidation, Identification};

/// The data folder, or `None` (with a printed skip reason) when RFR_DATA is unset.
/// Fails when RFR_DATA is set but a needed file is missing, or when `CI` is set without
/// it (the policy of [`testkit::data`]).
pub fn data_dir() -> Option<PathBuf> {
    let rels: Vec<&str> = sysid::FLIGHTS
        .iter()
        .copied()
        .chain([sysid::STAND_CSV])
        .collect();
    testkit::data::data_dir_with("sysid real-data test", &rels)
}

/// Identification on the shared data (computed once).
pub fn ident() -> Option<&'static Identification> {
    static ID: OnceLock<Identification> = OnceLock::new();
    let d = data_dir()?;
    Some(ID.get_or_init(|| report::identify(&d).unwrap()))
}

/// Validation on the shared data (computed once).
pub fn validation() -> Option<&'static Vec<FlightValidation>> {
    static V: OnceLock<Vec<FlightValidation>> = OnceLock::new();
    let id = ident()?;
    Some(V.get_or_init(|| report::validate(id).unwrap()))
}
