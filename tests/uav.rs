//! Tests of `diffdrive::uav` (being written).
