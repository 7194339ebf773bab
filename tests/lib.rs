//! Integration tests of the public API, one module per model family.
mod adaptive;
mod battery;
mod dynamics;
mod energy;
mod every_model;
mod fuzz_regressions;
mod hand_point;
mod identification;
mod kinematics;
mod master_slave;
mod motor;
mod pwm;
mod pwm_check;
mod rollout;
mod send_sync;
mod uav;
mod user_model;
