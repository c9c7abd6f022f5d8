//! The cross-field checks of a scenario, one function per rule, shared by the TOML parser
//! ([`super::sections`], [`super::hardware`]) and the builder ([`super::ScenarioBuilder`]).
//! Each returns a [`Violation`]: the key at fault and the message; the parser adds the line and
//! column ([`Violation::locate`]), the builder turns it into [`Error::InvalidScenario`]
//! ([`Violation::into_error`]). Checks of one value (a positive mass, a valid profile) belong to
//! the types' own constructors and `validate` methods, which both paths call too.

use super::reader::Section;
use super::SimulationSettings;
use crate::diagnostic::ScenarioError;
use crate::digital::{controller_config, ControllerSpec};
use crate::feedback::{FeedbackScheme, TipFeedback};
use crate::feedforward::{CorrectedCommand, Correction};
use crate::hardware::{HardwareSettings, Method};
use crate::limits::{MAX_INTERVALS, MAX_SUBSTEPS};
use crate::plant::Apparatus;
use crate::shaper::{DesignPoint, ShaperSpec};
use crate::Error;
use flexarm_rt::signal::VelocityEstimate;
use flexarm_rt::Profile;

/// A broken rule: where (section and key) and what.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Violation {
    /// The scenario section (`"simulation"`).
    pub section: &'static str,
    /// The key at fault in it (`"step_s"`); empty for the section as a whole.
    pub key: &'static str,
    /// What is wrong, as one sentence.
    pub message: String,
    /// The short text under the caret of a rendered diagnostic.
    pub label: &'static str,
    /// A hint, if there is one.
    pub help: Option<String>,
}

impl Violation {
    /// The dotted key path (`simulation.step_s`, or the section).
    fn path(&self) -> String {
        if self.key.is_empty() {
            self.section.to_string()
        } else {
            format!("{}.{}", self.section, self.key)
        }
    }

    /// The parser's error: located at the key's value in `sec` (or at the table).
    pub(crate) fn locate(self, sec: &Section<'_, '_>) -> ScenarioError {
        if self.key.is_empty() {
            sec.ctx().error(
                sec.span(),
                self.section,
                self.message,
                self.label,
                self.help,
            )
        } else {
            sec.error_at_value(self.key, self.message, self.label, self.help)
        }
    }

    /// The builder's error: the same key path and message, without a location.
    pub(crate) fn into_error(self) -> Error {
        Error::InvalidScenario {
            key: self.path(),
            message: self.message,
            help: self.help,
        }
    }
}

type Result<T> = std::result::Result<T, Violation>;

/// The correction must be applicable to the profile (no impulses in the command), with the
/// design model it is computed from.
pub(crate) fn correction(
    command: Profile,
    correction: Correction,
    design_model: &Apparatus,
) -> Result<()> {
    CorrectedCommand::new(command, correction, design_model)
        .map(|_| ())
        .map_err(|e| Violation {
            section: "feedforward",
            key: "correction",
            message: format!("`feedforward.correction`: {e}"),
            label: "cannot be applied to this profile",
            help: None,
        })
}

