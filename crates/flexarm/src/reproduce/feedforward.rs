//! The feedforward part of the paper (Figs. 4–8): servo-position feedback with the command sent
//! as it is, with the simple correction (Eq. 13) and with the full correction (Eqs. 15–16), on
//! the paper's apparatus (its Table) without any tuning.
//!
//! The paper mixes simulation and experiment: Fig. 4 is simulated, Figs. 5, 6 and 8 are
//! experimental runs on the real arm, and several statements about Fig. 7 were "observed". Each
//! [`Claim`] says which, and where the single-mode linear model cannot agree, why.

use super::{Agreement, Claim, FigureData, Reproduction, TimeFigure};
use crate::command::Profile;
use crate::feedforward::Correction;
use crate::metrics::Metrics;
use crate::response::SimResult;
use crate::scenario::Scenario;
use crate::{Error, DEG_PER_RAD, RAD_PER_DEG};

/// The paper's spline: 120 deg/s² for 0.25 s, 30 deg/s for 1.25 s, 45 deg in 1.75 s.
fn spline() -> Profile {
    Profile::quadratic_spline(45.0 * RAD_PER_DEG, 1.75, 120.0 * RAD_PER_DEG)
        .expect("the paper's spline is valid")
}

/// The paper's Eq. 14: 45 deg in 1.75 s.
fn quintic() -> Profile {
    Profile::quintic(45.0 * RAD_PER_DEG, 1.75).expect("the paper's quintic is valid")
}

/// The paper's scenario with another name, command and correction (5 s at 1 ms).
fn scenario(name: &str, command: Profile, correction: Correction) -> Scenario {
    let mut s = Scenario::paper_default();
    s.name = name.into();
    s.command = command;
    s.correction = correction;
    s
}

/// The scenarios of the figures: `(id, title, note, scenario)`.
pub fn figure_scenarios() -> Vec<(&'static str, &'static str, &'static str, Scenario)> {
    vec![
        (
            "fig04",
            "Fig. 4 — Simulated response to quadratic spline (no correction)",
            "The paper's Fig. 4 is its simulation; Fig. 5 is the same run on the real arm (not reproduced separately: the model has one curve per run).",
            scenario("Quadratic spline, no correction (Fig. 4)", spline(), Correction::None),
        ),
        (
            "fig06",
            "Fig. 6 — Quadratic spline with simple conditioning (Eq. 13)",
            "The paper's Fig. 6 is an experimental run; this is the model's prediction.",
            scenario("Quadratic spline, simple correction (Fig. 6)", spline(), Correction::Simple),
        ),
        (
            "fig07",
            "Fig. 7 — Response to polynomial (Eq. 14, no correction)",
            "The paper's Fig. 7 (simulation or experiment: the text does not say).",
            scenario("Quintic polynomial, no correction (Fig. 7)", quintic(), Correction::None),
        ),
        (
            "fig07_simple",
            "Fig. 7 variant — Polynomial with simple conditioning (Eq. 13)",
            "Described in the text of the paper (no figure): \"only a slight reduction of the arm vibration was observed\".",
            scenario("Quintic polynomial, simple correction (Fig. 7 variant)", quintic(), Correction::Simple),
        ),
        (
            "fig08",
            "Fig. 8 — Polynomial with full conditioning (Eqs. 15–16)",
            "The paper's Fig. 8 is an experimental run; this is the model's prediction.",
            scenario("Quintic polynomial, full correction (Fig. 8)", quintic(), Correction::Full),
        ),
    ]
}

struct Run {
    scenario: Scenario,
    result: SimResult,
    metrics: Metrics,
}

impl Run {
    /// The sample nearest `t` (s).
    fn at(&self, t: f64) -> usize {
        ((t / self.scenario.simulation.step_s).round() as usize).min(self.result.len() - 1)
    }

    /// The servo's largest excursion beyond the target (deg).
    fn servo_overshoot_deg(&self) -> f64 {
        let d = self.scenario.command.distance_rad();
        self.result
            .servo_rad()
            .iter()
            .map(|&x| x - d)
            .fold(0.0, f64::max)
            * DEG_PER_RAD
    }

    /// The arm's peak-to-peak over the residual window (deg).
    fn residual_peak_to_peak_deg(&self) -> f64 {
        2.0 * self.metrics.residual_vibration_deg
    }

