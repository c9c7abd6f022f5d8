//! `flexarm bode SCENARIO --out DIR`: Bode diagram of every factor of the open loop and of the
//! total, like the paper's Figs. 9 (magnitude, log–log) and 10 (phase, semilog), crossovers
//! marked. Writes `DIR/bode.csv` (ω, then |·| and phase in degrees per curve: a plain CSV,
//! header first), `DIR/bode.json` (what each column is: the factors' labels and the loop
//! gain), `bode.svg`, `bode.png`. On a servo-position scenario (no `[feedback]`) the curves
//! are the response from the desired motion to the tip, `P(s)` alone and `P·C·Sh` with the
//! scenario's correction and shaper, ω_a and the peaks marked.

use crate::analyze::analysis;
use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::freq::{Analysis, Responses};
use flexarm_plot::{
    BodeCurve, BodeMarker, BodePlot, Color, LinePlot, LineStyle, Marker, MarkerShape, RefLine,
    Scale, Series,
};
use std::path::PathBuf;

/// Arguments of `flexarm bode` (and of `flexarm nyquist`).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file (`nyquist` and `nichols` need a `[feedback]` section or analyse the
    /// servo's position loop; `bode` of a servo-position scenario plots command → tip).
    pub scenario: PathBuf,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `flexarm bode`.
///
/// # Errors
/// An invalid scenario, no `[feedback]`, an analysis, plot or write error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    if s.feedback().is_none() {
        return run_servo_position(&s, args);
    }
    let (lp, a) = analysis(&s)?;
    let r = flexarm::freq::responses(&lp.open_loop, &a);
    let plot = bode_plot(&format!("Bode diagram — {}", s.name()), &a, &r);
    let mut out = Outputs::new();
    out.add("bode.csv", bode_csv(&r)?);
    out.add("bode.json", io::json_pretty(&bode_columns(&a, &r))?);
    out.add("bode.svg", plot.to_svg().context("cannot draw bode.svg")?);
    out.add("bode.png", plot.to_png().context("cannot draw bode.png")?);
    out.commit(&args.out)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// `flexarm bode` of a servo-position scenario: command → tip with and without the
