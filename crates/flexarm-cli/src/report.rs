//! `flexarm report SCENARIO --out DIR`, and `reproduce`'s `report.html`: one self-contained
//! HTML page a person can open, print or send.
//!
//! A scenario's page has the scenario as a table (every key the file sets, with its unit, and
//! the defaults that shape the run), the derived parameters ([`flexarm::json::params`]), the
//! metrics, the analysis (arm-tip feedback: margins, robustness, closed-loop poles, Nyquist
//! count and verdict; `[hardware]`: the sampled loop beside the continuous design; the
//! servo-position loop: its poles) and every figure the CLI draws for it (the response; Bode,
//! Nyquist and root locus with `[feedback]`), inline as SVG. Nothing is computed here that the
//! other subcommands do not compute the same way: the library's run layer runs the scenario,
//! the figures come from the same functions as `simulate`, `bode`, `nyquist` and `rootlocus`,
//! and [`html`] only lays out text. A metric or claim cell carries its exact value in
//! `data-key`/`data-value` attributes, equal to the JSON files' numbers.

mod html;

use crate::io::Outputs;
use crate::load;
use anyhow::Context;
use flexarm::digital::SampledAnalysis;
use flexarm::freq::stability::Pole;
use flexarm::freq::Analysis;
use flexarm::metrics::Metrics;
use flexarm::reproduce::{Agreement, FigureData, Reproduction};
use flexarm::scenario::Scenario;
use flexarm::DEG_PER_RAD;
use html::{Block, Cell, Page, Section, Table};
use std::f64::consts::PI;
use std::path::PathBuf;

/// Arguments of `flexarm report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output directory (created if needed); `DIR/report.html` is written only when
    /// everything succeeded.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `flexarm report`.
///
/// # Errors
/// An unreadable or invalid scenario, a failed simulation, analysis, plot or write. An
/// unstable loop is not an error: the page says so and shows the analysis.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let file = args.scenario.display().to_string();
    let text = load::toml_text(&args.scenario, "scenario file")?;
    let s = load::scenario_text(&text, &args.scenario)?;
    let page = scenario_page(&s, &text, &file)?;
    let mut out = Outputs::new();
    out.add("report.html", page);
    out.commit(&args.out)?;
    crate::outln!("{}", s.name());
    crate::outln!("wrote {}", args.out.join("report.html").display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Numbers as shown

/// A number for reading: six significant digits, plain decimals for ordinary magnitudes,
/// trailing zeros dropped; the exact value is in the cell's `data-value` where it matters.
fn num(x: f64) -> String {
    num_digits(x, 6)
}

/// A metric for reading: four significant digits (a response metric is not known better
/// than that; the exact value is in the cell's `data-value`).
fn metric_num(x: f64) -> String {
    num_digits(x, 4)
}

/// `x` with `sig` significant digits (module's rules: `num`).
fn num_digits(x: f64, sig: i32) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "—".into()
        } else if x > 0.0 {
            "+∞".into()
        } else {
            "−∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-4..1e7).contains(&a) {
        let p = (sig - 1).max(0) as usize;
        return format!("{x:.p$e}");
    }
    let digits = (sig - 1 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// The exact value of a number (shortest round trip, with an exponent where that is shorter:
/// `{v}` printed 1e300 as a 301-digit integer), as JSON writes it; `null` for none.
fn exact(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite())
        .map_or("null".into(), |v| flexarm::error::Number(v).to_string())
}

fn opt_num(x: Option<f64>, none: &str) -> String {
    x.map_or(none.to_string(), num)
}

fn hz(omega_rad_s: f64) -> f64 {
    omega_rad_s / (2.0 * PI)
}

/// A complex number `[re, im]` as `a ± bj`.
fn complex(p: [f64; 2]) -> String {
    if p[1] == 0.0 {
        num(p[0])
    } else {
        format!(
            "{} {} {}j",
            num(p[0]),
            if p[1] < 0.0 { '−' } else { '+' },
            num(p[1].abs())
        )
    }
}

/// The unit a key's suffix names (docs/scenario.md, "Units are in the key names").
fn unit_of(key: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 28] = [
        ("_deg_per_deg_s", "deg per deg/s"),
        ("_rad_per_v_s", "rad/s per V"),
        ("_v_s_per_rad", "V per rad/s"),
        ("_v_per_rad", "V/rad"),
        ("_n_s_per_m", "N·s/m"),
        ("_n_per_m", "N/m"),
        ("_kg_per_m3", "kg/m³"),
        ("_kg_per_m", "kg/m"),
        ("_kg_m2", "kg·m²"),
        ("_deg_s2", "deg/s²"),
        ("_deg_s", "deg/s"),
        ("_rad_s2", "rad/s²"),
        ("_rad_s", "rad/s"),
        ("_per_s", "1/s"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_m4", "m⁴"),
        ("_m", "m"),
        ("_pa", "Pa"),
        ("_s2", "s²"),
        ("_ms", "ms"),
        ("_s", "s"),
        ("_deg", "deg"),
        ("_rad", "rad"),
        ("_db", "dB"),
        ("_ticks", "ticks"),
        ("_bits", "bits"),
        ("_percent", "%"),
    ];
    match key {
        "amplifier_gain" => return "V/V",
        "transmission_ratio" => return "rad/rad",
        "mode_participation" => return "√kg·m",
        _ => {}
    }
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map_or("–", |(_, u)| u)
}

// ---------------------------------------------------------------------------------------------
// The scenario

/// The order of sections on the page (the order of docs/scenario.md); others after, by name.
fn section_rank(section: &str) -> usize {
    const ORDER: [&str; 12] = [
        "",
        "servo",
        "arm",
        "arm.beam",
        "design_model",
        "command",
        "feedforward",
        "shaper",
        "feedback",
        "hardware",
        "simulation",
        "metrics",
    ];
    let head = section.split('.').next().unwrap_or("");
    ORDER
        .iter()
        .position(|o| *o == section)
        .or_else(|| ORDER.iter().position(|o| *o == head))
        .unwrap_or(ORDER.len())
}

