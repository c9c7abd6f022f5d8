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
use flexarm_plot::{LinePlot, RootLocusView};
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
/// (titled `title` and `title (whole locus)`); `flexarm report` draws the same. The figure is
/// `flexarm_plot::RootLocusPlot` filled by `flexarm_serve::figures::root_locus_plot`, the one
/// builder the designer's page uses too.
///
/// # Errors
/// A loop whose open loop per unit gain cannot be formed.
pub fn plots(
    title: &str,
    ol: &flexarm::freq::OpenLoop,
) -> anyhow::Result<(RootLocus, LinePlot, LinePlot)> {
    let l1 = ol.per_unit_gain().context("the loop per unit gain")?;
    let rl = root_locus(&l1, ol.gain_per_s);
    let fig = flexarm_serve::figures::root_locus_plot(title, &rl);
    let zoom = fig.to_line_plot(RootLocusView::Slow);
    let full = fig.to_line_plot(RootLocusView::Whole);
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
