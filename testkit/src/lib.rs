//! Dev-only helpers shared by the tests, examples and benches of the rfr workspace (never
//! a dependency of library code). Without its default `std` feature only the seeded
//! generator is left, for the no_std benchmark inputs (`bench-inputs`).
//!
//! - [`data_dir`] / [`data_file`]: the one policy for the real Crazyflie data of
//!   `$RFR_DATA` (see the module docs of [`data`]).
//! - [`XorShift`]: the seeded generator of the synthetic test and benchmark inputs.
//! - [`cpu_ns`]: the thread's CPU time, for the CPU-time examples.

#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
pub mod data;
pub mod rng;

#[cfg(feature = "std")]
pub use data::{data_dir, data_file};
pub use rng::XorShift;

/// CPU time consumed by the calling thread so far (ns), from Linux's
/// `/proc/thread-self/schedstat`. Panics where that file does not exist or has another
/// format (the CPU-time examples run on Linux only).
#[cfg(feature = "std")]
pub fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat")
        .unwrap_or_else(|e| panic!("needs Linux /proc/thread-self/schedstat: {e}"));
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("unexpected schedstat format: {s:?}"))
}
