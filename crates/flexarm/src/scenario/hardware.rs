//! `[hardware]`: the digital controller's board, sensors and drive (see `docs/hardware.md`).
//! Every key is optional; an absent key takes the ideal value of
//! [`HardwareSettings::ideal`] (at 1 kHz). Degrees are converted to radians here.

use super::checks;
use super::reader::Section;
use super::SimulationSettings;
use crate::diagnostic::ScenarioError;
use crate::digital::ControllerSpec;
use crate::hardware::HardwareSettings;
use crate::hardware::Method;
use crate::limits::{self, Range, MAX_BITS};
use crate::RAD_PER_DEG;
use flexarm_rt::signal::VelocityEstimate;

type Result<T> = std::result::Result<T, ScenarioError>;

/// The keys of `[hardware]`.
pub(crate) const HARDWARE_KEYS: &[&str] = &[
    "sample_rate_hz",
    "computation_delay_ticks",
    "adc_bits",
    "dac_bits",
    "hub_range_deg",
    "deflection_range_deg",
    "accel_range_deg_s2",
    "dac_velocity_range_deg_s",
    "dac_position_range_deg",
    "hub_noise_deg",
    "deflection_noise_deg",
    "accel_noise_deg_s2",
    "accel_bias_deg_s2",
    "seed",
    "velocity_limit_deg_s",
    "backlash_deg",
    "coulomb_friction_deg_s",
    "static_friction_deg_s",
    "substep_s",
    "velocity_estimate",
    "velocity_corner_rad_s",
    "derivative_filter_rad_s",
    "discretization",
    "prewarp_rad_s",
    "match_rad_s",
    "stop_rate_deg_s2",
];

/// The default sample rate (Hz).
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 1000.0;

/// An integer in `lo ..= hi`, if given (read exactly: a TOML integer, not a float).
fn integer(sec: &Section<'_, '_>, key: &str, lo: i64, hi: i64) -> Result<Option<i64>> {
    let Some(v) = sec.integer(key)? else {
        return Ok(None);
    };
    if v < lo || v > hi {
        return Err(sec.error_at_value(
            key,
            format!(
                "`{}` must be an integer from {lo} to {hi} (got {v})",
                sec.key_path(key)
            ),
            "not an allowed integer",
            None,
        ));
    }
    Ok(Some(v))
}

/// A value checked against its range as written (in the file's units), if given.
fn ranged(
    sec: &Section<'_, '_>,
    key: &'static str,
    v: Option<f64>,
    range: Range,
) -> Result<Option<f64>> {
    if let Some(x) = v {
        checks::in_range("hardware", key, x, range).map_err(|e| e.locate(sec))?;
    }
    Ok(v)
}