/// correction and shaper.
fn run_servo_position(s: &flexarm::scenario::Scenario, args: &Args) -> anyhow::Result<()> {
    let a =
        flexarm::run::analyze_servo_position(s).context("the servo-position analysis failed")?;
    let c = &a.command_to_tip;
    let (u, r) = (&c.uncorrected_response, &c.response);
    let label = if c.shaper_times_s.len() > 1 {
        format!("with correction `{}` and the shaper", c.correction)
    } else {
        format!("with correction `{}`", c.correction)
    };
    let mut p = BodePlot::new(format!("Command → tip — {}", s.name()))
        .with_curve(
            BodeCurve::new(
                "P(s) = Y/Y_c, uncorrected",
                u.omega_rad_s.clone(),
                u.magnitude.clone(),
                u.phase_deg.clone(),
            )
            .with_style(LineStyle::Dashed)
            .with_width(1.5),
        )
        .with_curve(
            BodeCurve::new(
                label,
                r.omega_rad_s.clone(),
                r.magnitude.clone(),
                r.phase_deg.clone(),
            )
            .with_color(Color::BLACK)
            .with_width(2.5),
        );
    p.magnitude_label = "magnitude |Y/Y_c(jω)|".into();
    p.phase_label = "phase ∠Y/Y_c [deg]".into();
    p.minus_180_line = false;
    p.unity_line = false;
    // Down to 10⁻⁴ of the static gain: below it the shaper's notches and the roll-off only
    // stretch the axis.
    let top = u
        .magnitude
        .iter()
        .chain(&r.magnitude)
        .fold(1.0f64, |m, &v| if v.is_finite() { m.max(v) } else { m });
    p.magnitude_range = Some((1e-4, 2.0 * top));
    p = p.with_marker(
        BodeMarker::new(c.omega_a_rad_s, format!("ω_a {:.3}", c.omega_a_rad_s))
            .with_magnitude(c.magnitude_at_omega_a)
            .with_color(Color::RED),
    );
    if c.peak.omega_rad_s.is_finite() && c.peak.omega_rad_s > 0.0 {
        p = p.with_marker(
            BodeMarker::new(c.peak.omega_rad_s, format!("peak {:.3}", c.peak.value))
                .with_magnitude(c.peak.value)
                .with_color(Color::hex(0x0072B2)),
        );
    }
    let mut out = Outputs::new();
    out.add(
        "bode.csv",
        io::csv_columns(
            &[
                "omega_rad_s",
                "uncorrected_magnitude",
                "uncorrected_phase_deg",
                "command_to_tip_magnitude",
                "command_to_tip_phase_deg",
            ],
            &[
                &r.omega_rad_s,
                &u.magnitude,
                &u.phase_deg,
                &r.magnitude,
                &r.phase_deg,
            ],
        )?,
    );
    out.add(
        "bode.json",
        io::json_pretty(&serde_json::json!({
            "csv": "omega_rad_s, then the uncorrected P(s) = Y/Y_c and the command to tip P·C·Sh with the scenario's correction and shaper",
            "loop": "servo_position",
            "correction": c.correction,
            "shaper_times_s": c.shaper_times_s,
            "shaper_amplitudes": c.shaper_amplitudes,
        }))?,
    );
    out.add("bode.svg", p.to_svg().context("cannot draw bode.svg")?);
    out.add("bode.png", p.to_png().context("cannot draw bode.png")?);
    out.commit(&args.out)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// The CSV: `omega_rad_s`, then `<curve>_magnitude` and `<curve>_phase_deg` for each factor
/// (`f1`, `f2`, … in the order of the open loop) and the total (`total`). A plain CSV: the
/// header is the first line; what `f1`, `f2`, … are is in the sidecar [`bode_columns`].
///
/// # Errors
/// Internal column mismatches.
pub fn bode_csv(r: &Responses) -> anyhow::Result<String> {
    let mut names: Vec<String> = vec!["omega_rad_s".into()];
    let mut cols: Vec<&[f64]> = vec![&r.total.omega_rad_s];
    for (i, f) in r.factors.iter().enumerate() {
        names.push(format!("f{}_magnitude", i + 1));
        names.push(format!("f{}_phase_deg", i + 1));
        cols.push(&f.magnitude);
        cols.push(&f.phase_deg);
    }
    names.push("total_magnitude".into());
    names.push("total_phase_deg".into());
    cols.push(&r.total.magnitude);
    cols.push(&r.total.phase_deg);
    let header: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    io::csv_columns(&header, &cols)
}

/// The sidecar of [`bode_csv`] (`bode.json`, `figNN.json`): each curve's column prefix and
/// label, and the loop gain.
pub fn bode_columns(a: &Analysis, r: &Responses) -> serde_json::Value {
    let mut curves: Vec<serde_json::Value> = r
        .factors
        .iter()
        .enumerate()
        .map(|(i, f)| serde_json::json!({ "prefix": format!("f{}", i + 1), "label": f.label }))
        .collect();
    curves.push(serde_json::json!({ "prefix": "total", "label": "L(jω)" }));
    serde_json::json!({
        "csv": "omega_rad_s, then <prefix>_magnitude and <prefix>_phase_deg per curve",
        "curves": curves,
        "gain_per_s": a.gain_per_s,
    })
}

fn factor_style(i: usize) -> LineStyle {
    [LineStyle::Dashed, LineStyle::Dotted][i % 2]
}

/// Crossover markers: gain crossovers (|L| = 1) and phase crossovers (−180°).
fn markers(a: &Analysis) -> Vec<BodeMarker> {
    let mut v = Vec::new();
    for c in &a.margins.gain_crossovers {
        v.push(
            BodeMarker::new(c.omega_rad_s, format!("ω_gc {:.3}", c.omega_rad_s))
                .with_magnitude(1.0)
                .with_phase(c.phase_deg)
                .with_color(Color::hex(0x0072B2)),
        );
    }
    for c in &a.margins.phase_crossovers {
        v.push(
            BodeMarker::new(c.omega_rad_s, format!("ω_pc {:.3}", c.omega_rad_s))
                .with_magnitude(c.magnitude)
                .with_phase(c.phase_deg)
                .with_color(Color::RED),
        );
    }
    v
}

/// The two-panel Bode diagram of the factors (thin, dashed/dotted) and the total (thick).
pub fn bode_plot(title: &str, a: &Analysis, r: &Responses) -> BodePlot {
    let mut p = BodePlot::new(title);
    for (i, f) in r.factors.iter().enumerate() {
        p = p.with_curve(
            BodeCurve::new(
                f.label.clone(),
                f.omega_rad_s.clone(),
                f.magnitude.clone(),
                f.phase_deg.clone(),
            )
            .with_style(factor_style(i))
            .with_width(1.5),
        );
    }
    p = p.with_curve(
        BodeCurve::new(
            format!("total L (G = {} 1/s)", a.gain_per_s),
            r.total.omega_rad_s.clone(),
            r.total.magnitude.clone(),
            r.total.phase_deg.clone(),
        )
        .with_color(Color::BLACK)
        .with_width(2.5),
    );
    for m in markers(a) {
        p = p.with_marker(m);
    }
    p
}

/// Adds one curve per factor of the open loop and the total (thicker, black), the y values
/// picked from each response by `y`.
fn with_factor_series(
    mut p: LinePlot,
    r: &Responses,
    total_label: &str,
    y: impl Fn(&flexarm::freq::FrequencyResponse) -> &Vec<f64>,
) -> LinePlot {
    for (i, f) in r.factors.iter().enumerate() {
        p = p.with_series(
            Series::new(f.label.clone(), f.omega_rad_s.clone(), y(f).clone())
                .with_style(factor_style(i))
                .with_width(1.5),
        );
    }
    p.with_series(
        Series::new(
            total_label,
            r.total.omega_rad_s.clone(),
            y(&r.total).clone(),
        )
        .with_color(Color::BLACK)
        .with_width(2.5),
    )
}

/// Fig. 9 alone: magnitudes of the factors and the total, log–log, with |L| = 1.
pub fn magnitude_plot(title: &str, a: &Analysis, r: &Responses) -> LinePlot {
    let mut p = LinePlot::new(title, "frequency ω [rad/s]", "magnitude |·|")
        .with_scales(Scale::Log, Scale::Log)
        .with_h_line(RefLine::new(1.0).with_label("|L| = 1"));
    p = with_factor_series(p, r, "total |L| = G·M", |f| &f.magnitude);
    for c in &a.margins.phase_crossovers {
        p = p.with_marker(
            Marker::new(
                c.omega_rad_s,
                c.magnitude,
                format!(
                    "ω_L = {:.3} rad/s: |L| = {:.2}, |L|/G = {:.2} (G_L = {:.3} 1/s)",
                    c.omega_rad_s,
                    c.magnitude,
                    c.magnitude / a.gain_per_s,
                    a.gain_per_s / c.magnitude
                ),
            )
            .with_shape(MarkerShape::Diamond)
            .with_color(Color::RED),
        );
    }
    p
}

/// Fig. 10 alone: phases of the factors and the total, semilog, with −180°.
pub fn phase_plot(title: &str, a: &Analysis, r: &Responses) -> LinePlot {
    let mut p = LinePlot::new(title, "frequency ω [rad/s]", "phase [deg]")
        .with_scales(Scale::Log, Scale::Linear)
        .with_h_line(RefLine::new(-180.0).with_label("−180°"));
    p = with_factor_series(p, r, "total (P)", |f| &f.phase_deg);
    for c in &a.margins.phase_crossovers {
        p = p.with_marker(
            Marker::new(
                c.omega_rad_s,
                c.phase_deg,
                format!("ω_L = {:.3} rad/s", c.omega_rad_s),
            )
            .with_shape(MarkerShape::Diamond)
            .with_color(Color::RED),
        );
    }
    p
}

/// Adds a reproduced frequency figure (Fig. 9 magnitudes or Fig. 10 phases) to `out`:
/// `<id>.csv` (the full Bode data), `<id>.json` (its columns) and `<id>.svg`/`.png` (its panel);
/// returns the SVG.
///
/// # Errors
/// A plot or CSV error.
pub fn add_reproduced(
    out: &mut Outputs,
    f: &flexarm::reproduce::feedback::FrequencyFigure,
) -> anyhow::Result<String> {
    use flexarm::reproduce::feedback::BodePanel;
    let id = &f.id;
    let plot = match f.panel {
        BodePanel::Magnitude => magnitude_plot(&f.title, &f.analysis, &f.responses),
        BodePanel::Phase => phase_plot(&f.title, &f.analysis, &f.responses),
    };
    out.add(format!("{id}.csv"), bode_csv(&f.responses)?);
    out.add(
        format!("{id}.json"),
        io::json_pretty(&bode_columns(&f.analysis, &f.responses))?,
    );
    let svg = plot
        .to_svg()
        .with_context(|| format!("cannot draw {id}.svg"))?;
    out.add(format!("{id}.svg"), svg.clone());
    out.add(
        format!("{id}.png"),
        plot.to_png()
            .with_context(|| format!("cannot draw {id}.png"))?,
    );
    Ok(svg)
}
