//! `[hardware]`: the digital controller's board, sensors and drive (see `docs/hardware.md`).
//! Every key is optional; an absent key takes the ideal value of
//! [`HardwareSettings::ideal`] (at 1 kHz). Degrees are converted to radians here.

use super::reader::Section;
use super::SimulationSettings;
use crate::diagnostic::ScenarioError;
use crate::digital::{controller_config, ControllerSpec};
use crate::hardware::HardwareSettings;
use crate::hardware::Method;
use crate::limits::{MAX_BITS, MAX_SUBSTEPS};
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
    let ticks = (simulation.duration_s * hw.sample_rate_hz).round();
    if !(1.0..=super::MAX_INTERVALS as f64).contains(&ticks) {
        return Err(sec.error_at_value(
            "sample_rate_hz",
            format!(
                "`{}` = {} Hz over the {} s run is {ticks:.0} ticks; between 1 and {} are allowed",
                sec.key_path("sample_rate_hz"),
                hw.sample_rate_hz,
                simulation.duration_s,
                super::MAX_INTERVALS
            ),
            "too many or too few ticks",
            Some("change `sample_rate_hz` or [simulation] `duration_s`".into()),
        ));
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
    if hw.static_friction_rad_s < hw.coulomb_friction_rad_s {
        return Err(sec.error_at_value(
            "static_friction_deg_s",
            format!(
                "`{}` must be at least `{}` (the breakaway friction is not below the sliding one)",
                sec.key_path("static_friction_deg_s"),
                sec.key_path("coulomb_friction_deg_s")
            ),
            "below the Coulomb friction",
            None,
        ));
    }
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

    let nyquist = std::f64::consts::PI * hw.sample_rate_hz;
    let method = sec.choice("discretization", &["tustin", "zoh", "matched"])?;
    let below_nyquist = |key: &str, w: f64| -> Result<f64> {
        if w >= nyquist {
            return Err(sec.error_at_value(
                key,
                format!(
                    "`{}` = {w} rad/s is not below the Nyquist frequency π·f_s = {nyquist} rad/s",
                    sec.key_path(key)
                ),
                "above the Nyquist frequency",
                Some("lower it or raise `sample_rate_hz`".into()),
            ));
        }
        Ok(w)
    };
    below_nyquist("velocity_corner_rad_s", corner)?;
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
                prewarp_rad_s: prewarp
                    .map(|w| below_nyquist("prewarp_rad_s", w))
                    .transpose()?,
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
                match_rad_s: below_nyquist("match_rad_s", matched.unwrap_or(0.0))?,
            }
        }
    };

    // A nonlinear drive is simulated in substeps: bound their number (a tiny `substep_s` would
    // otherwise run for hours, or practically forever).
    let substeps = ticks * hw.substeps_per_tick(spec.feedback.is_none());
    if substeps > MAX_SUBSTEPS as f64 {
        let key = [
            "substep_s",
            "backlash_deg",
            "coulomb_friction_deg_s",
            "static_friction_deg_s",
            "velocity_limit_deg_s",
        ]
        .into_iter()
        .find(|k| sec.has(k))
        .unwrap_or("substep_s");
        let what = if key == "substep_s" {
            format!("`{}` = {:e} s", sec.key_path(key), hw.substep_s)
        } else {
            format!(
                "`{}` (a nonlinear drive, simulated in substeps of `{}` = {:e} s, the default)",
                sec.key_path(key),
                sec.key_path("substep_s"),
                hw.substep_s
            )
        };
        return Err(sec.error_at_value(
            key,
            format!(
                "{what} over the {} s run at {} Hz is {substeps:.3e} plant substeps; at most \
                 {MAX_SUBSTEPS} are allowed",
                simulation.duration_s, hw.sample_rate_hz
            ),
            "too many substeps",
            Some("lengthen `substep_s` or shorten [simulation] `duration_s`".into()),
        ));
    }

    // The controller must build: report what flexarm-rt or the discretisation rejects here.
    if let Err(e) = controller_config(spec, &hw) {
        return Err(sec.ctx().error(
            sec.span(),
            "hardware",
            format!(
                "in {}: the digital controller cannot be built: {e}",
                sec.display_name()
            ),
            "for this hardware",
            None,
        ));
    }
    Ok(Some(hw))
}
