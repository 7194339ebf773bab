//! Tests of `diffdrive::motor` (being written).
