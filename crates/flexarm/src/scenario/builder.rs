//! [`ScenarioBuilder`]: a [`Scenario`] in code, with the checks of the TOML parser.

use super::checks::{self, Violation};
use super::{MetricSettings, Scenario, SimulationSettings};
use crate::error::require_positive;
use crate::feedback::FeedbackScheme;
use crate::feedforward::Correction;
use crate::hardware::HardwareSettings;
use crate::plant::{Apparatus, Beam, BeamModes};
use crate::shaper::ShaperSpec;
use crate::Error;
use flexarm_rt::Profile;

/// A scenario being put together in code; [`ScenarioBuilder::build`] validates it.
///
/// Start from the paper's Fig. 4 ([`Scenario::builder`]) or from a scenario
/// ([`Scenario::to_builder`]); every setter replaces one part. As in a scenario file, the
/// design model is the plant unless one is set, and a beam ([`ScenarioBuilder::beam`])
/// determines the plant's arm (its mass and stiffness; the damping ratio is the plant arm's).
///
/// ```
/// use flexarm::plant::{Apparatus, Arm};
/// use flexarm::scenario::Scenario;
/// let paper = Scenario::paper_default();
/// let heavy = Apparatus { arm: Arm::new(0.9, 33.0, 0.01)?, ..paper.plant() };
/// let s = Scenario::builder().name("heavy").plant(heavy).build()?;
/// assert_eq!(s.design_model(), heavy); // follows the plant
/// let mismatched = s.to_builder().design_model(paper.plant()).build()?;
/// assert_eq!(mismatched.design_model().arm.mass_kg(), 0.6);
/// # Ok::<(), flexarm::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct ScenarioBuilder {
    pub(super) name: String,
    pub(super) plant: Apparatus,
    pub(super) beam: Option<Beam>,
    pub(super) beam_modes: Option<BeamModes>,
    /// `None`: the plant.
    pub(super) design_model: Option<Apparatus>,
    pub(super) command: Profile,
    pub(super) table: Option<std::sync::Arc<crate::table::CommandTable>>,
    pub(super) correction: Correction,
    pub(super) feedback: Option<FeedbackScheme>,
    pub(super) hardware: Option<HardwareSettings>,
    pub(super) simulation: SimulationSettings,
    pub(super) metrics: MetricSettings,
    pub(super) shapers: Vec<ShaperSpec>,
}

impl ScenarioBuilder {
    pub(crate) fn from_scenario(s: &Scenario) -> Self {
        Self {
            name: s.name.clone(),
            plant: s.plant,
            beam: s.beam,
            beam_modes: s.beam_modes.clone(),
            design_model: (s.design_model != s.plant).then_some(s.design_model),
            command: s.command,
            table: s.table.clone(),
            correction: s.correction,
            feedback: s.feedback.clone(),
            hardware: s.hardware.clone(),
            simulation: s.simulation,
            metrics: s.metrics,
            shapers: s.shapers().iter().map(|sh| sh.spec).collect(),
        }
    }

    /// The name (the plot title).
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The simulated plant. Its arm is taken as given: a beam set before is dropped.
    pub fn plant(mut self, plant: Apparatus) -> Self {
        self.plant = plant;
        self.beam = None;
        self.beam_modes = None;
        self
    }

    /// The beam the plant's arm is derived from (Eqs. 6–8), with the damping ratio of the
    /// plant's arm; `None` keeps the arm as it is.
    pub fn beam(mut self, beam: impl Into<Option<Beam>>) -> Self {
        self.beam = beam.into();
        self
    }

    /// The beam's modal model (`[arm.beam] modes = N`): the plant's arm is simulated as the
    /// beam in N modes; needs a [`ScenarioBuilder::beam`]. `None`: the lumped single mode.
    pub fn beam_modes(mut self, modes: impl Into<Option<BeamModes>>) -> Self {
        self.beam_modes = modes.into();
        self
    }

    /// The model the feedforward correction is designed from; `None`: the plant (the default).
    pub fn design_model(mut self, design_model: impl Into<Option<Apparatus>>) -> Self {
        self.design_model = design_model.into();
        self
    }

    /// The desired motion of the arm (rad) as a closed-form profile (replacing a table).
    pub fn command(mut self, command: Profile) -> Self {
        self.command = command;
        self.table = None;
        self
    }

    /// The desired motion as a command table (replacing the profile;
    /// `[command] profile = "table"`).
    pub fn table(mut self, table: crate::table::CommandTable) -> Self {
        self.table = Some(std::sync::Arc::new(table));
        self
    }

    /// The conditioning of the command.
    pub fn correction(mut self, correction: Correction) -> Self {
        self.correction = correction;
        self
    }

    /// Arm-tip feedback; `None`: servo-position feedback (the default).
    pub fn feedback(mut self, feedback: impl Into<Option<FeedbackScheme>>) -> Self {
        self.feedback = feedback.into();
        self
    }

    /// The digital controller's board (a sampled-data simulation); `None`: the continuous
    /// design (the default).
    pub fn hardware(mut self, hardware: impl Into<Option<HardwareSettings>>) -> Self {
        self.hardware = hardware.into();
        self
    }

    /// The input shaper the command is convolved with (`[shaper]`); `None`: no shaping (the
    /// default). Checked and designed by [`ScenarioBuilder::build`], as the parser does.
    pub fn shaper(mut self, shaper: impl Into<Option<ShaperSpec>>) -> Self {
        self.shapers = shaper.into().into_iter().collect();
        self
    }

    /// Several input shapers, convolved (`[[shaper]]`, one per mode); empty: no shaping.
    /// [`ScenarioBuilder::build`] checks each and the bound on the convolution's impulses
    /// ([`crate::shaper::MAX_IMPULSES`]).
    pub fn shapers(mut self, shapers: impl IntoIterator<Item = ShaperSpec>) -> Self {
        self.shapers = shapers.into_iter().collect();
        self
    }

