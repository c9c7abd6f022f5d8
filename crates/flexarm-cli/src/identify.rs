//! `flexarm identify LOG.csv --out DIR`: the servo and arm of a rig from its log
//! (docs/identification.md). Glue only: the numerics are `flexarm::identify`.

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::identify::{Channel, Estimate, Hold, Identification, Log, Options};
use flexarm::scenario::Scenario;
use flexarm::DEG_PER_RAD;
use flexarm_plot::{Figure, LinePlot, RefLine, Series, PALETTE};
use serde_json::{json, Map, Value};
use std::f64::consts::PI;
use std::path::PathBuf;

/// Arguments of `flexarm identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV with a header: t_s, command_deg or corrected_command_deg, and any of
    /// servo_deg, arm_deg, deflection_deg, accel_deg_s2).
    pub log: PathBuf,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
    /// The scenario identified.toml is based on (default: the paper's).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// How the logged command is read between samples: held (zoh), linear, or linear with
    /// jumps where the samples show one (auto).
    #[arg(long, value_enum, default_value = "auto")]
    pub command_hold: HoldArg,
    /// Write the fit even when the log does not identify the plant: the parameters it does
    /// not determine are marked `"identified": false`, without intervals (the default refuses
    /// such a log with the reason, exit 1).
    #[arg(long)]
    pub allow_poor_fit: bool,
}

/// The `--command-hold` values.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum HoldArg {
    /// Zero-order hold.
    Zoh,
    /// Linear between samples.
    Linear,
    /// Linear, with jumps where a sample's slope disagrees with both neighbours.
    Auto,
}

impl From<HoldArg> for Hold {
    fn from(h: HoldArg) -> Self {
        match h {
            HoldArg::Zoh => Hold::Zoh,
            HoldArg::Linear => Hold::Linear,
            HoldArg::Auto => Hold::Auto,
        }
    }
}

