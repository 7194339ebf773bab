//! Tests of `diffdrive::dynamics` (being written).
