//! `flexarm shaper SCENARIO --out DIR`: the robustness of the scenario's input shaper and of
//! the paper's corrections on the same plant ([`flexarm::sensitivity`]). Writes
//! `sensitivity.csv` (the residual in per cent of the unshaped move against ω/ω_design, then
//! against ζ), `sensitivity.svg/png` (the two panels) and `shaper.json` (duration, bands,
//! impulses, smoothing); prints the same as a table.

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::sensitivity::{self, Sensitivity};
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
    let fig = figure(s.name(), &a);
    let mut out = Outputs::new();
    out.add("sensitivity.csv", csv(&a)?);
    out.add(
        "sensitivity.svg",
        fig.to_svg().context("cannot draw sensitivity.svg")?,
    );
    out.add(
        "sensitivity.png",
        fig.to_png().context("cannot draw sensitivity.png")?,
    );
    out.add("shaper.json", io::json_pretty(&summary(s.name(), &a))?);
    out.commit(&args.out)?;
    print(s.name(), &a)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// `sensitivity.csv`: `panel` (`ratio` or `damping`), `omega_ratio`, `damping_ratio`, then the
/// residual in per cent of the unshaped move per method (`shaper_pct`, `simple_pct`,
/// `full_pct`, those that apply).
fn csv(a: &Sensitivity) -> anyhow::Result<String> {
    let mut text = String::from("panel,omega_ratio,damping_ratio");
    for m in &a.methods {
        text.push_str(&format!(",{}_pct", m.method.name()));
    }
    text.push('\n');
    let zeta = a.damping_plant;
    for (i, r) in a.ratio.iter().enumerate() {
        text.push_str(&format!("ratio,{r},{zeta}"));
        for m in &a.methods {
            text.push_str(&format!(",{}", m.vs_ratio_pct[i]));
        }
        text.push('\n');
    }
    for (i, z) in a.damping_ratio.iter().enumerate() {
        text.push_str(&format!("damping,1,{z}"));
        for m in &a.methods {
            text.push_str(&format!(",{}", m.vs_damping_pct[i]));
        }
        text.push('\n');
    }
    Ok(text)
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
        "omega_design_rad_s": a.omega_design_rad_s,
        "damping_design": a.damping_design,
        "damping_plant": a.damping_plant,
        "duration_s": a.duration_s(),
        "centroid_s": sensitivity::centroid_s(&a.impulses),
        "band_5pct": shaper.band_5pct,
        "band_10pct": shaper.band_10pct,
        "impulses": a.impulses.iter().map(|(t, amp)| [t, amp]).collect::<Vec<_>>(),
        "acceleration_deg_s2": a.acceleration_rad_s2 * DEG_PER_RAD,
        "smoothing_deg": sensitivity::smoothing_rad(&a.impulses, a.acceleration_rad_s2) * DEG_PER_RAD,
        "klipper_smoothing_mm": sensitivity::klipper_smoothing_mm(&a.impulses),
        "methods": methods,
        "skipped": skipped,
        "residual": "per cent of the residual_vibration_deg of the unshaped, uncorrected move on the same plant",
        "bands": "[low, high] of omega_a/omega_design around 1 where the residual stays below the level; null when it is above at 1",
    })
}

fn band_text(b: Option<[f64; 2]>) -> String {
    b.map_or("none (above at ω = ω_design)".into(), |[lo, hi]| {
        format!("[{lo:.3}, {hi:.3}] width {:.3}", hi - lo)
    })
}

fn print(name: &str, a: &Sensitivity) -> anyhow::Result<()> {
    crate::outln!("{name}");
    crate::outln!(
        "  design point            ω = {:.4} rad/s, ζ = {}",
        a.omega_design_rad_s,
        a.damping_design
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
    crate::outln!(
        "  smoothing (Klipper)     {:.4} deg at {:.1} deg/s² ({:.4} mm at Klipper's 5000 mm/s²)",
        sensitivity::smoothing_rad(&a.impulses, a.acceleration_rad_s2) * DEG_PER_RAD,
        a.acceleration_rad_s2 * DEG_PER_RAD,
        sensitivity::klipper_smoothing_mm(&a.impulses)
    );
    crate::outln!(
        "  {:<32} {:<34} {:<34}",
        "method",
        "band ≤ 5 % (ω/ω_design)",
        "band ≤ 10 %"
    );
    for m in &a.methods {
        crate::outln!(
            "  {:<32} {:<34} {:<34}",
            m.label,
            band_text(m.band_5pct),
            band_text(m.band_10pct)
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
    let clip = |v: &[f64]| v.iter().map(|x| x.max(FLOOR_PCT)).collect::<Vec<_>>();
    let color = |i: usize| PALETTE[(i + 1) % PALETTE.len()];
    let mut by_ratio = LinePlot::new(
        "residual against the plant's arm frequency (design model fixed)",
        "ω_a / ω_design",
        "residual [% of unshaped, floored at 0.1]",
    )
    .with_scales(Scale::Linear, Scale::Log)
    .with_x_range(0.5, 2.0)
    .with_y_range(FLOOR_PCT, 1000.0);
    let mut by_damping = LinePlot::new(
        "residual against the plant's damping ratio (ω_a = ω_design)",
        "ζ",
        "residual [% of unshaped, floored at 0.1]",
    )
    .with_scales(Scale::Linear, Scale::Log)
    .with_y_range(FLOOR_PCT, 1000.0);
    for (i, m) in a.methods.iter().enumerate() {
        by_ratio = by_ratio.with_series(
            Series::new(m.label.clone(), a.ratio.clone(), clip(&m.vs_ratio_pct))
                .with_color(color(i)),
        );
        by_damping = by_damping.with_series(
            Series::new(
                m.label.clone(),
                a.damping_ratio.clone(),
                clip(&m.vs_damping_pct),
            )
            .with_color(color(i)),
        );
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
