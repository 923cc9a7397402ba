//! Fuzz target `trajectory_csv`: see `rfr_fuzz_harness::trajectory_csv` for the input and the oracle.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rfr_fuzz_harness::trajectory_csv(data));
