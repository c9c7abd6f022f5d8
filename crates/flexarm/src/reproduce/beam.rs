//! The feedforward claims the single-mode model cannot decide, decided on the beam (issue 12):
//! Figs. 7 and 8 again with the arm as the paper's aluminium strip and payload in three bending
//! modes ([`crate::plant::ModalBeam`], `[arm.beam] modes = 3`), every correction and shaper
//! still designed on the lumped first mode (the paper's design model).
//!
//! **What the rig measured.** The paper's "arm tip position" is the hub potentiometer plus a
//! strain gauge at the root of the arm (its apparatus section), not the tip itself. A gauge
//! reads the root bending moment, `EI Σ φ_i''(0) q_i`; scaled to a tip deflection by a static
//! calibration with a load at the tip, it reports `(L/3) Σ φ_i''(0) q_i`
//! ([`crate::plant::ModalBeam::strain_gauge_tip_angle_row`]). For the first mode, shaped almost
//! like the tip-load deflection under the heavy payload (μ = M/(ρAL) ≈ 3.5), that is the tip
//! angle; the second mode has a near-node at the heavy tip but a large root curvature, so the
//! gauge shows it many times larger than the tip moves. Each run is therefore simulated twice
//! more — the same exact engine with the gauge's row and with each mode's share of it as the
//! output — and the claims are judged on the signal the paper plotted.

use super::{Agreement, Claim, FigureData, Reproduction, TimeFigure};
use crate::metrics::Metrics;
use crate::plant::ModalBeam;
use crate::response::SimResult;
use crate::scenario::Scenario;
use crate::sim::ModalServoLoopSimulator;
use crate::{run, Error, DEG_PER_RAD};

/// The modes of the beam model.
pub const MODES: usize = 3;

/// The length of the window after the command's end in which each mode's oscillation is
/// measured (s).
const MODE_WINDOW_S: f64 = 1.0;

/// The paper's quintic (45 deg in 1.75 s) on the paper's beam with `MODES` modes, with
/// `correction` (`none`, `simple`, `full`) and optionally a `[shaper]` table, 5 s at 1 ms.
fn beam_scenario(name: &str, correction: &str, shaper: Option<&str>) -> Result<Scenario, Error> {
    let text = format!(
        "name = \"{name}\"\n\
         [arm]\ndamping_ratio = 0.01\n\
         [arm.beam]\nmodes = {MODES}\n\
         [command]\nprofile = \"quintic\"\ndistance_deg = 45.0\nduration_s = 1.75\n\
         [feedforward]\ncorrection = \"{correction}\"\n\
         {}\
         [simulation]\nduration_s = 5.0\nstep_s = 0.001\n",
        shaper.map_or(String::new(), |t| format!("[shaper]\ntype = \"{t}\"\n"))
    );
    Scenario::from_toml_str(&text, "reproduce-beam.toml")
}

/// One run on the beam: the tip angle (what `flexarm simulate` writes), the gauge's reading
/// with the metrics of `docs/metrics.md` (its residual vibration over the run's last second,
/// as on the single-mode rows), and each mode's oscillation, half its peak-to-peak in the
/// second after the command ends (the last jump of the command or a derivative: the move's end,
/// the last impulse of a shaper), at the tip and in the gauge.
#[derive(Clone, Debug)]
pub struct BeamRun {
    /// The scenario.
    pub scenario: Scenario,
    /// Its simulation (arm column: the true tip angle).
    pub result: SimResult,
    /// Its metrics.
    pub metrics: Metrics,
    /// The metrics of the gauge-based tip reading (the arm column replaced by it).
    pub gauge_metrics: Metrics,
    /// The start of the modes' window: the command's end (s).
    pub command_end_s: f64,
    /// Mode i's oscillation at the tip, `φ_i(L) q_i / L` (deg), i = 0, 1, ….
    pub mode_tip_residual_deg: Vec<f64>,
    /// Mode i's oscillation in the gauge's reading, `(L/3) φ_i''(0) q_i` (deg).
    pub mode_gauge_residual_deg: Vec<f64>,
    /// Mode 2's contribution to the gauge's reading over the whole run (rad), every sample.
    pub mode2_gauge_rad: Vec<f64>,
}