/// Every key the file sets: `(section, key, value as written)`, arrays of tables numbered.
fn file_keys(text: &str) -> Vec<(String, String, String)> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String, String)>) {
        for (k, v) in t {
            let here = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => walk(&here, sub, out),
                toml::Value::Array(a) if a.iter().all(toml::Value::is_table) && !a.is_empty() => {
                    for (i, item) in a.iter().enumerate() {
                        if let toml::Value::Table(sub) = item {
                            walk(&format!("{here}[{}]", i + 1), sub, out);
                        }
                    }
                }
                toml::Value::String(s) => out.push((prefix.into(), k.clone(), s.clone())),
                other => out.push((prefix.into(), k.clone(), other.to_string())),
            }
        }
    }
    let mut out = Vec::new();
    if let Ok(t) = text.parse::<toml::Table>() {
        walk("", &t, &mut out);
    }
    out.sort_by_key(|(sec, _, _)| section_rank(sec.split('[').next().unwrap_or("")));
    out
}

/// The values that shape the run which the file leaves to their defaults (the paper's).
fn defaults(s: &Scenario, set: &dyn Fn(&str, &str) -> bool) -> Vec<(String, String, String)> {
    let mut d: Vec<(String, String, String)> = Vec::new();
    let mut add = |sec: &str, key: &str, v: String| {
        if !set(sec, key) {
            d.push((sec.into(), key.into(), v));
        }
    };
    let p = s.plant();
    if !set("servo", "motor_time_constant_s") {
        add("servo", "time_constant_s", num(p.servo.time_constant_s()));
        add("servo", "gain_per_s", num(p.servo.gain_per_s()));
    }
    let beam = s.beam().is_some();
    if !beam {
        add("arm", "mass_kg", num(p.arm.mass_kg()));
        if !set("arm", "natural_frequency_hz") {
            add("arm", "stiffness_n_per_m", num(p.arm.stiffness_n_per_m()));
        }
    }
    add("arm", "damping_ratio", num(p.arm.damping_ratio()));
    let c = s.command();
    // A command table (`profile` and `file` set) leaves no command key to a default; its
    // distance and duration are the table's, not keys.
    if s.table().is_none() {
        add("command", "profile", c.kind().name().into());
        add(
            "command",
            "distance_deg",
            num(c.distance_rad() * DEG_PER_RAD),
        );
        if c.duration_s() > 0.0 {
            add("command", "duration_s", num(c.duration_s()));
        }
    }
    add("feedforward", "correction", s.correction().name().into());
    if let Some(f) = s.feedback() {
        use flexarm::feedback::FeedbackScheme as F;
        match f {
            F::DoubleLead { lead_s } => add("feedback", "lead_s", num(*lead_s)),
            F::PdForward { pd_s, pd2_s2 } => {
                add("feedback", "pd_s", num(*pd_s));
                add("feedback", "pd2_s2", num(*pd2_s2));
            }
            _ => {}
        }
    }
    if let Some(h) = s.hardware() {
        add("hardware", "sample_rate_hz", num(h.sample_rate_hz));
        add(
            "hardware",
            "computation_delay_ticks",
            u8::from(h.computation_delay).to_string(),
        );
        add(
            "hardware",
            "adc_bits",
            h.adc_bits.map_or("ideal".into(), |b| b.to_string()),
        );
        add(
            "hardware",
            "dac_bits",
            h.dac_bits.map_or("ideal".into(), |b| b.to_string()),
        );
    }
    let sim = s.simulation();
    add("simulation", "duration_s", num(sim.duration_s));
    add("simulation", "step_s", num(sim.step_s));
    add(
        "metrics",
        "settling_band_deg",
        num(s.metrics().settling_band_rad * DEG_PER_RAD),
    );
    d
}

fn scenario_section(s: &Scenario, text: &str, file: &str) -> Section {
    let mut sec = Section::new("Scenario");
    sec.text(format!(
        "From `{file}`. Every key the file sets, then (marked “default”) the values it leaves \
         to the paper's defaults that shape this run. Angles in degrees, as in the file; \
         everything inside flexarm is SI and radians."
    ));
    let keys = file_keys(text);
    let set = |sec: &str, key: &str| keys.iter().any(|(s, k, _)| s == sec && k == key);
    let mut t = Table::new("scenario", &["section", "key", "value", "unit", "from"]);
    let mut all: Vec<(String, String, String, &str)> = keys
        .iter()
        .map(|(s, k, v)| (s.clone(), k.clone(), v.clone(), "file"))
        .collect();
    all.extend(
        defaults(s, &set)
            .into_iter()
            .map(|(s, k, v)| (s, k, v, "default")),
    );
    all.sort_by_key(|(sec, _, _, _)| section_rank(sec.split('[').next().unwrap_or("")));
    for (section, key, value, from) in all {
        let section = if section.is_empty() {
            "(top level)".to_string()
        } else {
            format!("[{section}]")
        };
        let unit = if key == "name" || key == "profile" || key == "scheme" {
            "–"
        } else {
            unit_of(&key)
        };
        t.row(vec![
            Cell::code(section),
            Cell::code(key),
            Cell::text(value),
            Cell::text(unit),
            Cell::text(from).with_class(if from == "file" { "good" } else { "muted" }),
        ]);
    }
    sec.push(Block::Table(t));
    sec
}

// ---------------------------------------------------------------------------------------------
// Derived parameters

