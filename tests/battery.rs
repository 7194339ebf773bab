//! Tests of `diffdrive::battery` (being written).
