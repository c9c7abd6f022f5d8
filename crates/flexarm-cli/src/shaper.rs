//! `flexarm shaper SCENARIO --out DIR`: the robustness of the scenario's input shaper and of
//! the paper's corrections on the same plant ([`flexarm::sensitivity`]). Writes
//! `sensitivity.csv` (the exact residual in per cent of the unshaped move against ω/ω_ref, then
//! against ζ, and beside it what a 1 s window sees), `sensitivity.svg/png` (the two panels) and `shaper.json` (duration, bands,
//! impulses, smoothing); prints the same as a table. On an arm-tip feedback scenario also
//! `loop_modes.csv` and `loop_modes.svg/png`: what the shaper, designed as stated, on the arm and
//! on the closed loop, leaves of the loop's lightly damped pole pairs
//! ([`flexarm::sensitivity::loop_modes`]), with `loop_modes` in `shaper.json`.

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::sensitivity::{self, LoopModes, Sensitivity};
use flexarm::DEG_PER_RAD;
use flexarm_plot::{Figure, LinePlot, LineStyle, RefLine, Scale, Series, PALETTE};
use std::path::PathBuf;

/// Arguments of `flexarm shaper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML), usually with a `[shaper]`; without one the scenario's own
    /// correction is the first method.
    pub scenario: PathBuf,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `flexarm shaper`.
///
/// # Errors
/// An unreadable or invalid scenario, a failed simulation, plot or write; nothing is written
/// then.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let a = sensitivity::sensitivity(&s).context("the shaper analysis failed")?;
    let lm = sensitivity::loop_modes(&s).context("the closed-loop shaper analysis failed")?;
    let fig = figure(s.name(), &a);
    let mut out = Outputs::new();
    if let Some(lm) = &lm {
        let f = loop_figure(s.name(), lm);
        out.add("loop_modes.csv", loop_csv(lm));
        out.add(
            "loop_modes.svg",
            f.to_svg().context("cannot draw loop_modes.svg")?,
        );
        out.add(
            "loop_modes.png",
            f.to_png().context("cannot draw loop_modes.png")?,
        );
    }
    out.add("sensitivity.csv", csv(&a)?);
    out.add(
        "sensitivity.svg",
        fig.to_svg().context("cannot draw sensitivity.svg")?,
    );
    out.add(
        "sensitivity.png",
        fig.to_png().context("cannot draw sensitivity.png")?,
    );
    let mut json = summary(s.name(), &a);
    if let Some(lm) = &lm {
        json["loop_modes"] = loop_summary(lm);
    }
    out.add("shaper.json", io::json_pretty(&json)?);
    out.commit(&args.out)?;
    print(s.name(), &a)?;
    if let Some(lm) = &lm {
        print_loop(lm)?;
    }
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// `sensitivity.csv`: `panel` (`ratio` or `damping`), `omega_ratio`, `damping_ratio`, then the
/// residual in per cent of the unshaped move per method (`shaper_pct`, `simple_pct`,
/// `full_pct`, those that apply); an empty field where the plant's loop is unstable.
fn csv(a: &Sensitivity) -> anyhow::Result<String> {
    let mut text = String::from("panel,omega_ratio,damping_ratio");
    for m in &a.methods {
        text.push_str(&format!(",{}_pct", m.method.name()));
    }
    for m in &a.methods {
        text.push_str(&format!(",{}_window_pct", m.method.name()));
    }
    text.push('\n');
    let zeta = a.damping_plant;
    for (i, r) in a.ratio.iter().enumerate() {
        text.push_str(&format!("ratio,{r},{zeta}"));
        for m in &a.methods {
            text.push_str(&format!(",{}", opt_text(m.vs_ratio_pct[i])));
        }
        for m in &a.methods {
            text.push_str(&format!(",{}", opt_text(m.window_vs_ratio_pct[i])));
        }
        text.push('\n');
    }
    for (i, z) in a.damping_ratio.iter().enumerate() {
        text.push_str(&format!("damping,1,{z}"));
        for m in &a.methods {
            text.push_str(&format!(",{}", opt_text(m.vs_damping_pct[i])));
        }
        for m in &a.methods {
            text.push_str(&format!(",{}", opt_text(m.window_vs_damping_pct[i])));
        }
        text.push('\n');
    }
    Ok(text)
}

