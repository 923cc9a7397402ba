//! Fuzz target `firmware_measurements`: see `rfr_fuzz_harness::firmware_measurements` for the input and the oracle.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rfr_fuzz_harness::firmware_measurements(data));