    /// The largest lead of the corrected command over the desired one, max(y_cor − y_c) (deg).
    fn max_lead_deg(&self) -> f64 {
        self.result
            .corrected_command_rad()
            .iter()
            .zip(self.result.command_rad())
            .map(|(a, b)| a - b)
            .fold(f64::NEG_INFINITY, f64::max)
            * DEG_PER_RAD
    }
}

#[allow(clippy::too_many_arguments)]
fn numeric(
    id: &str,
    figure: &str,
    quantity: &str,
    paper: &str,
    paper_value: f64,
    simulated: f64,
    unit: &str,
    tolerance: f64,
    explanation: String,
) -> Claim {
    let agreement = if (simulated - paper_value).abs() <= tolerance {
        Agreement::Agrees
    } else {
        Agreement::Disagrees
    };
    Claim {
        id: id.into(),
        figure: figure.into(),
        quantity: quantity.into(),
        paper: paper.into(),
        paper_value: Some(paper_value),
        simulated_value: Some(simulated),
        unit: unit.into(),
        tolerance: Some(tolerance),
        agreement,
        explanation,
    }
}

/// A claim without a number in the paper, checked by a stated criterion on a simulated value.
fn criterion(
    id: &str,
    figure: &str,
    quantity: &str,
    paper: &str,
    simulated: Option<f64>,
    unit: &str,
    holds: Option<bool>,
    explanation: String,
) -> Claim {
    Claim {
        id: id.into(),
        figure: figure.into(),
        quantity: quantity.into(),
        paper: paper.into(),
        paper_value: None,
        simulated_value: simulated,
        unit: unit.into(),
        tolerance: None,
        agreement: match holds {
            Some(true) => Agreement::Agrees,
            Some(false) => Agreement::Disagrees,
            None => Agreement::Qualitative,
        },
        explanation,
    }
}