    /// Simulated time (s); the run covers `0 ..= duration_s`. Default 5 s.
    pub fn duration_s(mut self, duration_s: f64) -> Self {
        self.simulation.duration_s = duration_s;
        self
    }

    /// Sample period (s). Default 1 ms.
    pub fn step_s(mut self, step_s: f64) -> Self {
        self.simulation.step_s = step_s;
        self
    }

    /// Half-width of the settling band around the target (rad). Default 0.5 deg.
    pub fn settling_band_rad(mut self, settling_band_rad: f64) -> Self {
        self.metrics.settling_band_rad = settling_band_rad;
        self
    }

    /// Validates the parts together, with the checks (and messages) of the scenario parser
    /// ([`Scenario::from_toml_str`]).
    ///
    /// # Errors
    /// - [`Error::InvalidParameter`] for a value out of range: a non-positive `duration_s`,
    ///   `step_s` or `settling_band_rad` (named `simulation.duration_s`, …), a beam
    ///   ([`Beam::validate`]), a feedback scheme ([`FeedbackScheme::validate`]), hardware
    ///   settings ([`HardwareSettings::validate`]);
    /// - [`Error::InvalidScenario`] naming the scenario key (in the file's units: degrees) for
    ///   a value outside its range ([`crate::limits`]): the command's distance, duration and
    ///   acceleration, the run's duration and step, the settling band, a hardware setting (a
    ///   noise or bias beyond its channel's range included); a `name` longer than
    ///   [`crate::limits::MAX_NAME_CHARS`] or with a control character; for an inconsistent
    ///   combination: a correction the profile cannot take, a simple or full correction with
    ///   arm-tip feedback, a step longer than the run, more than
    ///   [`crate::limits::MAX_INTERVALS`] intervals or ticks, a hardware frequency not below
    ///   Nyquist, more than [`crate::limits::MAX_SUBSTEPS`] plant substeps, a digital
    ///   controller that cannot be built, a shaper that cannot be designed (`shaper.…`, the
    ///   key at fault), shapers whose convolution has too many impulses (`shaper`) or a shaper
    ///   with hardware.
    pub fn build(mut self) -> Result<Scenario, Error> {
        checks::name(&self.name).map_err(Violation::into_error)?;
        let mut plant = self.plant;
        if let Some(b) = &self.beam {
            b.validate()?;
            plant.arm = b.arm(plant.arm.damping_ratio())?;
        }
        let modal = match (&self.beam_modes, &self.beam) {
            (None, _) => None,
            (Some(m), Some(b)) => Some(m.model(b, plant.arm.damping_ratio())?),
            (Some(_), None) => {
                return Err(Error::invalid(
                    "arm.beam.modes",
                    "the modal model needs the beam's dimensions (`beam`)",
                ))
            }
        };
        let design_model = self.design_model.unwrap_or(plant);
        if let Some(t) = &self.table {
            self.command = flexarm_rt::Profile::septic(t.distance_rad(), t.duration_s())?;
        }
        checks::command(&self.command).map_err(Violation::into_error)?;
        let motion = match &self.table {
            Some(t) => crate::command::Motion::Table(t.clone()),
            None => crate::command::Motion::Profile(self.command),
        };
        checks::correction(&motion, self.correction, &design_model)
            .map_err(Violation::into_error)?;
        if let Some(t) = &self.table {
            if t.is_corrected() && (self.correction != Correction::None || !self.shapers.is_empty())
            {
                return Err(Error::invalid(
                    "command.file",
                    "the command table was read from `corrected_command_deg` (already corrected): it \
                     takes no correction and no shaper",
                ));
            }
            if self.hardware.is_some() {
                return Err(Error::invalid(
                    "hardware",
                    "[hardware] cannot run a command table: the no_std controller generates its \
                     command from a closed-form profile in fixed storage, with no heap for a \
                     table's knots",
                ));
            }
        }
        if let Some(fb) = &self.feedback {
            fb.validate()?;
        }
        checks::correction_with_feedback(self.correction, self.feedback.is_some())
            .map_err(Violation::into_error)?;
        require_positive("simulation.duration_s", self.simulation.duration_s)?;
        require_positive("simulation.step_s", self.simulation.step_s)?;
        checks::simulation(&self.simulation, true).map_err(Violation::into_error)?;
        require_positive("metrics.settling_band_rad", self.metrics.settling_band_rad)?;
        checks::metrics(&self.metrics).map_err(Violation::into_error)?;
        let shapers = self
            .shapers
            .iter()
            .map(|spec| {
                checks::shaper(spec, &design_model, self.feedback.as_ref())
                    .map_err(Violation::into_error)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let impulses = checks::convolve_shapers(&shapers).map_err(Violation::into_error)?;
        if let Some(hw) = &self.hardware {
            hw.validate()?;
            checks::hardware_ranges(hw).map_err(Violation::into_error)?;
            let spec = crate::digital::ControllerSpec {
                design_model: &design_model,
                command: self.command,
                correction: self.correction,
                feedback: self.feedback.as_ref(),
                impulses,
            };
            checks::hardware(hw, &self.simulation, &spec, &|_| false)
                .map_err(Violation::into_error)?;
        }
        Ok(Scenario {
            shaper: super::ShaperStack::boxed(shapers, impulses),
            name: self.name,
            plant,
            beam: self.beam,
            beam_modes: self.beam_modes,
            modal,
            design_model,
            command: self.command,
            table: self.table,
            correction: self.correction,
            feedback: self.feedback,
            hardware: self.hardware,
            simulation: self.simulation,
            metrics: self.metrics,
        })
    }
}
