//! System identification of the Crazyflie 2.1 (34.7 g logging configuration) from the
//! shared thrust-stand CSV and uSD flight logs, and k-step validation of the `sim` 3D
//! model on those flights.
//!
//! * [`stand`] — `kf` and the PWM → thrust map (with battery voltage) from the stand.
//! * [`flight`] — a flight log prepared for identification (units, defects handled).
//! * [`fit`] — hover consistency, torque offset, velocity moment and drag by least
//!   squares, leave-one-flight-out residuals.
//! * [`validate`] — k-step prediction against constant-velocity and naive baselines.
//! * [`discover`] — every flight log below a folder.
//! * [`report`] — the `fit` / `validate` commands: parameter file and markdown reports.
//!
//! What it cannot do: identify inertia, arm length, κ or the motor time constant (they
//! come from the parameter set), or anything the logs do not excite.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod discover;
pub mod fit;
pub mod flight;
pub mod lsq;
pub mod report;
pub mod stand;
pub mod tolerances;
pub mod validate;

use std::path::PathBuf;

/// Errors of identification and validation.
#[derive(Debug, thiserror::Error)]
pub enum SysidError {
    /// A log could not be read.
    #[error(transparent)]
    Log(#[from] flightlog::LogError),
    /// The thrust-stand CSV could not be read.
    #[error("{path}: {message}")]
    Csv {
        /// File.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A least-squares problem failed.
    #[error(transparent)]
    Lsq(#[from] lsq::LsqError),
    /// The data do not support the operation.
    #[error("{0}")]
    Data(String),
    /// Parameter file I/O.
    #[error("{0}")]
    Params(String),
    /// Writing a report.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// OS error.
        #[source]
        source: std::io::Error,
    },
}

/// The shared flight logs, relative to the data folder: what the real-data tests require.
/// The commands themselves take every log they find ([`report::discover_flights`]).
pub const FLIGHTS: [&str; 5] = [
    "crazyflie/flights/jana00",
    "crazyflie/flights/jana01",
    "crazyflie/flights/jana10",
    "crazyflie/flights/jana20",
    "crazyflie/flights/jana23",
];
/// Thrust-stand CSV, relative to the data folder.
pub const STAND_CSV: &str = "crazyflie/thrust-stand/cf2.1-stock-prop.csv";
