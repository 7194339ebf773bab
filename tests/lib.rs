//! Integration tests of the public API, one module per model family.
mod adaptive;
mod battery;
mod dynamics;
mod energy;
mod fuzz_regressions;
mod hand_point;
mod identification;
mod kinematics;
mod master_slave;
mod miri;
mod motor;
mod pwm;
mod pwm_check;
mod rollout;
mod send_sync;
mod uav;