/// A value, or an empty CSV field where there is none (an unstable loop).
fn opt_text(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// `shaper.json`.
fn summary(name: &str, a: &Sensitivity) -> serde_json::Value {
    let methods: serde_json::Map<String, serde_json::Value> = a
        .methods
        .iter()
        .map(|m| {
            (
                m.method.name().to_string(),
                serde_json::json!({
                    "label": m.label,
                    "band_5pct": m.band_5pct,
                    "band_10pct": m.band_10pct,
                    "band_5pct_width": m.band_5pct.map(|b| b[1] - b[0]),
                    "band_10pct_width": m.band_10pct.map(|b| b[1] - b[0]),
                    "window_band_5pct": m.window_band_5pct,
                }),
            )
        })
        .collect();
    let skipped: serde_json::Map<String, serde_json::Value> = a
        .skipped
        .iter()
        .map(|(m, why)| (m.name().to_string(), serde_json::json!(why)))
        .collect();
    let shaper = &a.methods[0];
    serde_json::json!({
        "scenario": name,
        "omega_ref_rad_s": a.reference.omega_rad_s,
        "omega_ref": reference_text(a),
        "omega_design_rad_s": a.omega_design_rad_s,
        "damping_design": a.damping_design,
        "damping_plant": a.damping_plant,
        "duration_s": a.duration_s(),
        "centroid_s": sensitivity::centroid_s(&a.impulses),
        "band_5pct": shaper.band_5pct,
        "band_10pct": shaper.band_10pct,
        "impulses": a.impulses.iter().map(|(t, amp)| [t, amp]).collect::<Vec<_>>(),
        "acceleration_deg_s2": a.acceleration_rad_s2.map(|x| x * DEG_PER_RAD),
        "smoothing_deg": a.smoothing_rad().map(|x| x * DEG_PER_RAD),
        "smoothing": "Klipper's smoothing at the profile's peak acceleration; null for a step (no finite acceleration)",
        "window_band_5pct": shaper.window_band_5pct,
        "klipper_smoothing_mm": sensitivity::klipper_smoothing_mm(&a.impulses),
        "methods": methods,
        "skipped": skipped,
        "residual": "per cent of the unshaped, uncorrected move's on the same plant, of the exact amplitude of the free ringing at the end of each move (residual_amplitude_deg); *_window_* of residual_vibration_deg, what a 1 s window at the end of the run sees",
        "bands": "[low, high] of omega_a/omega_ref around 1 where the residual stays below the level; null when it is above at 1",
    })
}

fn band_text(b: Option<[f64; 2]>) -> String {
    b.map_or("none (above at ω = ω_ref)".into(), |[lo, hi]| {
        format!("[{lo:.3}, {hi:.3}] width {:.3}", hi - lo)
    })
}

/// What `ω_ref`, the unit of the ratio axis, is.
fn reference_text(a: &Sensitivity) -> &'static str {
    match a.reference.which {
        "shaper_frequency_hz" => "the shaper's design frequency ([shaper] frequency_hz)",
        _ => "the design model's arm, sqrt(k/m)",
    }
}

