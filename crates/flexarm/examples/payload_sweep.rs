//! A payload sweep in code: the arm's mass from 0.3 to 1.2 kg while the correction is designed
//! for the paper's 0.6 kg, for each correction, on the quintic (45 deg in 1.75 s), through
//! `run::evaluate` with one reused buffer. Prints the residual vibration: the full correction
//! cancels it at the design mass, and for heavier payloads it grows with the payload error
//! (for lighter arms it is not monotonic: the mismatch's transient ends at a different phase
//! of the faster mode).
//!
//! ```text
//! cargo run -q -p flexarm --example payload_sweep
//! ```
//!
//! The test suite runs `sweep()` (`tests/integration/examples.rs`) and checks its numbers.

use flexarm::command::Profile;
use flexarm::feedforward::Correction;
use flexarm::plant::{Apparatus, Arm};
use flexarm::response::SimResult;
use flexarm::scenario::Scenario;

/// The masses swept (kg).
pub const MASSES_KG: [f64; 10] = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2];
/// The corrections compared.
pub const CORRECTIONS: [Correction; 3] = [Correction::None, Correction::Simple, Correction::Full];

/// `residual[c][i]`: the residual vibration (deg) for `CORRECTIONS[c]` at `MASSES_KG[i]`.
pub fn sweep() -> Result<Vec<Vec<f64>>, flexarm::Error> {
    let paper = flexarm::paper::apparatus();
    let base = Scenario::builder()
        .command(Profile::quintic(45f64.to_radians(), 1.75)?)
        .design_model(paper);
    let mut out = SimResult::default(); // one buffer for every run
    let mut residual = Vec::new();
    for correction in CORRECTIONS {
        let mut row = Vec::new();
        for m in MASSES_KG {
            let plant = Apparatus {
                arm: Arm::new(m, paper.arm.stiffness_n_per_m(), paper.arm.damping_ratio())?,
                ..paper
            };
            let s = base.clone().plant(plant).correction(correction).build()?;
            let e = flexarm::run::evaluate(&s, &mut out)?;
            let metrics = e.metrics.expect("the servo-position loop is always stable");
            row.push(metrics.residual_vibration_deg);
        }
        residual.push(row);
    }
    Ok(residual)
}

/// Prints the residual vibration per payload and correction.
pub fn main() -> Result<(), flexarm::Error> {
    let residual = sweep()?;
    println!("residual vibration [deg], correction designed for 0.6 kg");
    print!("{:>8}", "m [kg]");
    for c in CORRECTIONS {
        print!("{:>12}", c.name());
    }
    println!();
    for (i, m) in MASSES_KG.iter().enumerate() {
        print!("{m:>8.2}");
        for row in &residual {
            print!("{:>12.4}", row[i]);
        }
        println!();
    }
    Ok(())
}
