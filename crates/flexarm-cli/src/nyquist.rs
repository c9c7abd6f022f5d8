//! `flexarm nyquist SCENARIO --out DIR`: the Nyquist diagram of the open loop with the
//! critical point, the unit circle and arrows in the direction of increasing ω; a second view
//! zoomed near −1 (the lightly damped resonance and the integrator make the full curve large).
//! Writes `DIR/nyquist.csv` (ω, Re L, Im L), `nyquist.svg/png` and `nyquist_zoom.svg/png`.

use crate::analyze::analysis;
use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::freq::{Analysis, Responses};
use flexarm_plot::{NyquistCurve, NyquistPlot};

/// Arguments of `flexarm nyquist`: the same as `flexarm bode`'s (a scenario with `[feedback]`
/// and an output directory).
pub use crate::bode::Args;

/// Runs `flexarm nyquist`.
///
/// # Errors
/// An invalid scenario, no `[feedback]`, an analysis, plot or write error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let (lp, a) = analysis(&s)?;
    let r = flexarm::freq::responses(&lp.open_loop, &a);
    let (full, zoom) = nyquist_plots(&format!("Nyquist diagram — {}", s.name()), &a, &r);
    let mut out = Outputs::new();
    out.add(
        "nyquist.csv",
        io::csv_columns(
            &["omega_rad_s", "re", "im"],
            &[&r.total.omega_rad_s, &r.total.re, &r.total.im],
        )?,
    );
    out.add(
        "nyquist.svg",
        full.to_svg().context("cannot draw nyquist.svg")?,
    );
    out.add(
        "nyquist.png",
        full.to_png().context("cannot draw nyquist.png")?,
    );
    out.add(
        "nyquist_zoom.svg",
        zoom.to_svg().context("cannot draw nyquist_zoom.svg")?,
    );
    out.add(
        "nyquist_zoom.png",
        zoom.to_png().context("cannot draw nyquist_zoom.png")?,
    );
    out.commit(&args.out)?;
    crate::outln!("wrote {} to {}", out.names().join(", "), args.out.display());
    Ok(())
}

/// The full view (limits from the curve above a third of the lowest crossover or
/// characteristic frequency, so the integrator's asymptote does not squash it) and the zoom
/// around −1.
pub fn nyquist_plots(title: &str, a: &Analysis, resp: &Responses) -> (NyquistPlot, NyquistPlot) {
    let ny = &a.nyquist;
    let verdict = format!(
        "P = {}, N = {}, Z = {}",
        ny.open_loop_rhp_poles,
        ny.encirclements_cw.map_or("?".into(), |n| n.to_string()),
        ny.closed_loop_rhp_poles
            .map_or("?".into(), |z| z.to_string()),
    );
    let curve = NyquistCurve::new(
        format!("L(jω), {verdict}"),
        resp.total.re.clone(),
        resp.total.im.clone(),
    );
    let mut base = NyquistPlot::new(title).with_curve(curve);
    // Full-view window.
    let mut w_lo = f64::INFINITY;
    for c in &a.margins.gain_crossovers {
        w_lo = w_lo.min(c.omega_rad_s);
    }
    for c in &a.margins.phase_crossovers {
        if c.omega_rad_s > 0.0 {
            w_lo = w_lo.min(c.omega_rad_s);
        }
    }
    if !w_lo.is_finite() {
        w_lo = resp.total.omega_rad_s[0];
    }
    let w_lo = w_lo / 3.0;
    let mut r: f64 = 2.0;
    for i in 0..resp.total.omega_rad_s.len() {
        if resp.total.omega_rad_s[i] >= w_lo && resp.total.magnitude[i].is_finite() {
            r = r.max(resp.total.re[i].abs()).max(resp.total.im[i].abs());
        }
    }
    let r = 1.1 * r;
    base = base.with_limits((-r, r), (-r, r));
    let zoom = base.zoom_critical(2.5);
    (base, zoom)
}