fn param_label(key: &str) -> &str {
    match key {
        "time_constant_s" => "drive time constant τ_d",
        "gain_per_s" => "overall gain G",
        "omega_d_rad_s" => "servo natural frequency ω_d",
        "omega_d_hz" => "servo natural frequency ω_d/2π",
        "zeta_d" => "servo damping ratio ζ_d",
        "servo_poles_rad_s" => "position-loop poles",
        "velocity_lag_deg_per_deg_s" => "velocity lag per unit speed 1/G",
        "mass_kg" => "arm mass m",
        "stiffness_n_per_m" => "arm stiffness k",
        "zeta_a" => "arm damping ratio ζ_a",
        "damping_n_s_per_m" => "dashpot c = 2ζ_a√(km)",
        "omega_a_rad_s" => "arm natural frequency ω_a",
        "omega_a_hz" => "arm natural frequency ω_a/2π",
        "inertia_over_stiffness_s2" => "m/k = 1/ω_a²",
        "lead_corner_rad_s" => "lead corner ω_a/(2ζ_a)",
        "length_m" => "beam length L",
        "width_m" => "beam width b",
        "thickness_m" => "beam thickness h",
        "youngs_modulus_pa" => "Young's modulus E",
        "density_kg_per_m3" => "density ρ",
        "payload_kg" => "tip payload M",
        "second_moment_m4" => "second moment of area I = bh³/12",
        "mass_per_length_kg_per_m" => "mass per length ρA",
        "beam_stiffness_n_per_m" => "tip stiffness 3EI/L³",
        "bare_omega_1_rad_s" => "bare-beam first mode ω_1",
        "bare_omega_1_hz" => "bare-beam first mode ω_1/2π",
        "reflected_mass_kg" => "reflected mass k/ω_1²",
        "mode_frequencies_hz" => "mode frequencies",
        "mode_damping_ratios" => "mode damping ratios",
        "mode_participation" => "mode participation Γ_i",
        "mode_static_tip_share" => "share of the static tip deflection",
        other => other,
    }
}

/// A JSON value for reading: numbers by [`num`], `[re, im]` pairs as complex numbers.
fn json_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "—".into(),
        serde_json::Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        serde_json::Value::Array(a) => {
            let pair = a.len() == 2 && a.iter().all(serde_json::Value::is_number);
            if pair && a.iter().all(|x| x.as_f64().is_some()) {
                // Only the pole lists hold pairs.
                let p = [a[0].as_f64().unwrap_or(0.0), a[1].as_f64().unwrap_or(0.0)];
                return complex(p);
            }
            a.iter().map(json_text).collect::<Vec<_>>().join(", ")
        }
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The order of [`flexarm::json::ApparatusParams`], [`flexarm::json::BeamParams`] and the
/// mode lists (a JSON map is ordered by key); unknown keys after them.
const PARAM_ORDER: [&str; 31] = [
    "time_constant_s",
    "gain_per_s",
    "omega_d_rad_s",
    "omega_d_hz",
    "zeta_d",
    "servo_poles_rad_s",
    "velocity_lag_deg_per_deg_s",
    "mass_kg",
    "stiffness_n_per_m",
    "zeta_a",
    "damping_n_s_per_m",
    "omega_a_rad_s",
    "omega_a_hz",
    "inertia_over_stiffness_s2",
    "lead_corner_rad_s",
    "length_m",
    "width_m",
    "thickness_m",
    "youngs_modulus_pa",
    "density_kg_per_m3",
    "payload_kg",
    "second_moment_m4",
    "mass_per_length_kg_per_m",
    "beam_stiffness_n_per_m",
    "bare_omega_1_rad_s",
    "bare_omega_1_hz",
    "reflected_mass_kg",
    "mode_frequencies_hz",
    "mode_damping_ratios",
    "mode_participation",
    "mode_static_tip_share",
];

/// The order of [`Metrics`]' fields.
const METRIC_ORDER: [&str; 10] = [
    "velocity_lag_deg",
    "overshoot_deg",
    "settling_time_s",
    "reach_time_s",
    "residual_vibration_deg",
    "residual_window_start_s",
    "residual_amplitude_deg",
    "peak_command_deg",
    "max_tracking_error_deg",
    "peak_servo_velocity_deg_s",
];

/// A JSON object's entries in the order of `order` (then the rest, by key).
fn ordered<'a>(
    v: &'a serde_json::Map<String, serde_json::Value>,
    order: &[&str],
) -> Vec<(&'a String, &'a serde_json::Value)> {
    let mut e: Vec<_> = v.iter().collect();
    e.sort_by_key(|(k, _)| order.iter().position(|o| o == k).unwrap_or(order.len()));
    e
}

fn params_table(id: &str, prefix: &str, v: &serde_json::Map<String, serde_json::Value>) -> Table {
    let mut t = Table::new(id, &["quantity", "key", "value", "unit"]);
    for (k, x) in ordered(v, &PARAM_ORDER) {
        if x.is_object() || k == "scenario" {
            continue;
        }
        let value = if k == "servo_poles_rad_s" {
            x.as_array()
                .map(|a| a.iter().map(json_text).collect::<Vec<_>>().join(", "))
                .unwrap_or_default()
        } else {
            json_text(x)
        };
        let mut cell = Cell::num(value);
        if let Some(f) = x.as_f64() {
            cell = cell.with_data(format!("{prefix}{k}"), exact(Some(f)));
        }
        t.row(vec![
            Cell::text(param_label(k)),
            Cell::code(k.clone()),
            cell,
            Cell::text(unit_of(k)),
        ]);
    }
    t
}

fn params_section(s: &Scenario) -> anyhow::Result<Section> {
    let mut sec = Section::new("Derived parameters");
    sec.text(
        "What the apparatus implies (`flexarm params --json` gives the same keys): the servo's \
         Eqs. 1–4, the arm's Eqs. 9–10 and, for an arm given by its beam, Eqs. 6–8.",
    );
    let v = serde_json::to_value(flexarm::json::params(s)).context("internal: params to JSON")?;
    let Some(o) = v.as_object() else {
        anyhow::bail!("internal: params is not a JSON object");
    };
    sec.push(Block::Table(params_table("params", "", o)));
    for (key, heading) in [
        ("beam", "The beam the arm is derived from"),
        (
            "design_model",
            "The design model (the corrections are designed from it)",
        ),
    ] {
        if let Some(sub) = o.get(key).and_then(|x| x.as_object()) {
            sec.push(Block::Heading(heading.into()));
            sec.push(Block::Table(params_table(
                &format!("params-{key}"),
                &format!("{key}."),
                sub,
            )));
        }
    }
    Ok(sec)
}

// ---------------------------------------------------------------------------------------------
// Metrics

fn metric_label(key: &str) -> &str {
    match key {
        "velocity_lag_deg" => "velocity lag (command − servo in the cruise)",
        "overshoot_deg" => "arm overshoot beyond the target",
        "settling_time_s" => "settling time (arm stays in the band)",
        "residual_vibration_deg" => "residual vibration (half peak-to-peak, last second)",
        "peak_command_deg" => "peak (corrected) command",
        "max_tracking_error_deg" => "largest |arm − command|",
        "peak_servo_velocity_deg_s" => "peak servo (hub) speed",
        "reach_time_s" => "first time within the band",
        "residual_window_start_s" => "start of the residual-vibration window",
        "residual_amplitude_deg" => "exact residual amplitude at the end of the move",
        other => other,
    }
}

