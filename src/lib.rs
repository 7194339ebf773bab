//! # diffdrive
//!
//! Physics and control models for differential-drive mobile robots. This crate
//! re-exports [`diffdrive_core`]; see its documentation for the models, the notes'
//! sections they implement and the errata.
#[doc(inline)]
pub use diffdrive_core::*;
