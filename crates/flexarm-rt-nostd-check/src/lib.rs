//! A `#![no_std]` staticlib that links `flexarm-rt` and calls its controller through the safe
//! Rust API. Its only purpose is the build: if anything pulls in `std`, std's panic handler
//! collides with the one below and the build fails.
#![no_std]
#![forbid(unsafe_code)]

use flexarm_rt::{Config, Controller, Correction, Inputs, Profile, Scheme};

/// Runs the paper's P-D forward controller with the full correction for `ticks` ticks against a
/// tip held at rest and returns the last velocity command (rad/s), or NaN if the configuration
/// is refused.
pub fn run_pd_forward(ticks: u32) -> f64 {
    let deg = core::f64::consts::PI / 180.0;
    let Ok(profile) = Profile::quintic(45.0 * deg, 1.75) else {
        return f64::NAN;
    };
    let cfg: Config = Config::paper(Scheme::PAPER_PD_FORWARD, profile, Correction::Full);
    let Ok(mut c) = Controller::try_new(cfg) else {
        return f64::NAN;
    };
    let mut drive = 0.0;
    for k in 0..ticks {
        drive = c
            .step(&Inputs {
                sequence: k,
                ..Inputs::default()
            })
            .drive;
    }
    drive
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    loop {}
}
