//! Tests of `diffdrive::kinematics` (being written).
