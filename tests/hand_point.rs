//! Tests of `diffdrive::hand_point` (being written).
