//! # diffdrive-core
//!
//! Physics and control models for differential-drive mobile robots, after R. W. Beard,
//! *Mathematical Models for Mobile Robots* (BYU, 2002) — "the notes" below — in
//! consistent SI units, with the notes' errata corrected (see [`errata`]). Every model's
//! equations, section by section, are on the [`models`] page.
//!
//! | notes | module |
//! |---|---|
//! | §2 DC motor with gear head, wheel-load inertia | [`motor`] |
//! | §2 without neglecting the armature inductance | [`inductive_motor`] |
//! | §3 pulse-width modulation | [`pwm`] |
//! | §4 batteries | [`battery`] |
//! | §4 with internal resistance, a falling open-circuit voltage and brown-out | [`battery_load`] |
//! | §5 rigid-body dynamics | [`dynamics`] |
//! | §6 kinematics and linearisation | [`kinematics`] |
//! | §7 master-slave wheels | [`master_slave`] |
//! | §8 feedback linearisation of the hand point | [`hand_point`] |
//! | §9 UAV emulation | [`uav`] |
//! | wheel odometry, SE(2) exp/log | [`odometry`] |
//! | command limits (ROS 2 semantics), wheel desaturation | [`limits`] |
//! | unequal wheel radii, track multiplier, their estimation | [`calibration`] |
//! | integrators | [`integrate`], [`adaptive`] |
//! | one model body for one robot and for SIMD lanes | [`lanes`] |
//! | discrete controllers of a whole batch (a user's, e.g. from Python), closed-loop through them | [`policy`] |
//! | models of runtime size evaluated for a whole batch (a user's vectorised function) | [`batch`] |
//! | exact linearisation of every model (dual numbers on its generic definition) | [`linearize`] |
//! | a kinematic controller driving the dynamic models through wheel-speed loops | [`cascade`] |
//! | batched rollouts | [`rollout`]; their benchmark workloads: [`benchmarks`] |
#![warn(missing_docs)]

pub mod adaptive;
pub mod batch;
pub mod battery;
pub mod battery_load;
pub mod calibration;
pub mod cascade;
pub mod dynamics;
pub mod energy;
pub mod error;
pub mod hand_point;
pub mod identification;
pub mod inductive_motor;
pub mod integrate;
pub mod kinematics;
pub mod lanes;
pub mod limits;
pub mod linearize;
pub mod master_slave;
pub mod motor;
pub mod odometry;
pub mod policy;
pub mod pwm;
pub mod pwm_check;
pub mod rollout;
pub mod uav;

#[doc = include_str!("../doc/models.md")]
pub mod models {}

#[doc = include_str!("../doc/errata.md")]
pub mod errata {}

#[doc = include_str!("../doc/benchmarks.md")]
pub mod benchmarks {}

// The crate's README (its crates.io page) is compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub use error::{Error, Result};
pub use integrate::{Controller, Dynamics, Euler, Exact, ExactStep, FixedStep, Input, Rk4, State};
pub use lanes::{Gather, Lanes, Real, SinCos};