/// Runs Figs. 4, 6, 7 (with its simple-correction variant) and 8 and checks the paper's
/// feedforward claims against them.
///
/// ```
/// let r = flexarm::reproduce::feedforward::run().unwrap();
/// assert_eq!(r.figures.len(), 5);
/// let lag = r.claims.iter().find(|c| c.id == "fig04_velocity_lag").unwrap();
/// assert!((lag.simulated_value.unwrap() - 8.8).abs() < 0.2); // the paper's 30/G = 8.8 deg
/// ```
///
/// # Errors
/// Propagates simulation errors (none are expected: the scenarios are the paper's).
pub fn run() -> Result<Reproduction, Error> {
    let mut figures = Vec::new();
    let mut runs = Vec::new();
    for (id, title, note, s) in figure_scenarios() {
        let result = crate::run::simulate(&s)?.into_response();
        let m = crate::run::metrics(&result, &s)?;
        figures.push(FigureData::Time(TimeFigure {
            id: id.into(),
            title: title.into(),
            note: note.into(),
            scenario: s.clone(),
            result: result.clone(),
            metrics: m,
        }));
        runs.push(Run {
            scenario: s,
            result,
            metrics: m,
        });
    }
    let [f4, f6, f7, f7s, f8] = [&runs[0], &runs[1], &runs[2], &runs[3], &runs[4]];
    let g = f4.scenario.plant.servo.gain_per_s();
    let band_deg = f4.scenario.metrics.settling_band_rad * DEG_PER_RAD;
    let mut claims = Vec::new();

    // Fig. 4 / 5.
    claims.push(numeric(
        "fig04_velocity_lag",
        "Fig. 4",
        "servo velocity lag behind the cruising command (30 deg/s)",
        "E_ss = 30/G = 8.8 deg",
        8.8,
        // The built-in figures run 5 s, past every cruise: the lag is always measured (a
        // missing one would fail the claim, as NaN).
        f4.metrics.velocity_lag_deg.unwrap_or(f64::NAN),
        "deg",
        0.2,
        format!(
            "The paper's value is the steady-state formula 30/G = {:.2} deg. The simulated lag is the largest command − servo over the 1.25 s cruise; the servo's slow pole (−3.46 rad/s) has not quite settled when the cruise ends, hence slightly less. Source: the paper's simulation (Fig. 4) and formula.",
            30.0 / g
        ),
    ));
    claims.push(numeric(
        "fig04_servo_no_overshoot",
        "Fig. 4",
        "servo overshoot beyond the 45 deg target",
        "the drive does not overshoot",
        0.0,
        f4.servo_overshoot_deg(),
        "deg",
        0.01,
        "The position loop is overdamped (ζ_d = 3.83, real poles −3.46 and −196.5 rad/s), so the servo approaches 45 deg from below. Source: the paper's simulation (Fig. 4) and experiment (Fig. 5).".into(),
    ));
    claims.push(numeric(
        "fig04_arm_overshoot",
        "Fig. 4",
        "arm overshoot beyond the 45 deg target",
        "about 3.0 deg",
        3.0,
        f4.metrics.overshoot_deg,
        "deg",
        0.5,
        format!(
            "The linear model's arm peaks {:.2} deg beyond the target. The paper's \"about 3.0 deg\" matches instead the arm's peak-to-peak swing after the motion ({:.2} deg over the last second) or its largest deflection from the servo during the move ({:.2} deg); its figures are missing from the text, so which one it measured cannot be checked. The model is not tuned to match. Source: the paper's simulation (Fig. 4), confirmed by experiment (Fig. 5).",
            f4.metrics.overshoot_deg,
            f4.residual_peak_to_peak_deg(),
            max_deflection_deg(&f4.result)
        ),
    ));
    claims.push(criterion(
        "fig04_keeps_oscillating",
        "Fig. 4",
        "the arm keeps oscillating after the motion (ζ_a = 0.01)",
        "continues to oscillate",
        Some(f4.metrics.residual_vibration_deg),
        "deg",
        Some(f4.metrics.residual_vibration_deg > band_deg),
        format!(
            "Criterion: residual vibration (half peak-to-peak over {:.0}–{:.0} s) larger than the {band_deg} deg settling band; the arm has not settled within the 5 s run (settling time: none). With ζ_aω_a = 0.074 1/s the envelope needs about 24 s to shrink below the band.",
            f4.metrics.residual_window_start_s,
            f4.scenario.simulation.duration_s
        ),
    ));

    // Fig. 6.
    claims.push(numeric(
        "fig06_reach_time",
        "Fig. 6",
        "time at which the arm reaches 45 deg (enters the ±0.5 deg band)",
        "2.5 s",
        2.5,
        f6.metrics.reach_time_s.unwrap_or(f64::NAN),
        "s",
        0.1,
        format!(
            "Simulated: the arm enters the ±{band_deg} deg band at {:.2} s and stays in it (settling time {:.2} s). Most of that time is the servo's velocity lag (not compensated by the simple correction) decaying after the command ends at 1.75 s. Source: experiment (Fig. 6).",
            f6.metrics.reach_time_s.unwrap_or(f64::NAN),
            f6.metrics.settling_time_s.unwrap_or(f64::NAN)
        ),
    ));
    claims.push(criterion(
        "fig06_almost_no_overshoot",
        "Fig. 6",
        "arm overshoot with the simple correction",
        "almost no overshoot",
        Some(f6.metrics.overshoot_deg),
        "deg",
        Some(f6.metrics.overshoot_deg < 0.1 * f4.metrics.overshoot_deg),
        format!(
            "Criterion: less than a tenth of the uncorrected overshoot ({:.2} deg). Source: experiment (Fig. 6).",
            f4.metrics.overshoot_deg
        ),
    ));

    // Fig. 7.
    let ratio = f4.metrics.residual_vibration_deg / f7.metrics.residual_vibration_deg;
    claims.push(criterion(
        "fig07_less_oscillation",
        "Fig. 7",
        "the uncorrected quintic leaves much less arm oscillation than the spline",
        "much less oscillation than the spline (Fig. 5)",
        Some(f7.metrics.residual_vibration_deg),
        "deg",
        Some(ratio > 2.0),
        format!(
            "Criterion: residual vibration at least halved. Simulated: {:.2} deg for the quintic against {:.2} deg for the spline, {ratio:.1}× less — the quintic's acceleration is continuous. The paper compares with the real arm's Fig. 5.",
            f7.metrics.residual_vibration_deg, f4.metrics.residual_vibration_deg
        ),
    ));
    let reduction = 1.0 - f7s.metrics.residual_vibration_deg / f7.metrics.residual_vibration_deg;
    claims.push(criterion(
        "fig07_simple_slight_reduction",
        "Fig. 7",
        "the simple correction reduces the quintic's arm vibration only slightly",
        "only a slight reduction (observed on the real arm)",
        Some(f7s.metrics.residual_vibration_deg),
        "deg",
        Some(reduction < 0.5),
        format!(
            "Disagreement expected from the model's scope: in the single-mode linear model the simple correction removes {:.0} % of the quintic's residual vibration ({:.3} → {:.3} deg), because Eq. 13 cancels exactly the inertial excitation of the one mode the model has, and the quintic's continuous acceleration leaves no jump for the neglected servo dynamics to spread. The paper's statement is an observation on the real arm, where at this small amplitude the remaining vibration comes from what the model leaves out (higher modes, backlash and friction in the harmonic drive, 12-bit D/A and sensor resolution).",
            100.0 * reduction,
            f7.metrics.residual_vibration_deg,
            f7s.metrics.residual_vibration_deg
        ),
    ));

    // Fig. 8.
    claims.push(criterion(
        "fig08_command_raised",
        "Fig. 8",
        "the full correction raises the command (largest y_cor − y_c)",
        "raises the command profile dramatically",
        Some(f8.max_lead_deg()),
        "deg",
        Some(f7.metrics.velocity_lag_deg.is_some_and(|lag| f8.max_lead_deg() > lag)),
        format!(
            "Criterion: the corrected command leads the desired one by more than the uncorrected servo lag ({:.1} deg). It jumps by {:.2} deg at t = 0 (where the quintic's jerk jumps) and peaks at {:.2} deg. Source: experiment (Fig. 8).",
            f7.metrics.velocity_lag_deg.unwrap_or(f64::NAN),
            f8.result.corrected_command_rad()[0] * DEG_PER_RAD,
            f8.metrics.peak_command_deg
        ),
    ));
    let k175 = f8.at(1.75);
    claims.push(numeric(
        "fig08_reaches_at_1_75",
        "Fig. 8",
        "arm position at the commanded time t = 1.75 s",
        "reaches its final value of 45 deg at 1.75 s",
        45.0,
        f8.result.arm_rad()[k175] * DEG_PER_RAD,
        "deg",
        0.05,
        format!(
            "With the design model equal to the plant the arm follows the quintic exactly (to the simulation's FOH error); the uncorrected quintic is at {:.2} deg at 1.75 s and enters the ±{band_deg} deg band only at {:.2} s. Source: experiment (Fig. 8).",
            f7.result.arm_rad()[f7.at(1.75)] * DEG_PER_RAD,
            f7.metrics.reach_time_s.unwrap_or(f64::NAN)
        ),
    ));
    claims.push(numeric(
        "fig08_follows_profile",
        "Fig. 8",
        "largest |arm − desired profile| with the full correction",
        "follows almost exactly the desired motion profile",
        0.0,
        f8.metrics.max_tracking_error_deg,
        "deg",
        0.05,
        format!(
            "Against {:.2} deg without correction. The model's agreement is exact by construction; the real arm's \"almost\" reflects model error (see the design-model sensitivity in examples/fig08-quintic-full-model-error.toml). Source: experiment (Fig. 8).",
            f7.metrics.max_tracking_error_deg
        ),
    ));
    Ok(Reproduction { figures, claims })
}

