//! Fuzz target `params_toml`: see `rfr_fuzz_harness::params_toml` for the input and the oracle.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rfr_fuzz_harness::params_toml(data));
