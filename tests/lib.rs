//! Integration tests of the public API, one module per model family.
mod adaptive;
mod battery;
mod dynamics;
mod fuzz_regressions;
mod hand_point;
mod kinematics;
mod master_slave;
mod motor;
mod pwm;
mod rollout;
mod uav;
