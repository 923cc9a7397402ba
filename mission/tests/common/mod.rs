//! Helpers shared by the integration tests and examples: the `RFR_DATA` lookup, the
//! figure-8 of the shared data, the path-based replays.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

pub mod replay;

use linalg::Vector3;
use planning::Trajectory;
use std::path::{Path, PathBuf};

/// `RFR_DATA` under the policy of [`testkit::data`]: `None` (after a printed skip reason)
/// when unset; a failure when `CI` is set without it.
pub fn data_dir(test: &str) -> Option<PathBuf> {
    testkit::data_dir(test)
}

/// [`data_dir`] for the tests that fly the shared figure-8.
pub fn rfr_data() -> Option<PathBuf> {
    data_dir("figure-8 trajectory")
}

/// The figure-8 of `$RFR_DATA/trajectories/figure8.csv`, lifted to 1 m and time-scaled
/// by `scale` (0.6 = faster). Panics (test failure) if the file is missing.
pub fn figure8(data: &Path, scale: f64) -> Trajectory<f64, 31> {
    let path = data.join("trajectories").join("figure8.csv");
    let t: Trajectory<f64, 31> =
        planning::csv::read_csv_file(&path).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    t.time_scaled(scale)
        .and_then(|t| t.translated(&Vector3::new(0.0, 0.0, 1.0), 0.0))
        .expect("scaled figure-8")
}
