//! One experiment, validated: the apparatus, the design model, the command, the conditioning,
//! the loop and the simulation settings. All quantities are SI and radians.

use crate::feedback::FeedbackScheme;
use crate::feedforward::Correction;
use crate::plant::{Apparatus, Beam};
use crate::samples;
use flexarm_rt::Profile;

/// A validated scenario. Built from a TOML file by the parser in this module, or in code.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// A human-readable name (the plot title).
    pub name: String,
    /// The simulated plant.
    pub plant: Apparatus,
    /// The beam the plant's arm was derived from, if it was given as `[arm.beam]`.
    pub beam: Option<Beam>,
    /// The model the feedforward correction is designed from (by default the plant).
    pub design_model: Apparatus,
    /// The desired motion of the arm (rad).
    pub command: Profile,
    /// The conditioning of the command.
    pub correction: Correction,
    /// Arm-tip feedback; `None` means servo-position feedback (the feedforward arrangement).
    pub feedback: Option<FeedbackScheme>,
    /// Simulation length and step.
    pub simulation: SimulationSettings,
    /// Metric definitions.
    pub metrics: MetricSettings,
}

/// `[simulation]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationSettings {
    /// Simulated time (s); the run covers `0 ..= duration_s`.
    pub duration_s: f64,
    /// Sample period (s).
    pub step_s: f64,
}

/// `[metrics]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricSettings {
    /// Half-width of the settling band around the target (rad); 0.5 deg by default.
    pub settling_band_rad: f64,
}

impl Scenario {
    /// The paper's Fig. 4: the quadratic spline (120 deg/s², 45 deg in 1.75 s), no correction,
    /// servo-position feedback, 5 s at 1 ms.
    pub fn paper_default() -> Self {
        let deg = crate::RAD_PER_DEG;
        Self {
            name: "Quadratic spline, no correction (Fig. 4)".into(),
            plant: samples::paper_apparatus(),
            beam: None,
            design_model: samples::paper_apparatus(),
            command: Profile::quadratic_spline(45.0 * deg, 1.75, 120.0 * deg)
                .expect("the paper's spline is valid"),
            correction: Correction::None,
            feedback: None,
            simulation: SimulationSettings {
                duration_s: 5.0,
                step_s: 0.001,
            },
            metrics: MetricSettings {
                settling_band_rad: 0.5 * deg,
            },
        }
    }

    /// The number of simulation intervals, `round(duration/step)`; the samples are
    /// `t_k = k·step` for `k = 0 ..= n`.
    pub fn n_intervals(&self) -> usize {
        (self.simulation.duration_s / self.simulation.step_s).round() as usize
    }
}
