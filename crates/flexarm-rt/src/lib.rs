//! # flexarm-rt — the code that runs on the controller
//!
//! `#![no_std]`, no heap, no `unsafe`. Everything here follows one pattern: coefficients are
//! validated once by a constructor that returns [`Result`] naming the bad parameter; after that
//! the per-tick methods cannot fail, allocate or panic.
//!
//! Units are SI and radians throughout (positions in rad, time in s).
//!
//! | module | what |
//! |---|---|
//! | [`profile`] | rest-to-rest motion profiles with analytic derivatives |
//! | [`command`] | tick-by-tick command generation with the simple and full corrections |
//! | [`shaper`] | input shaping as a command stage: a validated impulse sequence of fixed capacity |
//! | [`discrete`] | runtime compensators: state space, biquads, Tustin and matched pole–zero |
//! | [`signal`] | A/D scaling, tip position, velocity from the accelerometer, D/A quantisation |
//! | [`saturation`] | the velocity limit and anti-windup |
//! | [`watchdog`] | sensor checks, [`Fault`], the controlled stop |
//! | [`controller`] | [`Controller`]: one validated [`Config`], one infallible `step` per tick |
//! | [`real`] | the scalar type [`Real`]: `f64`, or `f32` with the `f32` feature |
#![no_std]
#![forbid(unsafe_code)]

pub mod command;
pub mod controller;
pub mod discrete;
pub mod error;
pub mod profile;
pub mod real;
pub mod saturation;
pub mod shaper;
pub mod signal;
pub mod watchdog;

pub use command::{Command, CommandGenerator, Correction, ServoArm};
pub use controller::{Config, Controller, Inputs, Output, RawInputs, Scheme, Status};
pub use error::Error;
pub use profile::{Derivatives, Profile, ProfileKind};
pub use real::Real;
pub use shaper::Shaper;
pub use watchdog::{Channel, Fault};
