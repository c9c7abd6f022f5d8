//! Identification of long logs, timed (docs/performance.md, "Identification of long logs"):
//! `cargo run --release -p flexarm --example identify_long -- SECONDS...` simulates the paper's
//! Fig. 6 move (spline, simple correction) logged at 1 ms for each duration given (default
//! 5, 60, 600, 1000 s: 5 001 … 1 000 001 rows), noise-free and at 1 % noise, identifies it and
//! prints the estimates, their relative errors, the verdict and the time `identify` took.

use flexarm::feedforward::Correction;
use flexarm::identify::{identify, Log, Options};
use flexarm::scenario::Scenario;
use std::time::Instant;

fn main() {
    let mut durations: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    if durations.is_empty() {
        durations = vec![5.0, 60.0, 600.0, 1000.0];
    }
    for d in durations {
        let s = Scenario::builder()
            .correction(Correction::Simple)
            .duration_s(d)
            .build()
            .expect("scenario");
        let p = s.plant();
        let truth = [
            p.servo.time_constant_s(),
            p.servo.gain_per_s(),
            p.arm.omega_a_rad_s(),
            p.arm.damping_ratio(),
        ];
        let r = flexarm::run::simulate(&s)
            .expect("simulate")
            .into_response();
        for noise in [0.0, 0.01] {
            let log = Log::synthetic(&r, noise, 7).expect("log");
            let (t0, c0) = (Instant::now(), cpu_s());
            let id = identify(&log, Options::default());
            let el = t0.elapsed().as_secs_f64();
            let cpu = cpu_s() - c0;
            match id {
                Ok(id) => {
                    let got = [
                        id.time_constant_s,
                        id.gain_per_s,
                        id.omega_a_rad_s.expect("arm"),
                        id.damping_ratio.expect("arm"),
                    ];
                    let errs: Vec<String> = got
                        .iter()
                        .zip(truth)
                        .map(|(e, t)| {
                            let ci = e.ci95.map_or("no interval".into(), |[a, b]| {
                                format!("±{:.2e}", (b - a) / 2.0 / e.value)
                            });
                            format!("{:+.2e} ({ci})", e.value / t - 1.0)
                        })
                        .collect();
                    println!(
                        "{d} s, {} rows, noise {noise}: {el:.3} s wall, {cpu:.3} s CPU, iterations {:?}, errors τ_d G ω_a ζ_a: {}",
                        log.len(),
                        id.iterations,
                        errs.join(", ")
                    );
                }
                Err(e) => println!(
                    "{d} s, {} rows, noise {noise}: {el:.3} s wall, {cpu:.3} s CPU, refused: {e}",
                    log.len()
                ),
            }
        }
    }
}

/// This thread's CPU time (s), from /proc/thread-self/schedstat (Linux; 0 elsewhere): the
/// machine is shared, so wall time overstates the work.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}
