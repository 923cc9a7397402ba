//! Fuzz target `plan_toml`: see `rfr_fuzz_harness::plan_toml` for the input and the oracle.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rfr_fuzz_harness::plan_toml(data));
