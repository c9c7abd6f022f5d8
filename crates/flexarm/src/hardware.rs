//! The digital hardware a controller runs on (`[hardware]`): the board, the sensors, the drive
//! and how a continuous compensator is discretised. Plain settings with their own validation; a
//! leaf of the layers, used by the digital controller's design, the sampled-data simulation and
//! the scenario parser alike.

use crate::limits::MAX_BITS;
use crate::Error;
use flexarm_rt::signal::VelocityEstimate;

/// How a continuous compensator is turned into a discrete one (see the module docs for when
/// to use which).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Zero-order-hold equivalent, by the matrix exponential.
    Zoh,
    /// Bilinear transform, optionally prewarped at `prewarp_rad_s` (rad/s).
    Tustin {
        /// The frequency where the discrete response equals the continuous one exactly.
        prewarp_rad_s: Option<f64>,
    },
    /// Matched pole–zero, the gain matched at `match_rad_s` (0: at DC).
    MatchedPoleZero {
        /// The frequency (rad/s) where the gains are made equal.
        match_rad_s: f64,
    },
}

impl Method {
    /// The scenario-file name (`"zoh"`, `"tustin"`, `"matched"`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Zoh => "zoh",
            Method::Tustin { .. } => "tustin",
            Method::MatchedPoleZero { .. } => "matched",
        }
    }
}

/// The `[hardware]` section: the board, the sensors and the drive (all SI and radians; the
/// scenario keys are in degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct HardwareSettings {
    /// Controller sample rate f_s (Hz); T = 1/f_s.
    pub sample_rate_hz: f64,
    /// Apply each command one tick late (the computation takes a whole period).
    pub computation_delay: bool,
    /// A/D resolution (bits), `None` = ideal.
    pub adc_bits: Option<u32>,
    /// D/A resolution (bits), `None` = ideal.
    pub dac_bits: Option<u32>,
    /// Potentiometer full scale ±range (rad).
    pub hub_range_rad: f64,
    /// Strain-gauge full scale ±range, as tip deflection angle (rad).
    pub deflection_range_rad: f64,
    /// Accelerometer full scale ±range, as tip angular acceleration (rad/s²).
    pub accel_range_rad_s2: f64,
    /// D/A full scale for the velocity command of tip feedback (rad/s).
    pub dac_velocity_range_rad_s: f64,
    /// D/A full scale for the position command of servo-position feedback (rad).
    pub dac_position_range_rad: f64,
    /// Potentiometer noise, standard deviation (rad).
    pub hub_noise_rad: f64,
    /// Strain-gauge noise, standard deviation (rad).
    pub deflection_noise_rad: f64,
    /// Accelerometer noise, standard deviation (rad/s²).
    pub accel_noise_rad_s2: f64,
    /// Accelerometer bias (rad/s²), added to every reading.
    pub accel_bias_rad_s2: f64,
    /// Seed of the noise streams.
    pub seed: u64,
    /// The drive's velocity-command limit (rad/s), `None` = unlimited.
    pub velocity_limit_rad_s: Option<f64>,
    /// Total backlash between motor and hub (rad).
    pub backlash_rad: f64,
    /// Coulomb (kinetic) friction as the velocity command it cancels (rad/s).
    pub coulomb_friction_rad_s: f64,
    /// Static (breakaway) friction, `≥` Coulomb (rad/s).
    pub static_friction_rad_s: f64,
    /// Upper bound of the substep used when a nonlinearity is active (s).
    pub substep_s: f64,
    /// How the controller estimates the tip velocity.
    pub velocity_estimate: VelocityEstimate,
    /// The corner of the P-D forward scheme's jerk differentiator (rad/s).
    pub derivative_filter_rad_s: f64,
    /// How a custom forward compensator is discretised.
    pub discretization: Method,
    /// The controlled stop's deceleration after a fault (rad/s²).
    pub stop_rate_rad_s2: f64,
}

impl HardwareSettings {
    /// Ideal hardware at `sample_rate_hz`: no quantisation, noise, bias, limit, backlash or
    /// friction, no delay; complementary velocity estimate (ω_c = 0.5 rad/s), jerk filter
    /// 100 rad/s, Tustin; ranges ±180 deg (hub), ±10 deg (deflection), ±3000 deg/s²
    /// (accelerometer), D/A ±180 deg/s (velocity) and ±180 deg (position); stop at 10 rad/s².
    pub fn ideal(sample_rate_hz: f64) -> Self {
        let d = crate::RAD_PER_DEG;
        Self {
            sample_rate_hz,
            computation_delay: false,
            adc_bits: None,
            dac_bits: None,
            hub_range_rad: 180.0 * d,
            deflection_range_rad: 10.0 * d,
            accel_range_rad_s2: 3000.0 * d,
            dac_velocity_range_rad_s: 180.0 * d,
            dac_position_range_rad: 180.0 * d,
            hub_noise_rad: 0.0,
            deflection_noise_rad: 0.0,
            accel_noise_rad_s2: 0.0,
            accel_bias_rad_s2: 0.0,
            seed: 0,
            velocity_limit_rad_s: None,
            backlash_rad: 0.0,
            coulomb_friction_rad_s: 0.0,
            static_friction_rad_s: 0.0,
            substep_s: 1e-5,
            velocity_estimate: VelocityEstimate::Complementary { corner_rad_s: 0.5 },
            derivative_filter_rad_s: 100.0,
            discretization: Method::Tustin {
                prewarp_rad_s: None,
            },
            stop_rate_rad_s2: 10.0,
        }
    }

