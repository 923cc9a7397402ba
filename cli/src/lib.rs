//! Library side of the `rfr` command: reports (plots, HTML, CSV) and MeshCat. The
//! missions, replays and sweeps are the `mission` crate's; the binary (`src/main.rs`) is
//! a clap front end over both.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod meshcat;
pub mod raster;
pub mod report;

/// `rfr plan`'s file format and planner (the `mission` crate's; re-exported for the
/// fuzz harness).
pub use mission::plan;
