//! `flexarm nichols SCENARIO --out DIR`: the Nichols chart of the open loop — gain (dB) against
//! unwrapped phase (deg) — with the critical point(s) (−180° − k·360°, 0 dB), the sensitivity
//! contour `|1 + L| = 1/Ms` around each (the loop touches it where |S| peaks), and the gain
//! and phase crossovers marked. The loop is the arm-tip loop with `[feedback]`, the servo's
//! position loop without ([`flexarm::run::analyze`]). Writes `DIR/nichols.csv` (ω, phase,
//! gain), `nichols.svg` and `nichols.png`.

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::freq::{nichols, Analysis, Responses};
use flexarm_plot::{
    Color, LegendPosition, LinePlot, LineStyle, Marker, MarkerShape, RefLine, Scale, Series,
};

/// Arguments of `flexarm nichols`: the same as `flexarm bode`'s.
pub use crate::bode::Args;

/// The gain window of the chart (dB): the loop's resonances and the integrator would
/// otherwise stretch it over hundreds of dB.
const GAIN_WINDOW_DB: (f64, f64) = (-60.0, 60.0);

/// Runs `flexarm nichols`.
///
/// # Errors
/// An invalid scenario, an analysis, plot or write error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let (_, a, r) =
        flexarm::run::analyze_with_responses(&s).context("the frequency analysis failed")?;
    let loop_name = match flexarm::run::analyzed_loop(&s) {
        flexarm::run::AnalyzedLoop::TipFeedback => "arm-tip loop",
        flexarm::run::AnalyzedLoop::ServoPosition => "servo position loop",
    };
    let plot = nichols_plot(
        &format!("Nichols chart ({loop_name}) — {}", s.name()),
        &a,
        &r,
    );
    let c = nichols::curve(&r.total);
    let mut out = Outputs::new();
    out.add(
        "nichols.csv",
        io::csv_columns(
            &["omega_rad_s", "phase_deg", "gain_db"],
            &[&r.total.omega_rad_s, &c.phase_deg, &c.gain_db],
        )?,
    );
    out.add(
        "nichols.svg",
        plot.to_svg().context("cannot draw nichols.svg")?,
    );
    out.add(
        "nichols.png",
        plot.to_png().context("cannot draw nichols.png")?,
    );
    out.commit(&args.out)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// The chart: the loop inside [`GAIN_WINDOW_DB`], the critical points and Ms contours within
/// its phase range, the crossovers.
pub fn nichols_plot(title: &str, a: &Analysis, r: &Responses) -> LinePlot {
    let c = nichols::curve(&r.total);
    let (glo, ghi) = GAIN_WINDOW_DB;
    // Outside the window: a break in the curve (non-finite samples are skipped).
    let gain: Vec<f64> = c
        .gain_db
        .iter()
        .map(|&g| if g >= glo && g <= ghi { g } else { f64::NAN })
        .collect();
    let (mut plo, mut phi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, g) in c.phase_deg.iter().zip(&gain) {
        if g.is_finite() && p.is_finite() {
            plo = plo.min(*p);
            phi = phi.max(*p);
        }
    }
    if !plo.is_finite() {
        (plo, phi) = (-270.0, -90.0);
    }
    // The critical points −180° + k·360° within 60° of the curve's phase range (the Ms
    // contour reaches up to 90° either side of its point), and at least the nearest one.
    let centre = 0.5 * (plo + phi);
    let k_lo = ((plo - 60.0 + 180.0) / 360.0).ceil() as i64;
    let k_hi = ((phi + 60.0 + 180.0) / 360.0).floor() as i64;
    let mut crits: Vec<f64> = (k_lo..=k_hi.min(k_lo + 7))
        .map(|k| -180.0 + 360.0 * k as f64)
        .collect();
    if crits.is_empty() {
        crits.push(-180.0 + 360.0 * ((centre + 180.0) / 360.0).round());
    }
    for c in &crits {
        plo = plo.min(c - 45.0);
        phi = phi.max(c + 45.0);
    }
    let ms = a.robustness.sensitivity_peak.value;
    let mut p = LinePlot::new(title, "open-loop phase ∠L [deg]", "open-loop gain |L| [dB]")
        .with_scales(Scale::Linear, Scale::Linear)
        .with_x_range(plo - 10.0, phi + 10.0)
        .with_y_range(glo, ghi)
        .with_h_line(RefLine::new(0.0).with_label("0 dB"))
        .with_legend(LegendPosition::Auto)
        .with_series(
            Series::new(
                format!("L(jω), G = {} 1/s", a.gain_per_s),
                c.phase_deg.clone(),
                gain,
            )
            .with_color(Color::BLACK)
            .with_width(2.5),
        );
    let contour = nichols::m_contour(ms, 721);
    for (k, &crit) in crits.iter().enumerate() {
        if let Some(m) = &contour {
            let label = if k == 0 && a.stable {
                format!("|S| = Ms = {ms:.4} (|1 + L| = {:.4})", 1.0 / ms)
            } else if k == 0 {
                // sup|S| of an unstable loop is no robustness margin: the contour only shows
                // the loop's nearest approach to −1.
                format!(
                    "closest approach |1 + L| = {:.4} (closed loop unstable: not a margin)",
                    1.0 / ms
                )
            } else {
                String::new()
            };
            let shift = crit + 180.0;
            p = p.with_series(
                Series::new(
                    label,
                    m.phase_deg.iter().map(|x| x + shift).collect(),
                    m.gain_db.clone(),
                )
                .with_color(Color::hex(0x009E73))
                .with_style(LineStyle::Dashed)
                .with_width(1.5),
            );
        }
        p = p.with_marker(
            Marker::new(crit, 0.0, format!("−1 ({crit:.0}°)"))
                .with_shape(MarkerShape::Plus)
                .with_color(Color::RED),
        );
    }
    for g in &a.margins.gain_crossovers {
        p = p.with_marker(
            Marker::new(
                g.phase_deg,
                0.0,
                format!(
                    "ω_gc {:.3} rad/s, PM {:.1}°",
                    g.omega_rad_s, g.phase_margin_deg
                ),
            )
            .with_color(Color::hex(0x0072B2)),
        );
    }
    for c in &a.margins.phase_crossovers {
        let db = -c.gain_margin_db;
        if db >= glo && db <= ghi {
            p = p.with_marker(
                Marker::new(
                    c.phase_deg,
                    db,
                    format!(
                        "ω_pc {:.3} rad/s, GM {:.2} dB",
                        c.omega_rad_s, c.gain_margin_db
                    ),
                )
                .with_shape(MarkerShape::Diamond)
                .with_color(Color::hex(0xD55E00)),
            );
        }
    }
    p
}
