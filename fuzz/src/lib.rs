//! Fuzz targets of diffdrive (issue 6, item 1). The properties live in `checks.rs`,
//! which the main workspace's `tests/fuzz_regressions.rs` also compiles, so every
//! input kept in `regressions/<target>/` replays in `cargo test`.

#[path = "checks.rs"]
mod checks;

pub use checks::{
    Bytes, check_chassis, check_kinematics_hand, check_motor_pwm, check_rollout, check_uav,
};
