//! The work the instruction-count guard measures (`.ci/icount`): run under
//! `valgrind --tool=callgrind --toggle-collect='*measured_*'`, so that only the measured
//! functions count. `cargo run --release -p flexarm --example icount -- TASK` with TASK one of
//! `simulate` (the paper scenario: Fig. 6, 5 s at 1 ms, with its metrics), `analyze` (its loop's
//! analysis) and `sweep_row` (one typed sweep combination: made, validated, simulated, metrics).

use flexarm::feedforward::Correction;
use flexarm::scenario::Scenario;
use flexarm::sweep::Sweep;
use std::hint::black_box;

#[inline(never)]
fn measured_simulate(s: &Scenario) {
    let r = flexarm::run::simulate(s)
        .map(flexarm::run::Simulation::into_response)
        .expect("the paper scenario runs");
    black_box(flexarm::run::metrics(&r, s).expect("its metrics"));
}

#[inline(never)]
fn measured_analyze(s: &Scenario) {
    black_box(flexarm::run::analyze(s).expect("the paper loop analyses"));
}

#[inline(never)]
fn measured_sweep_row(sw: &Sweep) {
    black_box(sw.evaluate(1).expect("the combination runs"));
}

fn main() {
    let s = Scenario::builder()
        .correction(Correction::Simple)
        .build()
        .expect("the paper's spline takes the simple correction");
    let task = std::env::args().nth(1).unwrap_or_default();
    match task.as_str() {
        "simulate" => measured_simulate(black_box(&s)),
        "analyze" => measured_analyze(black_box(&s)),
        "sweep_row" => {
            let sw = Sweep::over(&s)
                .vary("arm.mass_kg", [0.6, 0.9])
                .build()
                .expect("a valid sweep");
            measured_sweep_row(black_box(&sw));
        }
        other => {
            eprintln!("unknown task `{other}`: simulate, analyze or sweep_row");
            std::process::exit(2);
        }
    }
}