/// Runs `flexarm identify`.
///
/// # Errors
/// An unreadable or invalid log (located at its row and column), an invalid base scenario, a
/// failed fit, plot or write. Nothing is written unless everything was computed.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let text = load::table_text(&args.log, "log")?;
    let log = Log::from_csv_str(&text)
        .with_context(|| format!("invalid log `{}`", args.log.display()))?;
    let base = load::scenario(args.scenario.as_deref())?;
    let base_text = match &args.scenario {
        Some(p) => Some(load::toml_text(p, "base scenario")?),
        None => None,
    };
    let id = flexarm::identify::identify(
        &log,
        Options {
            hold: args.command_hold.into(),
            allow_poor_fit: args.allow_poor_fit,
            ..Options::default()
        },
    )
    .context("identification failed")?;
    let toml_text = identified_toml(&id, &base, base_text.as_deref(), args.scenario.as_deref())?;

    let mut out = Outputs::new();
    out.add("identification.json", io::json_pretty(&report(&id))?);
    out.add("identified.toml", toml_text);
    let fig = fit_figure(&log, &id);
    out.add("fit.svg", fig.to_svg().context("cannot draw fit.svg")?);
    out.add("fit.png", fig.to_png().context("cannot draw fit.png")?);
    out.commit(&args.out)?;

    let show = |name: &str, e: Option<&Estimate>, unit: &str| {
        format!(
            "  {name:<22}{}",
            e.map_or("undetermined".to_string(), |e| match e.ci95 {
                Some([lo, hi]) if e.identified => {
                    format!("{:.6} {unit} (95 %: {lo:.6} … {hi:.6})", e.value)
                }
                _ => format!("{:.6} {unit} (NOT identified: no interval)", e.value),
            })
        )
    };
    crate::outln!(
        "{} {} samples ({})",
        if id.not_identified.is_empty() {
            "identified from"
        } else {
            "NOT identified (--allow-poor-fit): fitted to"
        },
        id.samples,
        channel_list(&id)
    );
    crate::outln!("{}", show("time constant", Some(&id.time_constant_s), "s"));
    crate::outln!("{}", show("gain", Some(&id.gain_per_s), "1/s"));
    crate::outln!(
        "{}",
        show("natural frequency", hz(id.omega_a_rad_s).as_ref(), "Hz")
    );
    crate::outln!("{}", show("damping ratio", id.damping_ratio.as_ref(), ""));
    for n in &id.not_identified {
        crate::outln!("  NOT identified: {n}");
    }
    for n in &id.notes {
        crate::outln!("  note: {n}");
    }
    crate::outln!(
        "wrote {}",
        out.names()
            .iter()
            .map(|n| args.out.join(n).display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn hz(w: Option<Estimate>) -> Option<Estimate> {
    w.map(|e| Estimate {
        value: e.value / (2.0 * PI),
        ci95: e.ci95.map(|[a, b]| [a / (2.0 * PI), b / (2.0 * PI)]),
        identified: e.identified,
    })
}

fn channel_list(id: &Identification) -> String {
    id.channels
        .iter()
        .map(|c| c.channel.column_name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// identification.json.
fn report(id: &Identification) -> Value {
    let mut m = Map::new();
    let mut put = |key: &str, e: Option<Estimate>| {
        m.insert(key.into(), json!(e.map(|e| e.value)));
        m.insert(format!("{key}_ci95"), json!(e.and_then(|e| e.ci95)));
        m.insert(format!("{key}_identified"), json!(e.map(|e| e.identified)));
    };
    put("time_constant_s", Some(id.time_constant_s));
    put("gain_per_s", Some(id.gain_per_s));
    put("natural_frequency_hz", hz(id.omega_a_rad_s));
    put("damping_ratio", id.damping_ratio);
    let rms: Map<String, Value> = id
        .channels
        .iter()
        .map(|c| {
            (
                c.channel.column_name().to_string(),
                json!(c.rms_residual * DEG_PER_RAD),
            )
        })
        .collect();
    m.insert("rms_residual_deg".into(), Value::Object(rms));
    m.insert("samples".into(), json!(id.samples));
    m.insert(
        "channels".into(),
        json!(id
            .channels
            .iter()
            .map(|c| c.channel.column_name())
            .collect::<Vec<_>>()),
    );
    m.insert("command_hold".into(), json!(id.hold.name()));
    m.insert("command_jumps_at_s".into(), json!(id.jumps_at_s));
    m.insert(
        "rest_position_deg".into(),
        json!(id.rest_position_rad * DEG_PER_RAD),
    );
    m.insert(
        "initial_estimates".into(),
        json!({
            "time_constant_s": id.initial.time_constant_s,
            "gain_per_s": id.initial.gain_per_s,
            "natural_frequency_hz": id.initial.omega_a_rad_s.map(|w| w / (2.0 * PI)),
            "damping_ratio": id.initial.damping_ratio,
        }),
    );
    m.insert("iterations".into(), json!(id.iterations));
    m.insert("termination".into(), json!(format!("{:?}", id.termination)));
    m.insert("identified".into(), json!(id.not_identified.is_empty()));
    m.insert("not_identified".into(), json!(id.not_identified));
    m.insert("notes".into(), json!(id.notes));
    Value::Object(m)
}

/// identified.toml: the base scenario's text with `name`, `[servo]` and (when determined)
/// `[arm]` replaced; checked by the scenario parser before it is written.
fn identified_toml(
    id: &Identification,
    base: &Scenario,
    base_text: Option<&str>,
    base_path: Option<&std::path::Path>,
) -> anyhow::Result<String> {
    let mut doc: toml::Table = match base_text {
        Some(t) => t.parse().context("cannot re-read the base scenario")?,
        None => toml::Table::new(),
    };
    // A base whose command is a table names it relative to the base's directory; written
    // into another directory, identified.toml names it by its absolute path.
    if let (Some(_), Some(path)) = (base.table(), base_path) {
        let dir = path.parent().unwrap_or(std::path::Path::new(""));
        if let Some(toml::Value::Table(c)) = doc.get_mut("command") {
            if let Some(toml::Value::String(f)) = c.get_mut("file") {
                let abs = std::path::absolute(dir.join(&*f))
                    .context("cannot resolve the base's command table")?;
                *f = abs.display().to_string();
            }
        }
    }
    doc.insert(
        "name".into(),
        toml::Value::String(format!("Identified ({})", base.name())),
    );
    let mut servo = toml::Table::new();
    servo.insert("time_constant_s".into(), id.time_constant_s.value.into());
    servo.insert("gain_per_s".into(), id.gain_per_s.value.into());
    doc.insert("servo".into(), toml::Value::Table(servo));
    let mass = base.plant().arm.mass_kg();
    let mut header = String::from(
        "# Written by `flexarm identify`: the servo and the arm identified from a log.\n",
    );
    if !id.not_identified.is_empty() {
        header.push_str(
            "# NOT an identification (--allow-poor-fit): the log does not determine the \
             parameters below;\n# identification.json's `not_identified` says why.\n",
        );
    }
    if let (Some(w), Some(z)) = (id.omega_a_rad_s, id.damping_ratio) {
        let f_hz = w.value / (2.0 * PI);
        let mut arm = toml::Table::new();
        arm.insert("natural_frequency_hz".into(), f_hz.into());
        arm.insert("damping_ratio".into(), z.value.into());
        arm.insert("mass_kg".into(), mass.into());
        doc.insert("arm".into(), toml::Value::Table(arm));
        header.push_str(&format!(
            "# [arm] in the modal form: the log determines the arm's natural frequency \
             ({f_hz:.6} Hz) and damping ratio.\n# mass_kg = {mass} is the base scenario's, not \
             identified: it only scales k = mass_kg * (2 pi f)^2 and c;\n# the response to the \
             command depends on omega_a and zeta_a alone.\n"
        ));
    } else {
        header.push_str(
            "# The log does not determine the arm (no channel sees it): [arm] is the base \
             scenario's.\n",
        );
    }
    let text = header + "\n" + &toml::to_string(&doc).context("cannot write identified.toml")?;
    load::scenario_text(&text, std::path::Path::new("identified.toml"))
        .context("internal: the identified scenario does not parse")?;
    Ok(text)
}

/// fit.svg/png: per channel, measured and fitted, with the residual below.
fn fit_figure(log: &Log, id: &Identification) -> Figure {
    let t = log.t_s().to_vec();
    let mut fig = Figure::new(format!(
        "Identification: measured and fitted ({} hold)",
        id.hold.name()
    ))
    .with_columns(1);
    let mut weights = Vec::new();
    for (c, (ch, measured)) in id.channels.iter().zip(log.channels()) {
        let unit = if *ch == Channel::Accel {
            "deg/s²"
        } else {
            "deg"
        };
        let deg = |v: &[f64]| v.iter().map(|x| x * DEG_PER_RAD).collect::<Vec<_>>();
        let name = ch.column_name();
        fig = fig
            .with_panel(
                LinePlot::new(name, "time [s]", format!("{name} [{unit}]"))
                    .with_series(
                        Series::new("measured", t.clone(), deg(measured)).with_color(PALETTE[1]),
                    )
                    .with_series(
                        Series::new("fitted", t.clone(), deg(&c.fitted))
                            .dashed()
                            .with_color(PALETTE[0]),
                    ),
            )
            .with_panel(
                LinePlot::new(
                    format!(
                        "{name}: residual (RMS {:.3e} {unit})",
                        c.rms_residual * DEG_PER_RAD
                    ),
                    "time [s]",
                    format!("measured − fitted [{unit}]"),
                )
                .with_series(
                    Series::new(
                        "residual",
                        t.clone(),
                        measured
                            .iter()
                            .zip(&c.fitted)
                            .map(|(m, f)| (m - f) * DEG_PER_RAD)
                            .collect(),
                    )
                    .with_color(PALETTE[3]),
                )
                .with_h_line(RefLine::new(0.0)),
            );
        weights.extend([2.0, 1.0]);
    }
    let h = 300 * weights.len() as u32 / 2 * 2;
    fig.with_row_weights(weights).with_size(1200, h.max(600))
}