/// The metrics table; `prefix` keeps the `data-key`s of several tables on one page apart.
fn metrics_table(id: &str, prefix: &str, m: &Metrics) -> anyhow::Result<Table> {
    let v = serde_json::to_value(m).context("internal: metrics to JSON")?;
    let mut t = Table::new(id, &["metric", "key", "value", "unit"]);
    if let Some(o) = v.as_object() {
        for (k, x) in ordered(o, &METRIC_ORDER) {
            let shown = match x.as_f64() {
                Some(f) => metric_num(f),
                None if k == "peak_servo_velocity_deg_s" => {
                    "not available (the sampled-data run)".into()
                }
                None if k.ends_with("_s") => "never (within the run)".into(),
                None => "not measured (no sample there)".into(),
            };
            t.row(vec![
                Cell::text(metric_label(k)),
                Cell::code(k.clone()),
                Cell::num(shown).with_data(format!("{prefix}{k}"), exact(x.as_f64())),
                Cell::text(unit_of(k)),
            ]);
        }
    }
    Ok(t)
}

// ---------------------------------------------------------------------------------------------
// The analysis

fn poles_table(id: &str, poles: &[Pole], label: &dyn Fn(&Pole) -> Option<String>) -> Table {
    let mut head = vec![
        "pole",
        "Re [1/s]",
        "Im [rad/s]",
        "ω_n [rad/s]",
        "ω_n/2π [Hz]",
        "ζ",
    ];
    let labelled = poles.iter().any(|p| label(p).is_some());
    if labelled {
        head.push("factor");
    }
    let mut t = Table::new(id, &head);
    for (i, p) in poles.iter().enumerate() {
        let mut row = vec![
            Cell::num((i + 1).to_string()),
            Cell::num(num(p.re)).with_class(if p.re < 0.0 { "num" } else { "bad" }),
            Cell::num(num(p.im)),
            Cell::num(num(p.natural_frequency_rad_s)),
            Cell::num(num(hz(p.natural_frequency_rad_s))),
            Cell::num(num(p.damping_ratio)),
        ];
        if labelled {
            row.push(Cell::text(label(p).unwrap_or_default()));
        }
        t.row(row);
    }
    t
}

fn row(label: &str, value: String, unit: &str) -> Vec<Cell> {
    vec![Cell::text(label), Cell::num(value), Cell::text(unit)]
}

