//! `flexarm export SCENARIO --out DIR`: the digital controller a scenario with `[hardware]`
//! designs, for C firmware (crates/flexarm-rt-ffi, docs/firmware.md):
//!
//! | file | content |
//! |---|---|
//! | `controller.h` | `FLEXARM_CONTROLLER_CONFIG`, a C99 initialiser of `FlexarmRtConfig` (`flexarm_rt.h`) |
//! | `controller.json` | the same fields and values, with the scenario, scheme, sample rate and flexarm version |
//! | `plant.h` | the plant as the sampled-data simulation steps it between ticks (the exact one-tick map `Φ`, `Ψ`), the converters and the run's length — written when a C program can reproduce the simulation (a linear drive, no sensor noise); `examples/firmware/` steps it |
//!
//! The numbers are the ones `flexarm simulate` runs on the same scenario: the configuration
//! comes from the sampled-data simulator itself ([`SampledSimulator::config`], i.e.
//! `flexarm::digital::controller_config`), the plant map from [`SampledSimulator::tick_map`].

use crate::io::Outputs;
use crate::load;
use anyhow::{bail, Context};
use flexarm::sampled::{DriveMode, SampledSimulator};
use flexarm_rt_ffi::{FieldValue, FlexarmRtConfig};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `flexarm export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML) with a `[hardware]` section.
    pub scenario: PathBuf,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `flexarm export`.
///
/// # Errors
/// An unreadable or invalid scenario, one without `[hardware]`, a controller flexarm-rt
/// refuses, or a failed write. Nothing is written unless everything was computed.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let source = args.scenario.display().to_string();
    // The headers name the scenario by its file name only: no build machine's path in firmware.
    let file_name = args
        .scenario
        .file_name()
        .map_or_else(|| source.clone(), |n| n.to_string_lossy().into_owned());
    let Some(hw) = s.hardware() else {
        bail!(
            "`{source}` has no [hardware] section: export needs the board it runs on (at least \
             `sample_rate_hz`; docs/hardware.md)"
        );
    };
    if s.modal_beam().is_some() {
        bail!("`{source}`: [hardware] with the beam's modal model (`[arm.beam] modes`) is not exported: plant.h holds the lumped arm's four-state map only; remove `modes`");
    }
    let sim = SampledSimulator::new(
        &s.controller_spec(),
        &s.plant(),
        s.simulation().duration_s,
        hw,
    )
    .context("the scenario's digital controller cannot be built")?;
    let config = sim.config();
    let c = FlexarmRtConfig::from_config(config).map_err(|why| {
        anyhow::anyhow!(
            "`{source}`: hardware.sample_rate_hz = {} cannot be exported: {why}",
            hw.sample_rate_hz
        )
    })?;
    // The C form must give back exactly the configuration the simulation runs.
    match c.to_config() {
        Ok((back, _)) if back == *config => {}
        _ => bail!("internal: the C configuration does not reproduce the simulation's"),
    }
    let meta = Meta {
        name: s.name().to_string(),
        source: file_name,
        scheme: config.scheme.name(),
        sample_rate_hz: hw.sample_rate_hz,
    };
    let mut out = Outputs::new();
    out.add("controller.h", controller_h(&meta, &c)?);
    out.add(
        "controller.json",
        crate::io::json_pretty(&controller_json(&meta, &c))?,
    );
    let plant = plant_h(&meta, &sim);
    match &plant {
        Ok(text) => out.add("plant.h", text.clone()),
        Err(_) => out.remove_stale("plant.h"),
    }
    out.commit(&args.out)?;

    crate::outln!("{}", s.name());
    crate::outln!(
        "  controller: {} at {} Hz (sample_s = {:?} s), {} motion",
        meta.scheme,
        meta.sample_rate_hz,
        c.sample_s,
        config.profile.kind().name()
    );
    if let Err(why) = &plant {
        crate::outln!("  plant.h not written: {why}");
    }
    let names: Vec<String> = out
        .names()
        .iter()
        .map(|n| args.out.join(n).display().to_string())
        .collect();
    crate::outln!("wrote {}", names.join(", "));
    Ok(())
}

struct Meta {
    name: String,
    source: String,
    scheme: &'static str,
    sample_rate_hz: f64,
}

/// Text safe inside a C block comment: no `*/`, no control characters.
fn comment_text(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect::<String>()
        .replace("*/", "* /")
}

/// A C `double` literal that reads back to the same value: Rust's shortest round-trip form
/// (`0.001`, `100.0`, `1.7976931348623157e308`), always with a `.` or an exponent.
fn c_double(v: f64) -> anyhow::Result<String> {
    if !v.is_finite() {
        bail!("internal: a non-finite value ({v}) in a validated configuration");
    }
    Ok(format!("{v:?}"))
}

fn c_vector(v: &[f64]) -> anyhow::Result<String> {
    let items: anyhow::Result<Vec<String>> = v.iter().map(|x| c_double(*x)).collect();
    Ok(format!("{{{}}}", items?.join(", ")))
}

fn header_comment(out: &mut String, file: &str, meta: &Meta, what: &str) {
    let _ = writeln!(
        out,
        "/* {file}: {what}\n * scenario \"{}\" ({}), exported by flexarm {}.\n * scheme {}, sample rate {} Hz (sample period {:?} s).\n * The numbers the sampled-data simulation (`flexarm simulate` on this scenario) runs.\n * Generated by `flexarm export`: do not edit. */",
        comment_text(&meta.name),
        comment_text(&meta.source),
        env!("CARGO_PKG_VERSION"),
        meta.scheme,
        meta.sample_rate_hz,
        1.0 / meta.sample_rate_hz,
    );
}

/// `controller.h`: the configuration as a C99 designated initialiser.
fn controller_h(meta: &Meta, c: &FlexarmRtConfig) -> anyhow::Result<String> {
    let mut out = String::new();
    header_comment(
        &mut out,
        "controller.h",
        meta,
        "the digital controller, a FlexarmRtConfig for flexarm_rt_init (flexarm_rt.h)",
    );
    out.push_str("#ifndef FLEXARM_CONTROLLER_H\n#define FLEXARM_CONTROLLER_H\n\n");
    out.push_str("#include \"flexarm_rt.h\"\n\n");
    let _ = writeln!(
        out,
        "#if FLEXARM_RT_ABI_VERSION != {abi}\n#error \"controller.h was exported for FLEXARM_RT_ABI_VERSION {abi}: export it again\"\n#endif\n",
        abi = flexarm_rt_ffi::FLEXARM_RT_ABI_VERSION
    );
    let rate = c.sample_rate_hz;
    let _ = writeln!(
        out,
        "/* The sample rate (Hz): call flexarm_rt_step this often (flexarm_rt_init refuses a\n * sample_s that is not its period). Integers, for #if and timer registers. */\n#define FLEXARM_CONTROLLER_SAMPLE_RATE_HZ {rate}"
    );
    if 1_000_000 % rate == 0 {
        let _ = writeln!(
            out,
            "#define FLEXARM_CONTROLLER_PERIOD_US {}\n",
            1_000_000 / rate
        );
    } else {
        let _ = writeln!(
            out,
            "/* No FLEXARM_CONTROLLER_PERIOD_US: the period, 1/{rate} s, is no whole number of µs. */\n"
        );
    }
    out.push_str(
        "/* The configuration, as an initialiser: define the object in one translation unit,\n *   static const FlexarmRtConfig config = FLEXARM_CONTROLLER_CONFIG_INIT;\n * and pass it to FLEXARM_RT_INIT(&controller, &config, &error). */\n#define FLEXARM_CONTROLLER_CONFIG_INIT { \\\n",
    );
    for (name, value) in c.fields() {
        let text = match value {
            // "No limit" by its name, which means FLT_MAX in the f32 build (DBL_MAX overflows).
            FieldValue::F64(v) if name == "velocity_limit_rad_s" && v == f64::MAX => {
                "FLEXARM_RT_NO_LIMIT".to_string()
            }
            FieldValue::F64(v) => c_double(v)?,
            FieldValue::Unsigned(v) => match FlexarmRtConfig::constant_name(name, v) {
                Some(constant) => constant.to_string(),
                None => format!("{v}u"),
            },
            FieldValue::Vector(v) => c_vector(v)?,
            FieldValue::Matrix(m) => {
                let rows: anyhow::Result<Vec<String>> = m.iter().map(|r| c_vector(r)).collect();
                format!("{{{}}}", rows?.join(", "))
            }
        };
        let _ = writeln!(out, "    .{name} = {text}, \\");
    }
    out.push_str("}\n\n#endif /* FLEXARM_CONTROLLER_H */\n");
    Ok(out)
}

/// `controller.json`: the same fields, numbers as JSON numbers, enumerations as their values
/// (and, beside them, `<field>_name`: the C constant).
fn controller_json(meta: &Meta, c: &FlexarmRtConfig) -> serde_json::Value {
    let mut fields = serde_json::Map::new();
    for (name, value) in c.fields() {
        let v = match value {
            FieldValue::F64(v) => serde_json::json!(v),
            FieldValue::Unsigned(v) => {
                if let Some(constant) = FlexarmRtConfig::constant_name(name, v) {
                    fields.insert(format!("{name}_name"), serde_json::json!(constant));
                }
                serde_json::json!(v)
            }
            FieldValue::Vector(v) => serde_json::json!(v),
            FieldValue::Matrix(m) => serde_json::json!(m),
        };
        fields.insert(name.to_string(), v);
    }
    serde_json::json!({
        "flexarm_version": env!("CARGO_PKG_VERSION"),
        "scenario": meta.name,
        "source": meta.source,
        "scheme": meta.scheme,
        "sample_rate_hz": meta.sample_rate_hz,
        "config": fields,
    })
}

/// `plant.h`, or why a C program could not reproduce the simulation with it.
fn plant_h(meta: &Meta, sim: &SampledSimulator) -> Result<String, String> {
    let hw = sim.hardware();
    let Some(map) = sim.tick_map() else {
        return Err(
            "the drive is nonlinear (backlash, friction, or a velocity limit in the drive's own \
             position loop): the simulation divides each tick into substeps"
                .into(),
        );
    };
    if hw.hub_noise_rad != 0.0 || hw.deflection_noise_rad != 0.0 || hw.accel_noise_rad_s2 != 0.0 {
        return Err("the sensors are noisy: the C plant model has no noise streams".into());
    }
    let d = |v: f64| c_double(v).map_err(|e| e.to_string());
    let vec = |v: &[f64]| c_vector(v).map_err(|e| e.to_string());
    let mut out = String::new();
    header_comment(
        &mut out,
        "plant.h",
        meta,
        "the plant and converters as the sampled-data simulation steps them between ticks",
    );
    for line in [
        "/* State s = [x_m, xdot_m, y, ydot] (motor = hub angle, arm tip; rad, rad/s), from rest at 0.",
        " * Each tick k = 0 .. FLEXARM_PLANT_TICKS: the sensors read hub = s[0], deflection = s[2] - s[0],",
        " * acceleration = ACCEL_ROW . s (+ bias), through the A/D; the controller steps; its drive",
        " * command goes through the D/A, is held for the tick (one tick later with the computation",
        " * delay), is limited to +-VELOCITY_LIMIT (velocity drive), and",
        " *   w = INPUT_GAIN_PER_S * u / TIME_CONSTANT_S;  s <- PHI s + PSI_DRIVE w   (exact: ZOH).",
        " * A converter with BITS > 0 rounds v/LSB to the nearest code (half away from zero) and clips",
        " * it to [-2^(BITS-1), 2^(BITS-1) - 1]; value = code * LSB. Needs <math.h> (HUGE_VAL). */",
    ] {
        out.push_str(line);
        out.push('\n');
    }
    out.push_str("#ifndef FLEXARM_PLANT_H\n#define FLEXARM_PLANT_H\n\n");
    let n_ticks = sim.n_ticks();
    let mut defs: Vec<(&str, String)> = vec![
        ("FLEXARM_PLANT_TICKS", format!("{n_ticks}")),
        ("FLEXARM_PLANT_SAMPLE_S", d(hw.sample_s())?),
        (
            "FLEXARM_PLANT_POSITION_DRIVE",
            u8::from(sim.drive_mode() == DriveMode::Position).to_string(),
        ),
        (
            "FLEXARM_PLANT_COMPUTATION_DELAY",
            u8::from(hw.computation_delay).to_string(),
        ),
        (
            "FLEXARM_PLANT_REST_DRIVE",
            d(match sim.drive_mode() {
                DriveMode::Position => sim.config().start_rad,
                DriveMode::Velocity => 0.0,
            })?,
        ),
        ("FLEXARM_PLANT_INPUT_GAIN_PER_S", d(map.input_gain_per_s)?),
        ("FLEXARM_PLANT_TIME_CONSTANT_S", d(map.time_constant_s)?),
        (
            "FLEXARM_PLANT_VELOCITY_LIMIT_RAD_S",
            match hw.velocity_limit_rad_s {
                Some(v) => d(v)?,
                None => "HUGE_VAL".into(),
            },
        ),
        ("FLEXARM_PLANT_ACCEL_BIAS_RAD_S2", d(hw.accel_bias_rad_s2)?),
        (
            "FLEXARM_PLANT_ADC_BITS",
            hw.adc_bits.unwrap_or(0).to_string(),
        ),
        (
            "FLEXARM_PLANT_DAC_BITS",
            hw.dac_bits.unwrap_or(0).to_string(),
        ),
    ];
    let lsb = |bits: Option<u32>, range: f64| match bits {
        Some(b) => range / f64::from(b - 1).exp2(),
        None => 0.0,
    };
    let dac_range = match sim.drive_mode() {
        DriveMode::Position => hw.dac_position_range_rad,
        DriveMode::Velocity => hw.dac_velocity_range_rad_s,
    };
    defs.push(("FLEXARM_PLANT_DAC_LSB", d(lsb(hw.dac_bits, dac_range))?));
    for (name, value) in defs {
        let _ = writeln!(out, "#define {name} {value}");
    }
    let _ = writeln!(
        out,
        "\n/* A/D LSB of the hub (rad), deflection (rad) and accelerometer (rad/s^2) channels. */\nstatic const double FLEXARM_PLANT_ADC_LSB[3] = {};",
        vec(&[
            lsb(hw.adc_bits, hw.hub_range_rad),
            lsb(hw.adc_bits, hw.deflection_range_rad),
            lsb(hw.adc_bits, hw.accel_range_rad_s2),
        ])?
    );
    let rows: Result<Vec<String>, String> = map.phi.iter().map(|r| vec(r)).collect();
    let _ = writeln!(
        out,
        "static const double FLEXARM_PLANT_PHI[4][4] = {{{}}};",
        rows?.join(",\n    ")
    );
    let _ = writeln!(
        out,
        "static const double FLEXARM_PLANT_PSI_DRIVE[4] = {};",
        vec(&map.psi_drive)?
    );
    let _ = writeln!(
        out,
        "static const double FLEXARM_PLANT_ACCEL_ROW[4] = {};",
        vec(&map.accel_row)?
    );
    out.push_str("\n#endif /* FLEXARM_PLANT_H */\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_doubles_read_back_exactly() {
        for v in [
            0.0,
            1.0,
            -std::f64::consts::PI,
            0.001,
            8.522115488253562e-5,
            1e-300,
            f64::MAX,
        ] {
            let text = c_double(v).unwrap();
            // A C double literal: a '.' or an exponent, so `1` is never an int.
            assert!(text.contains('.') || text.contains('e'), "{text}");
            assert_eq!(text.parse::<f64>().unwrap(), v);
        }
        assert!(c_double(f64::NAN).is_err());
    }

    #[test]
    fn comments_cannot_be_closed_early() {
        assert_eq!(comment_text("a */ b\nc"), "a * / b c");
    }
}
