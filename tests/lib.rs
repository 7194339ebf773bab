//! Integration tests of the public API, one module per model family.
mod motor;
mod pwm;
mod battery;
mod adaptive;
mod kinematics;
mod dynamics;
mod master_slave;
mod hand_point;
mod uav;
mod rollout;
