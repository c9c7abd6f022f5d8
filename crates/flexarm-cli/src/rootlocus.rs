//! `flexarm rootlocus SCENARIO --out DIR`: the root locus of the arm-tip feedback loop against
//! the loop gain G ([`flexarm::freq::rootlocus`]). Writes `DIR/rootlocus.csv` (`gain_per_s`,
//! `mark` — `design` at the scenario's G, `crossing` at a gain where a branch crosses the
//! imaginary axis, else empty — then `re_i`, `im_i` per branch, the branches continuous by
//! matching), `rootlocus.svg`/`.png` around the slow part of the locus (the arm's mode and the
//! compensator's roots) and `rootlocus_full.svg`/`.png` with all of it (the branches, the open-loop poles × and zeros
//! ○, the closed-loop poles at the scenario's G ■, the axis crossings ◆ with their gain and
//! frequency, and rays of constant damping ζ = 0.05, 0.2, 0.5).

use crate::io::Outputs;
use crate::load;
use anyhow::Context;
use flexarm::freq::{root_locus, RootLocus};
use flexarm_plot::{Color, LegendPosition, LinePlot, Marker, MarkerShape, Series};
use std::fmt::Write as _;

/// Arguments of `flexarm rootlocus`: a scenario with `[feedback]` and an output directory.
pub use crate::bode::Args;

/// Runs `flexarm rootlocus`.
///
/// # Errors
/// An invalid scenario, no `[feedback]`, a plot or write error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let (lp, _) = crate::analyze::analysis(&s)?;
    let (rl, zoom, full) = plots(
        &format!("Root locus against G — {}", s.name()),
        &lp.open_loop,
    )?;
    let mut out = Outputs::new();
    out.add("rootlocus.csv", csv(&rl));
    for (name, p) in [("rootlocus", &zoom), ("rootlocus_full", &full)] {
        out.add(
            format!("{name}.svg"),
            p.to_svg()
                .with_context(|| format!("cannot draw {name}.svg"))?,
        );
        out.add(
            format!("{name}.png"),
            p.to_png()
                .with_context(|| format!("cannot draw {name}.png"))?,
        );
    }
    out.commit(&args.out)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// The root locus of a loop and its two views: around the slow part, and the whole locus
/// (titled `title` and `title (whole locus)`); `flexarm report` draws the same.
///
/// # Errors
/// A loop whose open loop per unit gain cannot be formed.
pub fn plots(
    title: &str,
    ol: &flexarm::freq::OpenLoop,
) -> anyhow::Result<(RootLocus, LinePlot, LinePlot)> {
    let l1 = ol.per_unit_gain().context("the loop per unit gain")?;
    let rl = root_locus(&l1, ol.gain_per_s);
    let zoom = plot(title, &rl, window(&rl));
    let full = plot(&format!("{title} (whole locus)"), &rl, full_window(&rl));
    Ok((rl, zoom, full))
}

/// The CSV (module docs).
fn csv(rl: &RootLocus) -> String {
    let mut o = String::from("gain_per_s,mark");
    for i in 1..=rl.branches.len() {
        let _ = write!(o, ",re_{i},im_{i}");
    }
    o.push('\n');
    for (j, &k) in rl.gains.iter().enumerate() {
        let mark = if k == rl.design_gain {
            "design"
        } else if rl.crossings.iter().any(|c| c.gain_per_s == k) {
            "crossing"
        } else {
            ""
        };
        let _ = write!(o, "{k},{mark}");
        for b in &rl.branches {
            let _ = write!(o, ",{},{}", b[j].re, b[j].im);
        }
        o.push('\n');
    }
    o
}

/// The plot window's half-height: around the slow part of the locus — the open-loop roots
/// within ten times their median modulus (the servo's pole at 1/τ_d and the arm lead's zero at
/// ω_a/(2ζ_a) lie far out and would squash the rest), the crossings, and the design poles in
/// that range. `None`: the whole locus.
fn window(rl: &RootLocus) -> f64 {
    let mut mods: Vec<f64> = rl
        .open_loop_poles
        .iter()
        .chain(&rl.open_loop_zeros)
        .map(|p| p.norm())
        .filter(|m| *m > 0.0)
        .collect();
    mods.sort_by(f64::total_cmp);
    let median = mods
        .get(mods.len().saturating_sub(1) / 2)
        .copied()
        .unwrap_or(1.0);
    let slow = 10.0 * median;
    let j = rl.gains.iter().position(|&k| k == rl.design_gain);
    let design: Vec<f64> = j
        .into_iter()
        .flat_map(|j| rl.branches.iter().map(move |b| b[j].norm()))
        .collect();
    let r = mods
        .iter()
        .chain(&design)
        .copied()
        .filter(|m| *m <= slow)
        .chain(rl.crossings.iter().filter_map(|c| c.omega_rad_s))
        .fold(1.0f64, f64::max);
    1.3 * r
}

