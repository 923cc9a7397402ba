//! Fuzz target `flightlog_parse`: see `rfr_fuzz_harness::flightlog_parse` for the input and the oracle.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rfr_fuzz_harness::flightlog_parse(data));
