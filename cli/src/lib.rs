//! Library side of the `rfr` command: scenarios, the simulated mission loop, reports.
//! The binary (`src/main.rs`) is a thin clap front end over these modules.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod meshcat;
pub mod mission;
pub mod plan;
pub mod raster;
pub mod replay;
pub mod report;
pub mod scenario;
pub mod sweep;
