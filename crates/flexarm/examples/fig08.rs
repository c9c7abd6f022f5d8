//! The paper's Fig. 8 in code: the quintic (45 deg in 1.75 s) with the full correction, on the
//! paper's apparatus, simulated exactly; prints its metrics.
//!
//! ```text
//! cargo run -q -p flexarm --example fig08
//! ```
//!
//! The test suite runs `fig08()` (`tests/integration/examples.rs`) and checks its numbers.

use flexarm::command::Profile;
use flexarm::feedforward::Correction;
use flexarm::metrics::Metrics;
use flexarm::scenario::Scenario;

/// Builds Fig. 8's scenario and returns its metrics.
pub fn fig08() -> Result<Metrics, flexarm::Error> {
    let s = Scenario::builder()
        .name("Quintic, full correction (Fig. 8)")
        .command(Profile::quintic(45f64.to_radians(), 1.75)?)
        .correction(Correction::Full)
        .build()?;
    let r = flexarm::run::simulate(&s)?;
    flexarm::run::metrics(r.response(), &s)
}

/// Prints Fig. 8's metrics.
pub fn main() -> Result<(), flexarm::Error> {
    let m = fig08()?;
    println!("Fig. 8: quintic, full correction");
    println!("  residual vibration   {:.6} deg", m.residual_vibration_deg);
    println!("  overshoot            {:.6} deg", m.overshoot_deg);
    println!("  max tracking error   {:.6} deg", m.max_tracking_error_deg);
    if let Some(t) = m.settling_time_s {
        println!("  settling time        {t:.3} s");
    }
    Ok(())
}