fn print(name: &str, a: &Sensitivity) -> anyhow::Result<()> {
    crate::outln!("{name}");
    crate::outln!(
        "  design model's arm      ω = {:.4} rad/s, ζ = {}",
        a.omega_design_rad_s,
        a.damping_design
    );
    crate::outln!(
        "  ω_ref (the ratio axis)  {:.4} rad/s: {}",
        a.reference.omega_rad_s,
        reference_text(a)
    );
    crate::outln!("  impulses (t s, A)       {}", {
        let v: Vec<String> = a
            .impulses
            .iter()
            .map(|(t, amp)| format!("({t:.4}, {amp:.4})"))
            .collect();
        v.join(" ")
    });
    crate::outln!("  duration                {:.4} s", a.duration_s());
    match (a.smoothing_rad(), a.acceleration_rad_s2) {
        (Some(sm), Some(acc)) => crate::outln!(
            "  smoothing (Klipper)     {:.4} deg at {:.1} deg/s² ({:.4} mm at Klipper's 5000 mm/s²)",
            sm * DEG_PER_RAD,
            acc * DEG_PER_RAD,
            sensitivity::klipper_smoothing_mm(&a.impulses)
        ),
        _ => crate::outln!(
            "  smoothing (Klipper)     not defined: the profile has no finite acceleration ({:.4} mm at Klipper's 5000 mm/s²)",
            sensitivity::klipper_smoothing_mm(&a.impulses)
        ),
    }
    crate::outln!(
        "  {:<32} {:<34} {:<34} {:<34}",
        "method",
        "band ≤ 5 % (ω/ω_ref, exact)",
        "band ≤ 10 % (exact)",
        "band ≤ 5 % (what a 1 s window sees)"
    );
    for m in &a.methods {
        crate::outln!(
            "  {:<32} {:<34} {:<34} {:<34}",
            m.label,
            band_text(m.band_5pct),
            band_text(m.band_10pct),
            band_text(m.window_band_5pct)
        );
    }
    for (m, why) in &a.skipped {
        crate::outln!("  {} correction: not applicable ({why})", m.name());
    }
    Ok(())
}

/// The residual plot: against ω/ω_design (log residual axis, the 5 % and 10 % levels), then
/// against ζ.
fn figure(name: &str, a: &Sensitivity) -> Figure {
    // The residual axis is logarithmic (a shaper's notch spans decades); zeros are clipped to
    // a floor so that the log axis can show them.
    const FLOOR_PCT: f64 = 0.1;
    // Unstable points (None) are left out of the curves.
    let clip = |x: &[f64], v: &[Option<f64>]| -> (Vec<f64>, Vec<f64>) {
        x.iter()
            .zip(v)
            .filter_map(|(x, v)| v.map(|v| (*x, v.max(FLOOR_PCT))))
            .unzip()
    };
    let color = |i: usize| PALETTE[(i + 1) % PALETTE.len()];
    let mut by_ratio = LinePlot::new(
        "exact residual against the plant's arm frequency (design model fixed; dotted: what a 1 s window sees)",
        format!("ω_a / ω_ref  (ω_ref = {:.4} rad/s, {})", a.reference.omega_rad_s, reference_text(a)),
        "residual [% of unshaped, floored at 0.1]",
    )
    .with_scales(Scale::Linear, Scale::Log)
    .with_x_range(0.5, 2.0)
    .with_y_range(FLOOR_PCT, 1000.0);
    let mut by_damping = LinePlot::new(
        "residual against the plant's damping ratio (ω_a = ω_ref)",
        "ζ",
        "residual [% of unshaped, floored at 0.1]",
    )
    .with_scales(Scale::Linear, Scale::Log)
    .with_y_range(FLOOR_PCT, 1000.0);
    for (i, m) in a.methods.iter().enumerate() {
        let (x, y) = clip(&a.ratio, &m.vs_ratio_pct);
        by_ratio = by_ratio.with_series(Series::new(m.label.clone(), x, y).with_color(color(i)));
        let (x, y) = clip(&a.damping_ratio, &m.vs_damping_pct);
        by_damping =
            by_damping.with_series(Series::new(m.label.clone(), x, y).with_color(color(i)));
    }
    for (i, m) in a.methods.iter().enumerate() {
        let label = format!("{} (1 s window)", m.label);
        let (x, y) = clip(&a.ratio, &m.window_vs_ratio_pct);
        if !x.is_empty() {
            by_ratio = by_ratio.with_series(
                Series::new(label.clone(), x, y)
                    .with_color(color(i))
                    .with_style(LineStyle::Dotted),
            );
        }
        let (x, y) = clip(&a.damping_ratio, &m.window_vs_damping_pct);
        if !x.is_empty() {
            by_damping = by_damping.with_series(
                Series::new(label, x, y)
                    .with_color(color(i))
                    .with_style(LineStyle::Dotted),
            );
        }
    }
    if let Some([lo, hi]) = a.methods[0].band_5pct {
        let w = hi - lo;
        by_ratio = by_ratio
            .with_v_line(
                RefLine::new(lo)
                    .with_style(LineStyle::Dashed)
                    .with_label(format!("5 % band {lo:.3}–{hi:.3} (width {w:.3})")),
            )
            .with_v_line(RefLine::new(hi).with_style(LineStyle::Dashed));
    }
    for level in [5.0, 10.0] {
        by_ratio = by_ratio.with_h_line(RefLine::new(level).with_label(format!("{level} %")));
        by_damping = by_damping.with_h_line(RefLine::new(level).with_label(format!("{level} %")));
    }
    by_ratio = by_ratio.with_v_line(RefLine::new(1.0));
    by_damping = by_damping.with_v_line(RefLine::new(a.damping_design).with_label("design ζ"));
    Figure::new(format!("Shaper sensitivity — {name}"))
        .with_columns(1)
        .with_panel(by_ratio)
        .with_panel(by_damping)
        .with_size(1200, 1100)
}