/// Half the peak-to-peak of `x` (rad) over samples `from..=to` (deg).
fn half_peak_to_peak_deg(x: &[f64], from: usize, to: usize) -> f64 {
    let to = to.min(x.len() - 1);
    let (lo, hi) = x[from.min(to)..=to]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    0.5 * (hi - lo) * DEG_PER_RAD
}

impl BeamRun {
    /// Simulates `s` (a scenario with `[arm.beam] modes`) and its gauge and modal outputs.
    ///
    /// # Errors
    /// Simulation errors; [`Error::InvalidParameter`] naming `modes` if `s` has no modal beam.
    pub fn new(s: Scenario) -> Result<Self, Error> {
        let beam: ModalBeam = s
            .modal_beam()
            .cloned()
            .ok_or_else(|| Error::invalid("modes", "the beam runs need `[arm.beam] modes`"))?;
        let result = run::simulate(&s)?.into_response();
        let metrics = run::metrics(&result, &s)?;
        let command = s.corrected_command()?;
        let command_end_s = command.breakpoints().last().copied().unwrap_or(0.0);
        let from = (command_end_s / s.simulation.step_s).ceil() as usize;
        let to = ((command_end_s + MODE_WINDOW_S) / s.simulation.step_s).floor() as usize;
        let output = |row| -> Result<SimResult, Error> {
            let sim = ModalServoLoopSimulator::with_output_row(
                &s.plant.servo,
                &beam,
                command.clone(),
                s.simulation.step_s,
                row,
            )?;
            let r = sim.run(s.n_intervals());
            r.check_finite()?;
            Ok(r)
        };
        let gauge = output(beam.strain_gauge_tip_angle_row())?;
        let mut mode_tip_residual_deg = Vec::new();
        let mut mode_gauge_residual_deg = Vec::new();
        let mut mode2_gauge_rad = Vec::new();
        for i in 0..beam.modes().len() {
            for (gauge_row, out) in [
                (false, &mut mode_tip_residual_deg),
                (true, &mut mode_gauge_residual_deg),
            ] {
                let row = beam.mode_row(i, gauge_row).expect("i is a mode");
                let r = output(row)?;
                out.push(half_peak_to_peak_deg(r.arm_rad(), from, to));
                if i == 1 && gauge_row {
                    mode2_gauge_rad = r.arm_rad().to_vec();
                }
            }
        }
        Ok(Self {
            gauge_metrics: run::metrics(&gauge, &s)?,
            command_end_s,
            scenario: s,
            result,
            metrics,
            mode_tip_residual_deg,
            mode_gauge_residual_deg,
            mode2_gauge_rad,
        })
    }
}

/// The beam runs of the reproduction: `(id, correction, shaper)`.
const RUNS: [(&str, &str, Option<&str>); 5] = [
    ("none", "none", None),
    ("simple", "simple", None),
    ("full", "full", None),
    ("zv", "none", Some("zv")),
    ("zvd", "none", Some("zvd")),
];

/// Every run of [`RUNS`] on the beam, by id.
///
/// # Errors
/// Propagates simulation errors (none are expected: the scenarios are the paper's).
pub fn runs() -> Result<Vec<(&'static str, BeamRun)>, Error> {
    RUNS.iter()
        .map(|&(id, correction, shaper)| {
            let name = match shaper {
                Some(t) => format!("Quintic polynomial, {t} shaper, on the beam ({MODES} modes)"),
                None => format!(
                    "Quintic polynomial, {correction} correction, on the beam ({MODES} modes)"
                ),
            };
            Ok((id, BeamRun::new(beam_scenario(&name, correction, shaper)?)?))
        })
        .collect()
}