/// The largest |y − x| (deg): the arm's deflection relative to the servo.
fn max_deflection_deg(r: &SimResult) -> f64 {
    r.arm_rad()
        .iter()
        .zip(r.servo_rad())
        .map(|(y, x)| (y - x).abs())
        .fold(0.0, f64::max)
        * DEG_PER_RAD
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_are_complete_and_honest() {
        let r = run().unwrap();
        let ids: Vec<&str> = r.claims.iter().map(|c| c.id.as_str()).collect();
        for id in [
            "fig04_velocity_lag",
            "fig04_servo_no_overshoot",
            "fig04_arm_overshoot",
            "fig04_keeps_oscillating",
            "fig06_reach_time",
            "fig06_almost_no_overshoot",
            "fig07_less_oscillation",
            "fig07_simple_slight_reduction",
            "fig08_command_raised",
            "fig08_reaches_at_1_75",
            "fig08_follows_profile",
        ] {
            assert!(ids.contains(&id), "missing {id}");
        }
        for c in &r.claims {
            assert!(!c.explanation.is_empty());
            if let (Some(p), Some(s), Some(t)) = (c.paper_value, c.simulated_value, c.tolerance) {
                assert_eq!(
                    c.agreement == Agreement::Agrees,
                    (p - s).abs() <= t,
                    "{}",
                    c.id
                );
            }
        }
        // The known disagreements stay visible.
        let get = |id: &str| r.claims.iter().find(|c| c.id == id).unwrap();
        assert_eq!(get("fig04_arm_overshoot").agreement, Agreement::Disagrees);
        assert_eq!(
            get("fig07_simple_slight_reduction").agreement,
            Agreement::Disagrees
        );
        assert_eq!(get("fig08_reaches_at_1_75").agreement, Agreement::Agrees);
    }
}
