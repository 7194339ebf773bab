//! The `diffdrive` package re-exports [`diffdrive_core`]: see its documentation for
//! the models, the notes' sections they implement and the [errata](crate::errata).
//! The README follows; its Rust example is compiled and run as a doctest.
#![doc = include_str!("../README.md")]

#[doc(inline)]
pub use diffdrive_core::*;