    /// The paper's board: [`HardwareSettings::ideal`] with 12-bit A/D and D/A.
    pub fn paper_board(sample_rate_hz: f64) -> Self {
        Self {
            adc_bits: Some(12),
            dac_bits: Some(12),
            ..Self::ideal(sample_rate_hz)
        }
    }

    /// The sample period `T = 1/f_s` (s).
    pub fn sample_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// Whether a nonlinear drive element (backlash, friction, or a velocity limit inside the
    /// drive's own position loop) needs substeps.
    pub fn drive_is_nonlinear(&self, servo_position: bool) -> bool {
        self.backlash_rad > 0.0
            || self.coulomb_friction_rad_s > 0.0
            || self.static_friction_rad_s > 0.0
            || (servo_position && self.velocity_limit_rad_s.is_some())
    }

    /// The plant substeps per tick, `m = ⌈T / substep_s⌉ ≥ 1` when the drive is nonlinear
    /// ([`HardwareSettings::drive_is_nonlinear`]), else 1. A float, so that an absurd ratio
    /// (up to `+∞` for a subnormal substep) is compared with [`crate::limits::MAX_SUBSTEPS`] rather than
    /// saturated into a count.
    pub fn substeps_per_tick(&self, servo_position: bool) -> f64 {
        if self.drive_is_nonlinear(servo_position) {
            (self.sample_s() / self.substep_s).ceil().max(1.0)
        } else {
            1.0
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: a non-positive or non-finite rate, range,
    /// limit, substep, filter or stop rate; bits outside `1 ..= 32`; a negative or non-finite
    /// noise, backlash or friction; a static friction below the Coulomb friction; a non-finite
    /// bias.
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::{require_finite, require_non_negative, require_positive};
        require_positive("sample_rate_hz", self.sample_rate_hz)?;
        for (name, bits) in [("adc_bits", self.adc_bits), ("dac_bits", self.dac_bits)] {
            if let Some(b) = bits {
                if !(1..=MAX_BITS).contains(&b) {
                    return Err(Error::invalid(
                        name,
                        format!("must be between 1 and {MAX_BITS} (got {b})"),
                    ));
                }
            }
        }
        require_positive("hub_range_rad", self.hub_range_rad)?;
        require_positive("deflection_range_rad", self.deflection_range_rad)?;
        require_positive("accel_range_rad_s2", self.accel_range_rad_s2)?;
        require_positive("dac_velocity_range_rad_s", self.dac_velocity_range_rad_s)?;
        require_positive("dac_position_range_rad", self.dac_position_range_rad)?;
        require_non_negative("hub_noise_rad", self.hub_noise_rad)?;
        require_non_negative("deflection_noise_rad", self.deflection_noise_rad)?;
        require_non_negative("accel_noise_rad_s2", self.accel_noise_rad_s2)?;
        require_finite("accel_bias_rad_s2", self.accel_bias_rad_s2)?;
        if let Some(v) = self.velocity_limit_rad_s {
            require_positive("velocity_limit_rad_s", v)?;
        }
        require_non_negative("backlash_rad", self.backlash_rad)?;
        require_non_negative("coulomb_friction_rad_s", self.coulomb_friction_rad_s)?;
        require_non_negative("static_friction_rad_s", self.static_friction_rad_s)?;
        if self.static_friction_rad_s < self.coulomb_friction_rad_s {
            return Err(Error::invalid(
                "static_friction_rad_s",
                "must be at least the Coulomb friction (the breakaway friction is not below the \
                 sliding one)",
            ));
        }
        require_positive("substep_s", self.substep_s)?;
        require_positive("derivative_filter_rad_s", self.derivative_filter_rad_s)?;
        require_positive("stop_rate_rad_s2", self.stop_rate_rad_s2)?;
        let corner = match self.velocity_estimate {
            VelocityEstimate::Leaky { corner_rad_s }
            | VelocityEstimate::Complementary { corner_rad_s } => corner_rad_s,
        };
        require_positive("velocity_corner_rad_s", corner)?;
        Ok(())
    }
}