/// Figs. 7 (simple correction) and 8 (full) on the beam, and the two claims re-judged.
///
/// ```no_run
/// let r = flexarm::reproduce::beam::run().unwrap();
/// let c = r.claims.iter().find(|c| c.id == "fig08_higher_mode").unwrap();
/// assert!(c.figure.contains("beam"));
/// ```
///
/// # Errors
/// Propagates simulation errors.
pub fn run() -> Result<Reproduction, Error> {
    let all = runs()?;
    let get = |id: &str| &all.iter().find(|(k, _)| *k == id).expect("a run of RUNS").1;
    let (none, simple, full) = (get("none"), get("simple"), get("full"));
    let figure = |id: &str, title: &str, note: &str, r: &BeamRun| {
        FigureData::Time(TimeFigure {
            id: id.into(),
            title: title.into(),
            note: note.into(),
            scenario: r.scenario.clone(),
            result: r.result.clone(),
            metrics: r.metrics,
        })
    };
    let labels = [
        ("none", "no correction"),
        ("simple", "simple correction"),
        ("full", "full correction"),
        ("zv", "ZV shaper on mode 1"),
        ("zvd", "ZVD shaper on mode 1"),
    ];
    let mode2 = FigureData::Lines(super::LinesFigure {
        id: "beam_mode2_excitation".into(),
        title: format!(
            "Mode 2 in the strain-gauge reading — the beam in {MODES} modes, quintic 45 deg in 1.75 s"
        ),
        note: "How much of the beam's second mode each command excites, with every correction and                shaper designed on the lumped first mode: mode 2's share of the gauge-based tip                reading the paper plotted, (L/3) φ₂''(0) q₂. The full correction's jumps at 0 and                1.75 s are broadband and ring mode 2 at ±0.09 deg; the other commands bend it only \
               quasi-statically with their acceleration (±0.005 deg) and barely ring it."
            .into(),
        y_label: "mode 2 in the gauge reading [deg]".into(),
        t_s: none.result.t_s().to_vec(),
        series: labels
            .iter()
            .map(|&(id, label)| {
                (
                    label.to_string(),
                    format!("{id}_deg"),
                    get(id)
                        .mode2_gauge_rad
                        .iter()
                        .map(|x| x.to_degrees())
                        .collect(),
                )
            })
            .collect(),
    });
    let figures = vec![
        figure(
            "fig07_simple_beam",
            &format!("Fig. 7 variant on the beam ({MODES} modes) — polynomial, simple conditioning"),
            "The quintic with the simple correction (designed on the lumped first mode) on the paper's beam in three modes; arm = the true tip angle.",
            simple,
        ),
        figure(
            "fig08_beam",
            &format!("Fig. 8 on the beam ({MODES} modes) — polynomial, full conditioning"),
            "The quintic with the full correction (designed on the lumped first mode) on the paper's beam in three modes; arm = the true tip angle. The gauge-based reading the paper plotted shows the second mode far larger (claims table).",
            full,
        ),
        mode2,
    ];

    let model = format!("Beam model ({MODES} modes, Euler–Bernoulli with the payload)");
    let omega2_hz = full.scenario.modal_beam().map_or(f64::NAN, |b| {
        b.modes()[1].omega_rad_s / (2.0 * std::f64::consts::PI)
    });
    let (m1, m2) = (
        full.mode_gauge_residual_deg[0],
        full.mode_gauge_residual_deg[1],
    );
    let mut claims = Vec::new();
    // "Evident": in the plotted (gauge-based) signal, after the move, the second mode
    // oscillates more than the first — what is left to see on the figure is mode 2.
    claims.push(Claim {
        id: "fig08_higher_mode".into(),
        figure: format!("Fig. 8 (beam, {MODES} modes)"),
        quantity: "second mode's motion in the measured tip signal (pot + root strain gauge) in the second after the move, full correction".into(),
        paper: "a higher mode is evident (real arm)".into(),
        paper_value: None,
        simulated_value: Some(m2),
        unit: "deg".into(),
        tolerance: None,
        agreement: if m2 > m1 { Agreement::Agrees } else { Agreement::Disagrees },
        explanation: format!(
            "{model}. Criterion: in the second after the move (1.75–2.75 s) the second mode ({omega2_hz:.1} Hz) moves more than the first in the signal the paper plotted, the hub potentiometer plus the root strain gauge calibrated statically to tip deflection. Simulated: mode 2 ±{m2:.4} deg against mode 1 ±{m1:.4} deg there (the full correction's jumps at 0 and 1.75 s are broadband; it cancels mode 1 nearly exactly). At the true tip mode 2 is only ±{:.5} deg: under the heavy payload the tip is almost a node of mode 2, whose root curvature is large — the higher mode is evident in the gauge, not at the tip. Without correction mode 2 reads ±{:.4} deg in the gauge, with the simple correction ±{:.4} deg, with a ZV or ZVD shaper on mode 1 instead of a correction ±{:.4} and ±{:.4} deg: only the full correction's jumps make it dominate. Source: experiment (Fig. 8).",
            full.mode_tip_residual_deg[1],
            none.mode_gauge_residual_deg[1],
            simple.mode_gauge_residual_deg[1],
            get("zv").mode_gauge_residual_deg[1],
            get("zvd").mode_gauge_residual_deg[1],
        ),
    });
    let reduction = 1.0
        - simple.gauge_metrics.residual_vibration_deg / none.gauge_metrics.residual_vibration_deg;
    claims.push(Claim {
        id: "fig07_simple_slight_reduction_beam".into(),
        figure: format!("Fig. 7 (beam, {MODES} modes)"),
        quantity: "the simple correction reduces the quintic's arm vibration only slightly (measured tip signal)".into(),
        paper: "only a slight reduction (observed on the real arm)".into(),
        paper_value: None,
        simulated_value: Some(simple.gauge_metrics.residual_vibration_deg),
        unit: "deg".into(),
        tolerance: None,
        agreement: if reduction < 0.5 { Agreement::Agrees } else { Agreement::Disagrees },
        explanation: format!(
            "{model}. Criterion (as on the single-mode row): less than half of the residual vibration removed, here in the gauge-based signal the paper plotted. Simulated: ±{:.4} → ±{:.4} deg over the last second, {:.0} % removed; mode 2 in the second after the move ±{:.4} → ±{:.4} deg. The higher modes do not explain the paper's observation: the quintic's smooth acceleration excites them little, and the simple correction still cancels most of the first mode's inertial excitation. What the model leaves out (the harmonic drive's backlash and friction, the 12-bit converters) remains the likely cause.",
            none.gauge_metrics.residual_vibration_deg,
            simple.gauge_metrics.residual_vibration_deg,
            100.0 * reduction,
            none.mode_gauge_residual_deg[1],
            simple.mode_gauge_residual_deg[1],
        ),
    });
    Ok(Reproduction { figures, claims })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The claims the single-mode model could not decide are decided: the higher mode is
    /// evident in the measured signal under the full correction (and not without it), and the
    /// simple correction's reduction is judged again; no row is "not testable".
    #[test]
    fn the_beam_decides_the_higher_mode_claims() {
        let r = run().unwrap();
        let get = |id: &str| r.claims.iter().find(|c| c.id == id).unwrap();
        let h = get("fig08_higher_mode");
        assert_eq!(h.agreement, Agreement::Agrees, "{}", h.explanation);
        assert!(h.figure.contains("beam"));
        let s = get("fig07_simple_slight_reduction_beam");
        assert_ne!(s.agreement, Agreement::Qualitative);
        assert!(r
            .claims
            .iter()
            .all(|c| c.agreement != Agreement::Qualitative));
        assert_eq!(r.figures.len(), 3);
    }

    /// The numbers behind the two claims, printed for the docs; the gauge shows mode 2 at
    /// least ten times larger than the tip (the near-node of the heavy payload), and only the
    /// full correction's jumps excite it enough to dominate the first mode after the move.
    #[test]
    fn the_gauge_magnifies_the_second_mode() {
        for (id, r) in runs().unwrap() {
            eprintln!(
                "{id:>6}: tip residual {:.5} deg, gauge {:.5} deg, modes at tip {:?}, in gauge {:?}",
                r.metrics.residual_vibration_deg,
                r.gauge_metrics.residual_vibration_deg,
                r.mode_tip_residual_deg,
                r.mode_gauge_residual_deg
            );
            assert!(
                r.mode_gauge_residual_deg[1] > 10.0 * r.mode_tip_residual_deg[1],
                "{id}"
            );
            let dominates = r.mode_gauge_residual_deg[1] > r.mode_gauge_residual_deg[0];
            assert_eq!(dominates, id == "full", "{id}");
        }
    }
}
