//! Tests of `diffdrive::rollout` (being written).