/// `loop_modes.csv`: `gain_ratio`, `gain_per_s`, the least-damped pair's `omega_n_rad_s` and
/// `damping_ratio`, then per design the residual of that pair in per cent (`design0_pct`, …,
/// in `shaper.json`'s `loop_modes.designs` order); empty fields where the loop is unstable.
fn loop_csv(lm: &LoopModes) -> String {
    let mut text = String::from("gain_ratio,gain_per_s,omega_n_rad_s,damping_ratio");
    for i in 0..lm.designs.len() {
        text.push_str(&format!(",design{i}_pct"));
    }
    text.push('\n');
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for (k, r) in lm.gain_ratio.iter().enumerate() {
        let pair = lm.least_damped[k];
        text.push_str(&format!(
            "{r},{},{},{}",
            r * lm.nominal_gain_per_s,
            opt(pair.map(|p| p.0)),
            opt(pair.map(|p| p.1))
        ));
        for col in &lm.vs_gain_pct {
            text.push_str(&format!(",{}", opt(col[k])));
        }
        text.push('\n');
    }
    text
}

/// `shaper.json`'s `loop_modes`.
fn loop_summary(lm: &LoopModes) -> serde_json::Value {
    serde_json::json!({
        "nominal_gain_per_s": lm.nominal_gain_per_s,
        "designs": lm.designs.iter().map(|d| serde_json::json!({
            "label": d.label,
            "omega_rad_s": d.design_point.map(|p| p.0),
            "damping_ratio": d.design_point.map(|p| p.1),
            "duration_s": d.impulses.duration_s(),
            "impulses": d.impulses.iter().map(|(t, amp)| [t, amp]).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "pairs": lm.pairs.iter().map(|p| serde_json::json!({
            "omega_n_rad_s": p.omega_n_rad_s,
            "damping_ratio": p.damping_ratio,
            "residual_pct": p.residual_pct,
            "simulated_pct": p.simulated_pct,
            "delay_aligned_pct": p.delay_aligned_pct,
        })).collect::<Vec<_>>(),
        "residual": "per cent of the unshaped move's vibration in that closed-loop mode, at the same time after both moves have ended (|sum A_i exp(-p t_i)|); delay_aligned_pct is Singer & Seering's V, against an unshaped move delayed to the shaper's last impulse",
        "simulated": "the same from the exact simulations, by a least-squares fit of the tip's deviation after the move with the loop's own modes",
    })
}

fn print_loop(lm: &LoopModes) -> anyhow::Result<()> {
    crate::outln!(
        "  closed-loop modes (G = {} 1/s): residual of each, % of the unshaped move at the same time (simulated; Singer–Seering V)",
        lm.nominal_gain_per_s
    );
    for p in &lm.pairs {
        crate::outln!(
            "    pair ω_n = {:.4} rad/s ({:.4} Hz), ζ = {:.4}",
            p.omega_n_rad_s,
            p.omega_n_rad_s / std::f64::consts::TAU,
            p.damping_ratio
        );
        for (i, d) in lm.designs.iter().enumerate() {
            crate::outln!(
                "      {:<28} {:>9.3} % ({:.3} %; V {:.3} %)",
                d.label,
                p.residual_pct[i],
                p.simulated_pct[i],
                p.delay_aligned_pct[i]
            );
        }
    }
    Ok(())
}

/// The closed-loop figure: the residual of the least-damped pair against the plant's loop gain,
/// per design; below, that pair's natural frequency with the designs' frequencies.
fn loop_figure(name: &str, lm: &LoopModes) -> Figure {
    const FLOOR_PCT: f64 = 0.1;
    let color = |i: usize| PALETTE[(i + 1) % PALETTE.len()];
    let mut residual = LinePlot::new(
        "residual of the least-damped closed-loop pair against the plant's loop gain (shapers fixed)",
        "G / G_nominal",
        "residual [% of unshaped, floored at 0.1]",
    )
    .with_scales(Scale::Linear, Scale::Log)
    .with_x_range(lm.gain_ratio[0], lm.gain_ratio[lm.gain_ratio.len() - 1])
    .with_y_range(FLOOR_PCT, 1000.0);
    for (i, (d, col)) in lm.designs.iter().zip(&lm.vs_gain_pct).enumerate() {
        let (x, y): (Vec<f64>, Vec<f64>) = lm
            .gain_ratio
            .iter()
            .zip(col)
            .filter_map(|(r, v)| v.map(|v| (*r, v.max(FLOOR_PCT))))
            .unzip();
        residual = residual.with_series(Series::new(d.label.clone(), x, y).with_color(color(i)));
    }
    residual = residual
        .with_v_line(RefLine::new(1.0).with_label(format!("G = {} 1/s", lm.nominal_gain_per_s)))
        .with_h_line(RefLine::new(100.0).with_label("unshaped"));
    let (x, w): (Vec<f64>, Vec<f64>) = lm
        .gain_ratio
        .iter()
        .zip(&lm.least_damped)
        .filter_map(|(r, p)| p.map(|p| (*r, p.0)))
        .unzip();
    let mut freq = LinePlot::new(
        "the least-damped closed-loop pair's natural frequency, and where each shaper was designed",
        "G / G_nominal",
        "ω_n [rad/s]",
    )
    .with_x_range(lm.gain_ratio[0], lm.gain_ratio[lm.gain_ratio.len() - 1])
    .with_series(Series::new("least-damped pair", x, w).with_color(PALETTE[0]));
    for d in lm.designs.iter().skip(1) {
        if let Some((om, z)) = d.design_point {
            freq = freq.with_h_line(
                RefLine::new(om)
                    .with_style(LineStyle::Dashed)
                    .with_label(format!("{}: {om:.3} rad/s, ζ = {z:.3}", d.label)),
            );
        }
    }
    Figure::new(format!("Shapers on the closed loop — {name}"))
        .with_columns(1)
        .with_panel(residual)
        .with_panel(freq)
        .with_size(1200, 1100)
}
