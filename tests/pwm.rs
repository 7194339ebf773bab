//! Tests of `diffdrive::pwm` (being written).