/// The shaper's design point resolved and its impulses designed: `Given` as stated, `Arm` the
/// design model's `ω_a`, `ζ_a`; `ClosedLoop` the arm again for servo-position feedback (the
/// servo loop is linear and in series with the arm, so a shaper before it commutes with it and
/// the only lightly damped mode the command excites is the arm's), and for arm-tip feedback
/// the closed-loop pole pair of the design model with the lowest damping ratio. A shaper is
/// refused with `[hardware]` (the tick-by-tick shaper stage does not exist yet).
pub(crate) fn shaper(
    spec: &ShaperSpec,
    design_model: &Apparatus,
    feedback: Option<&FeedbackScheme>,
    hardware: bool,
) -> Result<super::Shaping> {
    let violation = |key: &'static str, message: String, label: &'static str| Violation {
        section: "shaper",
        key,
        message,
        label,
        help: None,
    };
    if hardware {
        return Err(Violation {
            help: Some("remove [shaper] or [hardware]".into()),
            ..violation(
                "",
                "[shaper] cannot be combined with [hardware] yet: the controller's tick-by-tick \
                 shaper stage is not implemented"
                    .into(),
                "not with [hardware]",
            )
        });
    }
    let arm = (
        design_model.arm.omega_a_rad_s(),
        design_model.arm.damping_ratio(),
    );
    let (omega_rad_s, damping_ratio) = match (spec.design, feedback) {
        (
            DesignPoint::Given {
                omega_rad_s,
                damping_ratio,
            },
            _,
        ) => (omega_rad_s, damping_ratio),
        (DesignPoint::Arm, _) | (DesignPoint::ClosedLoop, None) => arm,
        (DesignPoint::ClosedLoop, Some(scheme)) => {
            let poles = TipFeedback::new(*design_model, scheme.clone())
                .map(|t| t.closed_loop_poles())
                .map_err(|e| {
                    violation(
                        "design",
                        format!("`shaper.design` = \"closed_loop\": the loop cannot be built: {e}"),
                        "no closed loop",
                    )
                })?;
            poles
                .iter()
                .filter(|p| p.im > 0.0 && p.re < 0.0)
                .map(|p| (p.norm(), -p.re / p.norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .ok_or_else(|| {
                    violation(
                        "design",
                        "`shaper.design` = \"closed_loop\": the closed loop has no stable \
                         oscillatory pole pair to shape for"
                            .into(),
                        "no lightly damped pair",
                    )
                })?
        }
    };
    let impulses = spec.impulses(omega_rad_s, damping_ratio).map_err(|e| {
        let key = match &e {
            Error::InvalidParameter { name, .. } => match name.as_str() {
                "frequency_hz" => "frequency_hz",
                "damping_ratio" => "damping_ratio",
                "vibration_tolerance" => "vibration_tolerance",
                "times_s" => "times_s",
                _ => "amplitudes",
            },
            _ => "",
        };
        let given = matches!(spec.design, DesignPoint::Given { .. });
        let key = if !given && (key == "frequency_hz" || key == "damping_ratio") {
            "design"
        } else {
            key
        };
        violation(
            key,
            format!("in [shaper]: {e}"),
            "cannot design this shaper",
        )
    })?;
    Ok(super::Shaping {
        spec: *spec,
        omega_rad_s,
        damping_ratio,
        impulses,
    })
}

/// The step must not exceed the run, and the run must have at most [`MAX_INTERVALS`] steps.
/// `step_given`: blame `step_s` (else `duration_s`, the key the file gave).
pub(crate) fn simulation(sim: &SimulationSettings, step_given: bool) -> Result<()> {
    let SimulationSettings { duration_s, step_s } = *sim;
    let key = if step_given { "step_s" } else { "duration_s" };
    if step_s > duration_s {
        return Err(Violation {
            section: "simulation",
            key,
            message: format!(
                "`simulation.step_s` = {step_s} s is longer than `simulation.duration_s` = \
                 {duration_s} s"
            ),
            label: "step longer than the run",
            help: Some("the step must not exceed the simulated duration".into()),
        });
    }
    let n = (duration_s / step_s).round();
    if n > MAX_INTERVALS as f64 {
        return Err(Violation {
            section: "simulation",
            key,
            message: format!(
                "`simulation.duration_s` = {duration_s} s at `simulation.step_s` = {step_s} s is \
                 {n:.0} steps; at most {MAX_INTERVALS} are allowed"
            ),
            label: "too many steps",
            help: Some("lengthen `step_s` or shorten `duration_s`".into()),
        });
    }
    Ok(())
}

/// The hardware against the rest of the scenario: the number of ticks, the frequencies below
/// Nyquist, the number of plant substeps, and the digital controller must build. `given(key)`
/// says whether a `[hardware]` key was written (to blame the one the user chose); the builder
/// passes `|_| false`.
pub(crate) fn hardware(
    hw: &HardwareSettings,
    sim: &SimulationSettings,
    spec: &ControllerSpec<'_>,
    given: &dyn Fn(&str) -> bool,
) -> Result<()> {
    let ticks = (sim.duration_s * hw.sample_rate_hz).round();
    if !(1.0..=MAX_INTERVALS as f64).contains(&ticks) {
        return Err(Violation {
            section: "hardware",
            key: "sample_rate_hz",
            message: format!(
                "`hardware.sample_rate_hz` = {} Hz over the {} s run is {ticks:.0} ticks; between \
                 1 and {MAX_INTERVALS} are allowed",
                hw.sample_rate_hz, sim.duration_s,
            ),
            label: "too many or too few ticks",
            help: Some("change `sample_rate_hz` or [simulation] `duration_s`".into()),
        });
    }
    below_nyquist(hw)?;
    substeps(hw, sim, ticks, spec.feedback.is_none(), given)?;
    // The controller must build: report what flexarm-rt or the discretisation rejects here.
    if let Err(e) = controller_config(spec, hw) {
        return Err(Violation {
            section: "hardware",
            key: "",
            message: format!("in [hardware]: the digital controller cannot be built: {e}"),
            label: "for this hardware",
            help: None,
        });
    }
    Ok(())
}

/// The velocity estimator's corner and the discretisation's prewarp or match frequency must lie
/// below the Nyquist frequency π·f_s.
fn below_nyquist(hw: &HardwareSettings) -> Result<()> {
    let nyquist = std::f64::consts::PI * hw.sample_rate_hz;
    let check = |key: &'static str, w: f64| -> Result<()> {
        if w >= nyquist {
            return Err(Violation {
                section: "hardware",
                key,
                message: format!(
                    "`hardware.{key}` = {w} rad/s is not below the Nyquist frequency π·f_s = \
                     {nyquist} rad/s"
                ),
                label: "above the Nyquist frequency",
                help: Some("lower it or raise `sample_rate_hz`".into()),
            });
        }
        Ok(())
    };
    let (VelocityEstimate::Complementary { corner_rad_s }
    | VelocityEstimate::Leaky { corner_rad_s }) = hw.velocity_estimate;
    check("velocity_corner_rad_s", corner_rad_s)?;
    match hw.discretization {
        Method::Tustin {
            prewarp_rad_s: Some(w),
        } => check("prewarp_rad_s", w),
        Method::MatchedPoleZero { match_rad_s } => check("match_rad_s", match_rad_s),
        _ => Ok(()),
    }
}

/// A nonlinear drive is simulated in substeps: bound their number (a tiny `substep_s` would
/// otherwise run for hours, or practically forever).
fn substeps(
    hw: &HardwareSettings,
    sim: &SimulationSettings,
    ticks: f64,
    servo_position: bool,
    given: &dyn Fn(&str) -> bool,
) -> Result<()> {
    let substeps = ticks * hw.substeps_per_tick(servo_position);
    if substeps <= MAX_SUBSTEPS as f64 {
        return Ok(());
    }
    let key = [
        "substep_s",
        "backlash_deg",
        "coulomb_friction_deg_s",
        "static_friction_deg_s",
        "velocity_limit_deg_s",
    ]
    .into_iter()
    .find(|k| given(k))
    .unwrap_or("substep_s");
    let what = if key == "substep_s" {
        format!("`hardware.{key}` = {:e} s", hw.substep_s)
    } else {
        format!(
            "`hardware.{key}` (a nonlinear drive, simulated in substeps of `hardware.substep_s` \
             = {:e} s, the default)",
            hw.substep_s
        )
    };
    Err(Violation {
        section: "hardware",
        key,
        message: format!(
            "{what} over the {} s run at {} Hz is {substeps:.3e} plant substeps; at most \
             {MAX_SUBSTEPS} are allowed",
            sim.duration_s, hw.sample_rate_hz
        ),
        label: "too many substeps",
        help: Some("lengthen `substep_s` or shorten [simulation] `duration_s`".into()),
    })
}
