//! # flexarm-rt — the code that runs on the controller
//!
//! `#![no_std]`, no heap, no `unsafe`. Everything here follows one pattern: coefficients are
//! validated once by a constructor that returns [`Result`] naming the bad parameter; after that
//! the per-tick methods cannot fail, allocate or panic.
//!
//! Units are SI and radians throughout (positions in rad, time in s).
#![no_std]
#![forbid(unsafe_code)]

pub mod error;
pub mod profile;

pub use error::Error;
pub use profile::{Derivatives, Profile, ProfileKind};