/// `[hardware]` → [`HardwareSettings`]; `None` if the section is absent. `simulation` bounds the
/// number of ticks; `spec` is the controller, built once here so that a controller flexarm-rt
/// would reject is reported at parse time.
pub(crate) fn hardware(
    sec: &Section<'_, '_>,
    simulation: &SimulationSettings,
    spec: &ControllerSpec<'_>,
) -> Result<Option<HardwareSettings>> {
    if !sec.is_present() {
        return Ok(None);
    }
    sec.check_keys(HARDWARE_KEYS)?;
    let d = RAD_PER_DEG;
    let mut hw = HardwareSettings::ideal(DEFAULT_SAMPLE_RATE_HZ);
    use limits::{
        ACCELERATION_DEG_S2, ANGLE_RANGE_DEG, BACKLASH_DEG, FREQUENCY_RAD_S, FRICTION_DEG_S,
        MATCH_RAD_S, SAMPLE_RATE_HZ, SUBSTEP_S, VELOCITY_DEG_S,
    };
    // Each value is checked against its range as the file writes it (in degrees), so the
    // message shows what the user wrote.
    let positive = |key: &'static str, range: Range| -> Result<Option<f64>> {
        ranged(sec, key, sec.positive(key)?, range)
    };
    let non_negative = |key: &'static str, range: Range| -> Result<Option<f64>> {
        ranged(sec, key, sec.non_negative(key)?, range)
    };
    if let Some(f) = positive("sample_rate_hz", SAMPLE_RATE_HZ)? {
        hw.sample_rate_hz = f;
    }
    if let Some(v) = integer(sec, "computation_delay_ticks", 0, 1)? {
        hw.computation_delay = v == 1;
    }
    let max_bits = i64::from(MAX_BITS);
    // In 1 ..= MAX_BITS, so the conversions are exact.
    hw.adc_bits = integer(sec, "adc_bits", 1, max_bits)?.map(|b| b as u32);
    hw.dac_bits = integer(sec, "dac_bits", 1, max_bits)?.map(|b| b as u32);
    let pos = |key: &'static str, slot: &mut f64, scale: f64, range: Range| -> Result<()> {
        if let Some(v) = positive(key, range)? {
            *slot = v * scale;
        }
        Ok(())
    };
    pos("hub_range_deg", &mut hw.hub_range_rad, d, ANGLE_RANGE_DEG)?;
    pos(
        "deflection_range_deg",
        &mut hw.deflection_range_rad,
        d,
        ANGLE_RANGE_DEG,
    )?;
    pos(
        "accel_range_deg_s2",
        &mut hw.accel_range_rad_s2,
        d,
        ACCELERATION_DEG_S2,
    )?;
    pos(
        "dac_velocity_range_deg_s",
        &mut hw.dac_velocity_range_rad_s,
        d,
        VELOCITY_DEG_S,
    )?;
    pos(
        "dac_position_range_deg",
        &mut hw.dac_position_range_rad,
        d,
        ANGLE_RANGE_DEG,
    )?;
    pos("substep_s", &mut hw.substep_s, 1.0, SUBSTEP_S)?;
    pos(
        "derivative_filter_rad_s",
        &mut hw.derivative_filter_rad_s,
        1.0,
        FREQUENCY_RAD_S,
    )?;
    pos(
        "stop_rate_deg_s2",
        &mut hw.stop_rate_rad_s2,
        d,
        ACCELERATION_DEG_S2,
    )?;
    // A noise (and the bias) is bounded by its channel's range: checked below, once the
    // ranges are read, on the value as written.
    let noise = |key: &str| -> Result<f64> { Ok(sec.non_negative(key)?.unwrap_or(0.0) * d) };
    hw.hub_noise_rad = noise("hub_noise_deg")?;
    hw.deflection_noise_rad = noise("deflection_noise_deg")?;
    hw.accel_noise_rad_s2 = noise("accel_noise_deg_s2")?;
    hw.backlash_rad = non_negative("backlash_deg", BACKLASH_DEG)?.unwrap_or(0.0) * d;
    hw.coulomb_friction_rad_s =
        non_negative("coulomb_friction_deg_s", FRICTION_DEG_S)?.unwrap_or(0.0) * d;
    hw.static_friction_rad_s = match non_negative("static_friction_deg_s", FRICTION_DEG_S)? {
        Some(v) => v * d,
        None => hw.coulomb_friction_rad_s,
    };
    hw.accel_bias_rad_s2 = sec.number("accel_bias_deg_s2")?.unwrap_or(0.0) * d;
    // TOML integers are i64: every one from 0 up is an exact u64 seed.
    hw.seed = integer(sec, "seed", 0, i64::MAX)?.map_or(0, |s| s.unsigned_abs());
    hw.velocity_limit_rad_s = positive("velocity_limit_deg_s", VELOCITY_DEG_S)?.map(|v| v * d);

    let corner = positive("velocity_corner_rad_s", FREQUENCY_RAD_S)?.unwrap_or(0.5);
    hw.velocity_estimate = match sec.choice("velocity_estimate", &["complementary", "leaky"])? {
        None | Some(0) => VelocityEstimate::Complementary {
            corner_rad_s: corner,
        },
        Some(_) => VelocityEstimate::Leaky {
            corner_rad_s: corner,
        },
    };

    let method = sec.choice("discretization", &["tustin", "zoh", "matched"])?;
    let prewarp = positive("prewarp_rad_s", FREQUENCY_RAD_S)?;
    let matched = non_negative("match_rad_s", MATCH_RAD_S)?;
    let misplaced = |key: &str, method_name: &str| {
        sec.error_at_key(
            key,
            format!(
                "`{}` applies only to discretization = \"{method_name}\"",
                sec.key_path(key)
            ),
            "not used by this discretization",
            Some(format!(
                "remove it, or set discretization = \"{method_name}\""
            )),
        )
    };
    hw.discretization = match method {
        None | Some(0) => {
            if matched.is_some() {
                return Err(misplaced("match_rad_s", "matched"));
            }
            Method::Tustin {
                prewarp_rad_s: prewarp,
            }
        }
        Some(1) => {
            if prewarp.is_some() {
                return Err(misplaced("prewarp_rad_s", "tustin"));
            }
            if matched.is_some() {
                return Err(misplaced("match_rad_s", "matched"));
            }
            Method::Zoh
        }
        Some(_) => {
            if prewarp.is_some() {
                return Err(misplaced("prewarp_rad_s", "tustin"));
            }
            Method::MatchedPoleZero {
                match_rad_s: matched.unwrap_or(0.0),
            }
        }
    };

    // Each field on its own (the ranges and limits above were read as positive, so this finds
    // what only the combination breaks: static friction below the Coulomb friction).
    hw.validate().map_err(|e| field_error(sec, e))?;
    for (key, _, range_rad) in checks::noise_keys(&hw) {
        if let Some(v) = sec.number(key)? {
            checks::noise_within(key, v, range_rad / d).map_err(|v| v.locate(sec))?;
        }
    }
    checks::hardware(&hw, simulation, spec, &|k| sec.has(k)).map_err(|v| v.locate(sec))?;
    Ok(Some(hw))
}

