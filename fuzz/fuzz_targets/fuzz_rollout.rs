//! Fuzz target: see `diffdrive_fuzz::check_rollout` for the properties.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| diffdrive_fuzz::check_rollout(data));
