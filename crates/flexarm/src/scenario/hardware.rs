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
use crate::limits::MAX_BITS;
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

/// The largest seed (2⁵³, so that every seed is an exact TOML integer read through `f64`).
const MAX_SEED: f64 = 9_007_199_254_740_992.0;

/// An integer in `lo ..= hi`, if given.
fn integer(sec: &Section<'_, '_>, key: &str, lo: f64, hi: f64) -> Result<Option<f64>> {
    let Some(v) = sec.number(key)? else {
        return Ok(None);
    };
    if v.fract() != 0.0 || v < lo || v > hi {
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
    if let Some(f) = sec.positive("sample_rate_hz")? {
        hw.sample_rate_hz = f;
    }
    if let Some(v) = integer(sec, "computation_delay_ticks", 0.0, 1.0)? {
        hw.computation_delay = v == 1.0;
    }
    let max_bits = MAX_BITS as f64;
    hw.adc_bits = integer(sec, "adc_bits", 1.0, max_bits)?.map(|b| b as u32);
    hw.dac_bits = integer(sec, "dac_bits", 1.0, max_bits)?.map(|b| b as u32);
    let pos = |key: &str, slot: &mut f64, scale: f64| -> Result<()> {
        if let Some(v) = sec.positive(key)? {
            *slot = v * scale;
        }
        Ok(())
    };
    pos("hub_range_deg", &mut hw.hub_range_rad, d)?;
    pos("deflection_range_deg", &mut hw.deflection_range_rad, d)?;
    pos("accel_range_deg_s2", &mut hw.accel_range_rad_s2, d)?;
    pos(
        "dac_velocity_range_deg_s",
        &mut hw.dac_velocity_range_rad_s,
        d,
    )?;
    pos("dac_position_range_deg", &mut hw.dac_position_range_rad, d)?;
    pos("substep_s", &mut hw.substep_s, 1.0)?;
    pos(
        "derivative_filter_rad_s",
        &mut hw.derivative_filter_rad_s,
        1.0,
    )?;
    pos("stop_rate_deg_s2", &mut hw.stop_rate_rad_s2, d)?;
    let nonneg = |key: &str| -> Result<f64> { Ok(sec.non_negative(key)?.unwrap_or(0.0) * d) };
    hw.hub_noise_rad = nonneg("hub_noise_deg")?;
    hw.deflection_noise_rad = nonneg("deflection_noise_deg")?;
    hw.accel_noise_rad_s2 = nonneg("accel_noise_deg_s2")?;
    hw.backlash_rad = nonneg("backlash_deg")?;
    hw.coulomb_friction_rad_s = nonneg("coulomb_friction_deg_s")?;
    hw.static_friction_rad_s = match sec.non_negative("static_friction_deg_s")? {
        Some(v) => v * d,
        None => hw.coulomb_friction_rad_s,
    };
    hw.accel_bias_rad_s2 = sec.number("accel_bias_deg_s2")?.unwrap_or(0.0) * d;
    hw.seed = integer(sec, "seed", 0.0, MAX_SEED)?.unwrap_or(0.0) as u64;
    hw.velocity_limit_rad_s = sec.positive("velocity_limit_deg_s")?.map(|v| v * d);

    let corner = sec.positive("velocity_corner_rad_s")?.unwrap_or(0.5);
    hw.velocity_estimate = match sec.choice("velocity_estimate", &["complementary", "leaky"])? {
        None | Some(0) => VelocityEstimate::Complementary {
            corner_rad_s: corner,
        },
        Some(_) => VelocityEstimate::Leaky {
            corner_rad_s: corner,
        },
    };

    let method = sec.choice("discretization", &["tustin", "zoh", "matched"])?;
    let prewarp = sec.positive("prewarp_rad_s")?;
    let matched = sec.non_negative("match_rad_s")?;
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
