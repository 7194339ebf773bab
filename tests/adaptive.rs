//! Tests of `diffdrive::adaptive` (being written).
