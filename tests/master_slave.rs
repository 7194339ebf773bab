//! Tests of `diffdrive::master_slave` (being written).
