//! Designing arm-tip feedback for one's own arm: m = 0.35 kg, k = 20 N/m, ζ = 0.02 on the
//! paper's servo. The double lead (1 + a s)² in the feedback path (Eq. 18) is tuned by a short
//! scan of a: the phase margin grows with a, but so does the lag of the tip behind the command
//! (more derivative in the feedback), so the design takes the smallest a whose loop is stable
//! with at least [`TARGET_PHASE_MARGIN_DEG`]. The chosen loop is analysed (margins, closed-loop
//! poles) and simulated following a 45 deg ramp.
//!
//! ```text
//! cargo run -q -p flexarm --example tip_feedback_design
//! ```
//!
//! The test suite runs `design()` (`tests/integration/examples.rs`) and checks its numbers.

use flexarm::command::Profile;
use flexarm::feedback::FeedbackScheme;
use flexarm::freq::Analysis;
use flexarm::metrics::Metrics;
use flexarm::plant::{Apparatus, Arm};
use flexarm::scenario::Scenario;

/// The phase margin the design asks for (deg).
pub const TARGET_PHASE_MARGIN_DEG: f64 = 60.0;

/// The design and what it achieves.
pub struct Design {
    /// The chosen lead a (s).
    pub lead_s: f64,
    /// Its phase margin (deg).
    pub phase_margin_deg: f64,
    /// The continuous loop's analysis: margins, closed-loop poles, Nyquist.
    pub analysis: Analysis,
    /// The metrics of the simulated ramp.
    pub metrics: Metrics,
}

/// The smallest phase margin over the loop's gain crossovers (deg); −∞ if it has none.
pub fn phase_margin_deg(a: &Analysis) -> f64 {
    let c = &a.margins.gain_crossovers;
    if c.is_empty() {
        return f64::NEG_INFINITY;
    }
    c.iter()
        .map(|c| c.phase_margin_deg)
        .fold(f64::INFINITY, f64::min)
}

/// Scans the lead, keeps the first stable loop with the target phase margin, analyses and
/// simulates it.
pub fn design() -> Result<Design, flexarm::Error> {
    let plant = Apparatus {
        arm: Arm::new(0.35, 20.0, 0.02)?,
        ..flexarm::paper::apparatus()
    };
    let base = Scenario::builder()
        .name("my arm, double lead")
        .plant(plant)
        .command(Profile::ramp(45f64.to_radians(), 1.5)?)
        .duration_s(8.0);
    // Scan a = 0.05 … 0.60 s; keep the first stable loop with the target phase margin.
    let mut chosen: Option<(f64, f64, Analysis)> = None;
    for i in 1..=12 {
        let lead_s = 0.05 * f64::from(i);
        let s = base
            .clone()
            .feedback(FeedbackScheme::DoubleLead { lead_s })
            .build()?;
        let a = flexarm::run::analyze(&s)?;
        let pm = phase_margin_deg(&a);
        if a.stable && pm >= TARGET_PHASE_MARGIN_DEG {
            chosen = Some((lead_s, pm, a));
            break;
        }
    }
    let (lead_s, phase_margin_deg, analysis) = chosen.ok_or_else(|| {
        flexarm::Error::invalid(
            "lead_s",
            "no lead in the scan gives a stable loop with the target phase margin",
        )
    })?;
    let s = base
        .feedback(FeedbackScheme::DoubleLead { lead_s })
        .build()?;
    let r = flexarm::run::simulate(&s)?;
    let metrics = flexarm::run::metrics(r.response(), &s)?;
    Ok(Design {
        lead_s,
        phase_margin_deg,
        analysis,
        metrics,
    })
}

/// Prints the design, its analysis and the simulated ramp's metrics.
pub fn main() -> Result<(), flexarm::Error> {
    let d = design()?;
    println!("double lead for m = 0.35 kg, k = 20 N/m, ζ = 0.02");
    println!(
        "  a = {:.2} s, phase margin {:.1} deg",
        d.lead_s, d.phase_margin_deg
    );
    println!(
        "  least phase {:.1} deg at {:.2} rad/s",
        d.analysis.margins.min_phase_deg, d.analysis.margins.min_phase_rad_s
    );
    println!("  closed-loop poles:");
    for p in &d.analysis.closed_loop_poles {
        println!(
            "    {:+.3} {:+.3}j  (ω_n {:.2} rad/s, ζ {:.3})",
            p.re, p.im, p.natural_frequency_rad_s, p.damping_ratio
        );
    }
    println!(
        "  ramp: max tracking error {:.3} deg, residual vibration {:.2e} deg",
        d.metrics.max_tracking_error_deg, d.metrics.residual_vibration_deg
    );
    Ok(())
}