/// The continuous design's analysis (the same numbers as `flexarm analyze`).
fn analysis_blocks(a: &Analysis, scheme: &str, ol: &flexarm::freq::OpenLoop) -> Vec<Block> {
    let m = &a.margins;
    let g = &a.gain_stability;
    let r = &a.robustness;
    let mut b = Vec::new();
    b.push(Block::Verdict {
        ok: a.stable,
        text: format!(
            "{} — closed-loop poles: {:?}; Nyquist: {:?}{}",
            if a.stable { "STABLE" } else { "NOT STABLE" },
            a.verdict,
            a.nyquist.verdict,
            if a.verdicts_agree {
                " (the two agree)"
            } else {
                " (the two DISAGREE)"
            }
        ),
    });
    b.push(Block::Text(format!(
        "Arm-tip feedback, scheme `{scheme}`, loop gain G = {} 1/s. Open loop L(s) = {}.",
        num(a.gain_per_s),
        ol.factors
            .iter()
            .map(|f| f.label.as_str())
            .collect::<Vec<_>>()
            .join(" · ")
    )));
    b.push(Block::Heading("Margins".into()));
    let mut t = Table::new("margins", &["quantity", "value", "unit"]);
    if m.gain_crossovers.is_empty() {
        t.row(row("gain crossover |L| = 1", "none".into(), ""));
    }
    for (i, c) in m.gain_crossovers.iter().enumerate() {
        let n = i + 1;
        t.row(row(
            &format!("gain crossover {n} (|L| = 1)"),
            format!("{} ({} Hz)", num(c.omega_rad_s), num(hz(c.omega_rad_s))),
            "rad/s",
        ));
        t.row(vec![
            Cell::text(format!("phase margin at crossover {n}")),
            Cell::num(num(c.phase_margin_deg))
                .with_class(if c.phase_margin_deg > 0.0 {
                    "num"
                } else {
                    "bad"
                })
                .with_data(
                    format!("phase_margins_deg.{i}"),
                    exact(Some(c.phase_margin_deg)),
                ),
            Cell::text("deg"),
        ]);
        if let Some(d) = r.delay_margins_s.get(i) {
            t.row(row(
                &format!("delay margin at crossover {n}"),
                num(d * 1e3),
                "ms",
            ));
        }
    }
    if m.phase_crossovers.is_empty() {
        t.row(row("phase crossover ∠L = −180°", "none".into(), ""));
    }
    for (i, c) in m.phase_crossovers.iter().enumerate() {
        let n = i + 1;
        t.row(row(
            &format!("phase crossover {n} (∠L = −180°)"),
            format!("{} ({} Hz)", num(c.omega_rad_s), num(hz(c.omega_rad_s))),
            "rad/s",
        ));
        t.row(vec![
            Cell::text(format!("gain margin at crossover {n}")),
            Cell::num(format!(
                "{} ({} dB)",
                num(c.gain_margin),
                num(c.gain_margin_db)
            ))
            .with_data(format!("gain_margins.{i}"), exact(Some(c.gain_margin))),
            Cell::text("×"),
        ]);
    }
    for w in &m.axis_zeros_rad_s {
        t.row(row(
            "zero of L on the imaginary axis (phase jumps +180°, not a crossover)",
            format!("±{}j", num(*w)),
            "rad/s",
        ));
    }
    t.row(row(
        &format!(
            "least phase{}",
            if m.min_phase_is_stationary {
                ""
            } else {
                " (end of the analysed range)"
            }
        ),
        format!(
            "{} at {} rad/s",
            num(m.min_phase_deg),
            num(m.min_phase_rad_s)
        ),
        "deg",
    ));
    t.row(vec![
        Cell::text("critical gain G_L (from D(s) + K N(s))"),
        Cell::num(opt_num(
            g.critical_gain_per_s,
            "none: stable for every larger gain",
        ))
        .with_data("critical_gain_per_s", exact(g.critical_gain_per_s)),
        Cell::text("1/s"),
    ]);
    if let Some(w) = g.critical_omega_rad_s {
        t.row(row(
            "where a pole crosses the imaginary axis at G_L",
            format!("±{}j ({} Hz)", num(w), num(hz(w))),
            "rad/s",
        ));
    }
    let intervals = if g.stable_intervals.is_empty() {
        "no positive gain is stable".to_string()
    } else {
        g.stable_intervals
            .iter()
            .map(|iv| match iv.hi_per_s {
                Some(h) => format!("{} < K < {}", num(iv.lo_per_s), num(h)),
                None => format!("K > {}", num(iv.lo_per_s)),
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    t.row(row("stable gains", intervals, "1/s"));
    b.push(Block::Table(t));

    b.push(Block::Heading("Robustness".into()));
    let mut t = Table::new("robustness", &["quantity", "value", "unit"]);
    let at = |w: f64| {
        if w.is_finite() {
            format!(" at {} rad/s", num(w))
        } else {
            " as ω → ∞".into()
        }
    };
    t.row(vec![
        Cell::text("smallest delay margin"),
        Cell::num(
            r.min_delay_margin_s
                .map_or("+∞ (no gain crossover)".into(), |d| num(d * 1e3)),
        )
        .with_data(
            "min_delay_margin_ms",
            exact(r.min_delay_margin_s.map(|d| d * 1e3)),
        ),
        Cell::text("ms"),
    ]);
    let ms = &r.sensitivity_peak;
    t.row(vec![
        Cell::text("sensitivity peak Ms = max |1/(1 + L)|"),
        Cell::num(format!(
            "{} ({} dB){}",
            num(ms.value),
            num(20.0 * ms.value.log10()),
            at(ms.omega_rad_s)
        ))
        .with_data("sensitivity_peak", exact(Some(ms.value))),
        Cell::text("×"),
    ]);
    let mt = &r.complementary_sensitivity_peak;
    t.row(row(
        "complementary sensitivity peak Mt = max |L/(1 + L)|",
        format!(
            "{} ({} dB){}",
            num(mt.value),
            num(r.resonant_peak_db),
            at(mt.omega_rad_s)
        ),
        "×",
    ));
    t.row(row(
        "disk gain margin (from Ms)",
        format!(
            "[{}, {}]",
            num(r.disk_gain_margin.lo),
            r.disk_gain_margin.hi.map_or("∞".into(), num)
        ),
        "×",
    ));
    t.row(row(
        "disk phase margin (from Ms)",
        format!("±{}", num(r.disk_phase_margin_rad.to_degrees())),
        "deg",
    ));
    t.row(row(
        &format!(
            "closed-loop bandwidth (−3 dB from |T(0)| = {})",
            num(r.closed_loop_dc_gain)
        ),
        r.bandwidth_rad_s
            .map_or("none".into(), |w| format!("{} ({} Hz)", num(w), num(hz(w)))),
        "rad/s",
    ));
    b.push(Block::Table(t));

    b.push(Block::Heading("Closed-loop poles (roots of D + N)".into()));
    b.push(Block::Table(poles_table(
        "closed-loop-poles",
        &a.closed_loop_poles,
        &|_| None,
    )));
    let ny = &a.nyquist;
    b.push(Block::Text(format!(
        "Nyquist: P = {} open-loop right-half-plane poles, N = {} clockwise encirclements of −1, \
         Z = N + P = {} (the contour indented around {} pole(s) and {} zero(s) on the imaginary axis).",
        ny.open_loop_rhp_poles,
        ny.encirclements_cw.map_or("undefined".into(), |n| n.to_string()),
        ny.closed_loop_rhp_poles.map_or("undefined".into(), |z| z.to_string()),
        ny.indented_poles.len(),
        ny.indented_zeros.len()
    )));
    b
}

fn sampled_blocks(d: &SampledAnalysis) -> Vec<Block> {
    let mut b = vec![Block::Verdict {
        ok: d.stable,
        text: format!(
            "Sampled loop {} — spectral radius ρ = {} ({} 1)",
            if d.stable { "STABLE" } else { "NOT STABLE" },
            num(d.spectral_radius),
            if d.stable { "<" } else { "≥" }
        ),
    }];
    let mut t = Table::new("sampled", &["quantity", "value", "unit"]);
    t.row(row("sample rate", num(d.sample_rate_hz), "Hz"));
    t.row(row(
        "computation delay",
        if d.computation_delay {
            "one tick"
        } else {
            "none"
        }
        .into(),
        "",
    ));
    t.row(vec![
        Cell::text("spectral radius ρ of the closed loop"),
        Cell::num(num(d.spectral_radius))
            .with_data("sampled.spectral_radius", exact(Some(d.spectral_radius))),
        Cell::text("–"),
    ]);
    t.row(row(
        "equivalent decay rate ln ρ / T",
        num(d.decay_rate_per_s),
        "1/s",
    ));
    t.row(row(
        "lowest stable sample rate",
        opt_num(d.lowest_stable_sample_rate_hz, "none up to the scan's top"),
        "Hz",
    ));
    t.row(row(
        "critical gain at this rate",
        opt_num(d.critical_gain_per_s, "none: stable over the scan"),
        "1/s",
    ));
    let m = &d.margins;
    for (i, (w, pm)) in m
        .gain_crossovers_rad_s
        .iter()
        .zip(&m.phase_margins_deg)
        .enumerate()
    {
        t.row(row(
            &format!("gain crossover {} |L(e^jωT)| = 1", i + 1),
            format!("{} ({} Hz)", num(*w), num(hz(*w))),
            "rad/s",
        ));
        t.row(vec![
            Cell::text(format!("phase margin at crossover {}", i + 1)),
            Cell::num(num(*pm))
                .with_class(if *pm > 0.0 { "num" } else { "bad" })
                .with_data(format!("sampled.phase_margins_deg.{i}"), exact(Some(*pm))),
            Cell::text("deg"),
        ]);
        if let Some(k) = d.delay_margins_ticks.get(i) {
            t.row(row(
                &format!("delay margin at crossover {}", i + 1),
                num(*k),
                "ticks",
            ));
        }
    }
    for (i, (w, gm)) in m
        .phase_crossovers_rad_s
        .iter()
        .zip(&m.gain_margins)
        .enumerate()
    {
        t.row(row(
            &format!("phase crossover {} ∠L(e^jωT) = −180°", i + 1),
            format!("{} ({} Hz)", num(*w), num(hz(*w))),
            "rad/s",
        ));
        t.row(row(
            &format!("gain margin at crossover {}", i + 1),
            format!("{} ({} dB)", num(*gm), num(20.0 * gm.log10())),
            "×",
        ));
    }
    b.push(Block::Table(t));
    b
}

// ---------------------------------------------------------------------------------------------
// A scenario's page

/// The figure block of a plot, or its error.
fn figure(
    id: &str,
    svg: Result<String, flexarm_plot::PlotError>,
    caption: String,
) -> anyhow::Result<Block> {
    Ok(Block::Figure {
        id: id.into(),
        svg: svg.with_context(|| format!("cannot draw the figure `{id}`"))?,
        caption,
    })
}

/// The whole page of a scenario whose file text is `text` (read from `file`).
///
/// # Errors
/// A failed simulation (other than an unstable loop, which is reported on the page), analysis
/// or plot.
pub fn scenario_page(s: &Scenario, text: &str, file: &str) -> anyhow::Result<String> {
    let kind = match (s.feedback(), s.hardware()) {
        (Some(f), None) => format!("arm-tip feedback (`{}`), continuous", f.name()),
        (Some(f), Some(h)) => format!(
            "arm-tip feedback (`{}`) on a digital controller at {} Hz ([hardware])",
            f.name(),
            num(h.sample_rate_hz)
        ),
        (None, Some(h)) => format!(
            "servo-position loop with feedforward `{}` on a digital controller at {} Hz ([hardware])",
            s.correction().name(),
            num(h.sample_rate_hz)
        ),
        (None, None) => format!(
            "servo-position loop with feedforward correction `{}`{}",
            s.correction().name(),
            if s.shapers().is_empty() { "" } else { " and input shaping" }
        ),
    };
    let mut page = Page::new(s.name());
    page.subtitle(format!("flexarm report of `{file}`: {kind}."));

    // Stability first: an unstable loop is analysed and drawn, never simulated.
    let stability = flexarm::run::stability(s).context("the stability analysis failed")?;
    let analysis = match s.feedback() {
        Some(_) => Some(crate::analyze::analysis(s)?),
        None => None,
    };
    // The discrete margins are not computed through the beam's modes.
    let sampled = match (s.feedback(), s.hardware()) {
        (Some(_), Some(_)) if s.modal_beam().is_none() => {
            flexarm::run::analyze_sampled(s).context("the sampled-loop analysis failed")?
        }
        _ => None,
    };
    let sim = if stability.stable {
        Some(flexarm::run::simulate(s).context("simulation failed")?)
    } else {
        None
    };
    let metrics = match &sim {
        Some(x) => {
            Some(flexarm::run::metrics(x.response(), s).context("computing the metrics failed")?)
        }
        None => None,
    };

    let mut summary = Section::new("Summary");
    summary.push(Block::Verdict {
        ok: stability.stable,
        text: format!(
            "{}{}",
            if stability.stable {
                "STABLE"
            } else {
                "NOT STABLE"
            },
            match (s.feedback(), s.hardware()) {
                (_, Some(_)) => " — the sampled loop the board runs (spectral radius < 1)",
                (Some(_), None) => " — the continuous closed loop's poles",
                (None, None) => " — the servo loop of Eq. 11 (stable for every valid apparatus)",
            }
        ),
    });
    match &metrics {
        Some(m) => {
            summary.text(format!(
            "Arm overshoot {} deg, settling time {}, residual vibration {} deg, velocity lag {}.",
            num(m.overshoot_deg),
            m.settling_time_s.map_or("never within the run".into(), |t| format!("{} s", num(t))),
            num(m.residual_vibration_deg),
            m.velocity_lag_deg.map_or("not measured".into(), |l| format!("{} deg", num(l)))
        ))
        }
        None => summary.text(format!(
            "Not simulated: the loop is unstable (critical gain {}). The analysis and the \
             frequency-domain figures below show why.",
            stability
                .critical_gain_per_s
                .map_or("none found".into(), |g| format!("{} 1/s", num(g)))
        )),
    }
    if let Some((t, f)) = sim
        .as_ref()
        .and_then(|x| x.sampled())
        .and_then(|x| x.first_fault())
    {
        summary.push(Block::Verdict {
            ok: false,
            text: format!(
                "Controller fault at t = {} s: {f:?} (controlled stop)",
                num(t)
            ),
        });
    }
    page.push(summary);
    page.push(scenario_section(s, text, file));
    page.push(params_section(s)?);

    let mut msec = Section::new("Metrics");
    match &metrics {
        Some(m) => {
            msec.text(format!(
                "The metrics of the {}: `flexarm simulate` writes the same numbers to metrics.json, \
                 docs/metrics.md defines them. Settling band ±{} deg around the target {} deg.",
                if s.hardware().is_some() {
                    "sampled-data simulation of the digital controller (the plant exact between ticks)"
                } else {
                    "exact simulation (matrix exponential, command linear between samples)"
                },
                num(s.metrics().settling_band_rad * DEG_PER_RAD),
                num(s.command().distance_rad() * DEG_PER_RAD)
            ));
            msec.push(Block::Table(metrics_table("metrics", "", m)?));
        }
        None => msec.text("None: an unstable loop is not simulated."),
    }
    page.push(msec);

    let mut asec = Section::new("Analysis");
    match (&analysis, s.hardware()) {
        (Some((lp, a)), hw) => {
            if hw.is_some() {
                asec.push(Block::Heading(
                    "Sampled loop (the digital controller the board runs; linear, ideal converters)".into(),
                ));
                match &sampled {
                    Some(d) => {
                        for b in sampled_blocks(d) {
                            asec.push(b);
                        }
                    }
                    None => asec.text("No sampled-loop analysis."),
                }
                asec.push(Block::Heading(
                    "Continuous design (the limit of the digital controller as T → 0)".into(),
                ));
            }
            for b in analysis_blocks(a, &lp.scheme, &lp.open_loop) {
                asec.push(b);
            }
        }
        (None, Some(h)) => {
            asec.text(format!(
                "The servo-position loop on the digital controller at {} Hz: the sampled loop's \
                 poles, as continuous equivalents ln z / T. Margins, Bode and Nyquist diagrams \
                 are for arm-tip feedback loops (a [feedback] section).",
                num(h.sample_rate_hz)
            ));
            let poles: Vec<Pole> = stability
                .closed_loop_poles
                .iter()
                .map(|p| Pole::new(flexarm::lti::Complex::new(p[0], p[1])))
                .collect();
            asec.push(Block::Table(poles_table("sampled-poles", &poles, &|_| {
                None
            })));
        }
        (None, None) => {
            let params = flexarm::json::params(s);
            let servo: Vec<[f64; 2]> = params.plant.servo_poles_rad_s.to_vec();
            asec.text(
                "The servo-position loop of Eq. 11: its characteristic polynomial is \
                 (τ_d s² + s + G)(m s² + c s + k), so its poles are the servo's position-loop \
                 poles and the arm's, and it is stable for every valid apparatus. Margins, Bode, \
                 Nyquist and root-locus diagrams are for arm-tip feedback loops (a [feedback] \
                 section); `flexarm shaper` gives the correction's and shaper's robustness \
                 against the arm's frequency and damping, `flexarm sweep` any metric against \
                 any key.",
            );
            let poles: Vec<Pole> = stability
                .closed_loop_poles
                .iter()
                .map(|p| Pole::new(flexarm::lti::Complex::new(p[0], p[1])))
                .collect();
            let label = |p: &Pole| -> Option<String> {
                // The servo's poles are known in closed form; the others are the arm's.
                let is_servo = servo.iter().any(|q| {
                    let d = (p.re - q[0]).hypot(p.im - q[1]);
                    d <= 1e-6 * q[0].hypot(q[1]).max(1e-12)
                });
                Some(
                    if is_servo {
                        "servo τ_d s² + s + G"
                    } else {
                        "arm m s² + c s + k"
                    }
                    .into(),
                )
            };
            asec.push(Block::Table(poles_table(
                "servo-loop-poles",
                &poles,
                &label,
            )));
            for (i, sh) in s.shapers().iter().enumerate() {
                asec.text(format!(
                    "Input shaper {}: {} impulses over {} s, designed for ω = {} rad/s ({} Hz), ζ = {}.",
                    i + 1,
                    sh.impulses.len(),
                    num(sh.impulses.duration_s()),
                    num(sh.omega_rad_s),
                    num(hz(sh.omega_rad_s)),
                    num(sh.damping_ratio)
                ));
            }
        }
    }
    page.push(asec);

    let mut fsec = Section::new("Figures");
    if let Some(x) = &sim {
        let plot = crate::simulate::response_plot(s, x.response());
        fsec.push(figure(
            "fig-response",
            plot.to_svg(),
            format!(
                "The response ({}): command, corrected command where it differs, servo and arm tip \
                 against time, with the target and the settling band — `flexarm simulate`'s response.svg.",
                if s.hardware().is_some() { "sampled-data run" } else { "exact simulation" }
            ),
        )?);
    }
    if let Some((lp, a)) = &analysis {
        let design = if s.hardware().is_some() {
            " (continuous design)"
        } else {
            ""
        };
        let r = flexarm::freq::responses(&lp.open_loop, a);
        let bode = crate::bode::bode_plot(&format!("Bode diagram{design} — {}", s.name()), a, &r);
        fsec.push(figure(
            "fig-bode",
            bode.to_svg(),
            "Bode diagram of the open loop's factors (thin) and of L (thick), crossovers marked — `flexarm bode`.".into(),
        )?);
        let (full, zoom) = crate::nyquist::nyquist_plots(
            &format!("Nyquist diagram{design} — {}", s.name()),
            a,
            &r,
        );
        fsec.push(figure(
            "fig-nyquist",
            full.to_svg(),
            "Nyquist diagram of L(jω), with −1, the unit circle and the direction of increasing ω — `flexarm nyquist`.".into(),
        )?);
        fsec.push(figure(
            "fig-nyquist-zoom",
            zoom.to_svg(),
            "The Nyquist diagram near −1 — `flexarm nyquist`'s nyquist_zoom.svg.".into(),
        )?);
        let (_, zoom, _) = crate::rootlocus::plots(
            &format!("Root locus against G{design} — {}", s.name()),
            &lp.open_loop,
        )?;
        fsec.push(figure(
            "fig-rootlocus",
            zoom.to_svg(),
            "Root locus against the loop gain G: open-loop poles × and zeros ○, the poles at the scenario's G ■, axis crossings ◆ — `flexarm rootlocus`.".into(),
        )?);
    }
    if sim.is_none() && analysis.is_none() {
        fsec.text("No figure: the loop is unstable and has no open loop through the tip to draw.");
    }
    page.push(fsec);
    Ok(page.render())
}

// ---------------------------------------------------------------------------------------------
// The reproduction's page

/// A claim's value with its unit, as claims.md and report.html show it. It lives here so that
/// `reproduce` imports `report` and not the reverse too: the CLI's modules have no import
/// cycle (crates/flexarm/tests/integration/layers.rs).
pub fn claim_value(v: Option<f64>, unit: &str) -> String {
    match v {
        None => "—".into(),
        Some(x) if x.is_nan() => "—".into(),
        Some(x) if x != 0.0 && x.abs() < 1e-3 => format!("{x:.1e} {unit}"),
        Some(x) => format!("{x:.3} {unit}"),
    }
    .trim_end()
    .to_string()
}

fn verdict_cell(a: Agreement) -> Cell {
    match a {
        Agreement::Agrees => Cell::text("agrees").with_class("good"),
        Agreement::Disagrees => Cell::text("disagrees").with_class("bad"),
        Agreement::Qualitative => Cell::text("not testable").with_class("muted"),
        _ => Cell::text("?"),
    }
}

/// `reproduce`'s report.html: the claims table with its notes, every figure (`svgs[i]` is the
/// SVG of `rep.figures[i]`, as written to `figNN.svg`) and the numbers behind each.
///
/// # Errors
/// An internal mismatch between figures and SVGs, or a metrics conversion.
pub fn reproduction_page(
    rep: &Reproduction,
    intro: &str,
    svgs: &[String],
) -> anyhow::Result<String> {
    if svgs.len() != rep.figures.len() {
        anyhow::bail!(
            "internal: {} SVGs for {} figures",
            svgs.len(),
            rep.figures.len()
        );
    }
    let mut page = Page::new("The paper's claims against the simulation");
    page.subtitle(
        "“Feedforward and Feedback Control of a Flexible Robotic Arm”, reproduced by \
         `flexarm reproduce` on the paper's own apparatus.",
    );
    page.subtitle(intro.to_string());

    let count = |a: Agreement| rep.claims.iter().filter(|c| c.agreement == a).count();
    let mut sec = Section::new("Claims");
    let tally = format!(
        "{} claims: {} agree, {} disagree (the notes say why), {} not testable.",
        rep.claims.len(),
        count(Agreement::Agrees),
        count(Agreement::Disagrees),
        count(Agreement::Qualitative)
    );
    sec.push(if count(Agreement::Disagrees) == 0 {
        Block::Verdict {
            ok: true,
            text: tally,
        }
    } else {
        Block::Notice(tally)
    });
    let mut t = Table::new(
        "claims",
        &[
            "#",
            "Figure",
            "Claim",
            "Paper",
            "Simulated",
            "Tolerance",
            "Verdict",
        ],
    );
    // Each row's number links to its note, and the note back to the row.
    for (i, c) in rep.claims.iter().enumerate() {
        t.row_with_id(
            format!("claim-{}", html::slug(&c.id)),
            vec![
                Cell::num((i + 1).to_string()).with_link(format!("#note-{}", html::slug(&c.id))),
                Cell::text(c.figure.clone()).with_class("nowrap"),
                Cell::text(c.quantity.clone()),
                Cell::text(c.paper.clone()),
                Cell::num(claim_value(c.simulated_value, &c.unit))
                    .with_data(c.id.clone(), exact(c.simulated_value)),
                Cell::num(
                    c.tolerance
                        .map_or("—".into(), |x| claim_value(Some(x), &c.unit)),
                ),
                verdict_cell(c.agreement),
            ],
        );
    }
    sec.push(Block::Table(t));
    sec.push(Block::Heading("Notes".into()));
    sec.push(Block::Notes(
        rep.claims
            .iter()
            .enumerate()
            .map(|(i, c)| {
                (
                    format!("note-{}", html::slug(&c.id)),
                    c.id.clone(),
                    c.explanation.clone(),
                    Some((
                        format!("#claim-{}", html::slug(&c.id)),
                        format!("row {}:", i + 1),
                    )),
                )
            })
            .collect(),
    ));
    page.push(sec);

    let mut figs = Section::new("Figures");
    figs.text(
        "Each figure as `reproduce` writes it (figNN.svg; the data in figNN.csv), what the \
         paper's figure showed, and the numbers behind it.",
    );
    for (fig, svg) in rep.figures.iter().zip(svgs) {
        match fig {
            FigureData::Time(f) => {
                figs.push(Block::Heading(f.title.clone()));
                figs.text(f.note.clone());
                figs.push(Block::Figure {
                    id: f.id.clone(),
                    svg: svg.clone(),
                    caption: format!("{}.svg — {}", f.id, f.title),
                });
                figs.push(Block::Table(metrics_table(
                    &format!("{}-metrics", f.id),
                    &format!("{}.", f.id),
                    &f.metrics,
                )?));
            }
            FigureData::Lines(f) => {
                figs.push(Block::Heading(f.title.clone()));
                figs.text(f.note.clone());
                figs.push(Block::Figure {
                    id: f.id.clone(),
                    svg: svg.clone(),
                    caption: format!("{}.svg — {} (data in {}.csv)", f.id, f.title, f.id),
                });
            }
            FigureData::Frequency(f) => {
                figs.push(Block::Heading(f.title.clone()));
                figs.text(f.note.clone());
                figs.push(Block::Figure {
                    id: f.id.clone(),
                    svg: svg.clone(),
                    caption: format!("{}.svg — {}", f.id, f.title),
                });
                let a = &f.analysis;
                let mut t =
                    Table::new(format!("{}-analysis", f.id), &["quantity", "value", "unit"]);
                t.row(row("loop gain G", num(a.gain_per_s), "1/s"));
                for c in &a.margins.phase_crossovers {
                    t.row(row(
                        "phase crossover ω_L (∠L = −180°)",
                        num(c.omega_rad_s),
                        "rad/s",
                    ));
                    t.row(row("|L| there", num(c.magnitude), "×"));
                }
                t.row(row(
                    "critical gain G_L",
                    opt_num(a.gain_stability.critical_gain_per_s, "none"),
                    "1/s",
                ));
                for c in &a.margins.gain_crossovers {
                    t.row(row("gain crossover (|L| = 1)", num(c.omega_rad_s), "rad/s"));
                    t.row(row("phase margin there", num(c.phase_margin_deg), "deg"));
                }
                t.row(row(
                    "closed loop",
                    if a.stable { "stable" } else { "not stable" }.into(),
                    "",
                ));
                figs.push(Block::Table(t));
            }
            other => figs.text(format!("{}: no renderer for this figure.", other.id())),
        }
    }
    page.push(figs);
    Ok(page.render())
}

#[cfg(test)]
mod tests {
    use super::{metric_num, num};

    #[test]
    fn metrics_show_four_significant_digits_other_numbers_six() {
        assert_eq!(metric_num(1.597_123_4), "1.597");
        assert_eq!(metric_num(0.030_612_9), "0.03061");
        assert_eq!(metric_num(18.841_23), "18.84");
        assert_eq!(metric_num(-2.5e-7), "-2.500e-7");
        assert_eq!(num(1.597_123_4), "1.59712");
        assert_eq!(num(68.9e9), "6.89000e10");
    }
}