/// The half-height that holds the whole locus.
fn full_window(rl: &RootLocus) -> f64 {
    rl.branches
        .iter()
        .flatten()
        .chain(&rl.open_loop_zeros)
        .map(|z| z.re.abs().max(z.im.abs()))
        .filter(|m| m.is_finite())
        .fold(1.0f64, f64::max)
        * 1.1
}

/// `a+bj` with four significant figures.
fn complex(z: flexarm::lti::Complex) -> String {
    if z.im.abs() <= 1e-9 * z.norm() {
        format!("{:.4}", z.re)
    } else {
        format!("{:.4}{:+.4}j", z.re, z.im)
    }
}

/// The root-locus figure (module docs).
pub fn plot(title: &str, rl: &RootLocus, r: f64) -> LinePlot {
    let mut p = LinePlot::new(title, "Re s [1/s]", "Im s [rad/s]")
        .with_x_range(-1.6 * r, 0.6 * r)
        .with_y_range(-r, r)
        .with_legend(LegendPosition::Auto);
    let (x_lo, y_hi) = (-1.6 * r, r);
    for (n, zeta) in [0.05f64, 0.2, 0.5].into_iter().enumerate() {
        let (c, s) = (zeta, (1.0 - zeta * zeta).sqrt());
        let len = 3.0 * r;
        for sign in [1.0, -1.0] {
            // One legend entry for all the rays; each ray is labelled where it leaves the
            // window's upper half (the top edge, or the left edge for the steep ones).
            let label = if sign > 0.0 && n == 0 {
                "ζ = const (0.05, 0.2, 0.5)".to_string()
            } else {
                String::new()
            };
            p = p.with_series(
                Series::new(label, vec![0.0, -c * len], vec![0.0, sign * s * len])
                    .dotted()
                    .with_color(Color::GREY)
                    .with_width(0.8),
            );
        }
        let t = (y_hi / s).min(x_lo.abs() / c) * 0.88;
        p = p.with_marker(
            Marker::new(-c * t, s * t, format!("ζ = {zeta}"))
                .with_shape(MarkerShape::Plus)
                .with_color(Color::GREY),
        );
    }
    for (i, b) in rl.branches.iter().enumerate() {
        let start = b.first().copied().unwrap_or_default();
        p = p.with_series(Series::new(
            format!("branch {} from {}", i + 1, complex(start)),
            b.iter().map(|z| z.re).collect(),
            b.iter().map(|z| z.im).collect(),
        ));
    }
    // A key for the symbols (the legend lists lines only), in the upper-left corner.
    let key = [
        (MarkerShape::Cross, Color::BLACK, "open-loop poles (K → 0)"),
        (MarkerShape::Circle, Color::BLACK, "open-loop zeros (K → ∞)"),
        (
            MarkerShape::Square,
            Color::hex(0x1F618D),
            "closed-loop poles at the scenario's G",
        ),
        (
            MarkerShape::Diamond,
            Color::RED,
            "imaginary-axis crossings (critical gains)",
        ),
    ];
    for (n, (shape, color, text)) in key.into_iter().enumerate() {
        p = p.with_marker(
            Marker::new(x_lo + 0.06 * r, y_hi * (0.92 - 0.15 * n as f64), text)
                .with_shape(shape)
                .with_color(color),
        );
    }
    for z in &rl.open_loop_poles {
        p = p.with_marker(Marker::new(z.re, z.im, "").with_shape(MarkerShape::Cross));
    }
    for z in &rl.open_loop_zeros {
        p = p.with_marker(Marker::new(z.re, z.im, "").with_shape(MarkerShape::Circle));
    }
    if let Some(j) = rl.gains.iter().position(|&k| k == rl.design_gain) {
        // The label goes on the design pole with the largest imaginary part (in the window).
        let top = (0..rl.branches.len())
            .filter(|&i| rl.branches[i][j].norm() <= 1.5 * r)
            .max_by(|&a, &b| rl.branches[a][j].im.total_cmp(&rl.branches[b][j].im));
        for (i, b) in rl.branches.iter().enumerate() {
            let label = if Some(i) == top {
                format!("G = {} 1/s", rl.design_gain)
            } else {
                String::new()
            };
            p = p.with_marker(
                Marker::new(b[j].re, b[j].im, label)
                    .with_shape(MarkerShape::Square)
                    .with_color(Color::hex(0x1F618D)),
            );
        }
    }
    for c in &rl.crossings {
        if let Some(w) = c.omega_rad_s {
            p = p.with_marker(
                Marker::new(0.0, w, format!("G = {:.4} 1/s, ±{w:.3}j", c.gain_per_s))
                    .with_shape(MarkerShape::Diamond)
                    .with_color(Color::RED),
            );
            p = p.with_marker(
                Marker::new(0.0, -w, "")
                    .with_shape(MarkerShape::Diamond)
                    .with_color(Color::RED),
            );
        }
    }
    p
}
