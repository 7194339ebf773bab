//! Fuzz target: see `diffdrive_fuzz::check_motor_pwm` for the properties.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| diffdrive_fuzz::check_motor_pwm(data));