/// The `[hardware]` key (in the file's units) of a [`HardwareSettings`] field (in SI).
const FIELD_KEYS: &[(&str, &str)] = &[
    ("hub_range_rad", "hub_range_deg"),
    ("deflection_range_rad", "deflection_range_deg"),
    ("accel_range_rad_s2", "accel_range_deg_s2"),
    ("dac_velocity_range_rad_s", "dac_velocity_range_deg_s"),
    ("dac_position_range_rad", "dac_position_range_deg"),
    ("hub_noise_rad", "hub_noise_deg"),
    ("deflection_noise_rad", "deflection_noise_deg"),
    ("accel_noise_rad_s2", "accel_noise_deg_s2"),
    ("accel_bias_rad_s2", "accel_bias_deg_s2"),
    ("velocity_limit_rad_s", "velocity_limit_deg_s"),
    ("backlash_rad", "backlash_deg"),
    ("coulomb_friction_rad_s", "coulomb_friction_deg_s"),
    ("static_friction_rad_s", "static_friction_deg_s"),
    ("stop_rate_rad_s2", "stop_rate_deg_s2"),
];

/// A [`HardwareSettings::validate`] error located at the key of the field it names.
fn field_error(sec: &Section<'_, '_>, e: crate::Error) -> ScenarioError {
    let field = match &e {
        crate::Error::InvalidParameter { name, .. } => name.as_str(),
        _ => "",
    };
    let key = FIELD_KEYS
        .iter()
        .find(|(f, _)| *f == field)
        .map_or(field, |(_, k)| *k);
    if key.is_empty() {
        return sec.ctx().error(
            sec.span(),
            "hardware",
            format!("in {}: {e}", sec.display_name()),
            "here",
            None,
        );
    }
    sec.error_at_value(
        key,
        format!("`{}`: {e}", sec.key_path(key)),
        "invalid",
        None,
    )
}
