//! `flexarm analyze SCENARIO [--json]`: the stability analysis of an arm-tip feedback loop —
//! crossovers and margins, least phase, critical gain, closed-loop poles, Nyquist count.
//!
//! JSON keys (all angles in degrees, frequencies rad/s, gains 1/s): `scheme`, `gain_per_s`,
//! `stable`, `verdict`, `critical_gain_per_s` (null when stable for every larger gain),
//! `critical_omega_rad_s`, `magnitude_per_unit_gain_at_critical`, `stable_gain_intervals_per_s`,
//! `gain_margins`, `gain_margins_db`, `phase_crossovers_rad_s`, `phase_margins_deg`,
//! `gain_crossovers_rad_s`, `min_phase_deg`, `min_phase_rad_s`, `min_phase_is_stationary`,
//! `imaginary_axis_zeros_rad_s`, `closed_loop_poles` ([re, im]), `closed_loop_pole_details`
//! (with ω_n and ζ), `nyquist` (P, N, Z, verdict) and `verdicts_agree`; robustness
//! ([`flexarm::freq::robustness`]): `delay_margins_s` (one per gain crossover),
//! `min_delay_margin_s` (null = +∞: no gain crossover, `delay_margin_note` says so),
//! `sensitivity_peak` (Ms), `sensitivity_peak_rad_s`, `complementary_sensitivity_peak` (Mt),
//! `complementary_sensitivity_peak_rad_s` (null = the supremum is the limit ω → ∞),
//! `disk_gain_margin` ([Ms/(Ms+1), Ms/(Ms−1)], null upper end = every larger gain),
//! `disk_phase_margin_deg`, `bandwidth_rad_s` (null when T(0) = 0), `resonant_peak_db`,
//! `open_loop` and `closed_loop` (`num`, `den`, ascending powers of s) — all of the continuous
//! design. With `[hardware]`, `sampled` adds the sampled loop the scenario runs
//! ([`flexarm::digital::SampledAnalysis`]): `sample_rate_hz`, `computation_delay`,
//! `spectral_radius`, `stable`, `decay_rate_per_s`, `lowest_stable_sample_rate_hz`,
//! `critical_gain_per_s`, `gain_crossovers_rad_s`, `phase_margins_deg`,
//! `phase_crossovers_rad_s`, `gain_margins`, `delay_margins_ticks` (per gain crossover, fractional).

use crate::load;
use anyhow::{anyhow, Context};
use flexarm::feedback::TipFeedback;
use flexarm::freq::Analysis;
use flexarm::scenario::Scenario;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `flexarm analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file; it must have a `[feedback]` section.
    pub scenario: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The loop of a scenario with `[feedback]`, analysed.
///
/// # Errors
/// No `[feedback]` section, or an analysis error.
pub fn analysis(s: &Scenario) -> anyhow::Result<(TipFeedback, Analysis)> {
    if s.feedback().is_none() {
        return Err(anyhow!(
            "scenario `{}` has no [feedback] section: the stability analysis is for arm-tip \
             feedback (add e.g. [feedback] scheme = \"double_lead\")",
            s.name()
        ));
    }
    let lp = flexarm::run::tip_feedback(s)?;
    let a = lp.analyze().context("the frequency analysis failed")?;
    Ok((lp, a))
}

/// Runs `flexarm analyze`.
///
/// # Errors
/// An unreadable or invalid scenario, no `[feedback]`, or an analysis error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    let (lp, a) = analysis(&s)?;
    let sampled = flexarm::run::analyze_sampled(&s).context("the sampled-loop analysis failed")?;
    if args.json {
        let mut v = json_value(lp.scheme().name(), &a);
        if let Some(d) = &sampled {
            v["sampled"] = serde_json::to_value(d)?;
        }
        crate::outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let mut t = text(s.name(), lp.scheme().name(), &a);
        if let Some(d) = &sampled {
            t = t.replacen(
                "\nOpen loop L(s)",
                "\nContinuous design (the limit of the digital controller as T → 0):\nOpen loop L(s)",
                1,
            );
            t.push_str(&sampled_text(d));
        }
        crate::console::print(&t)?;
    }
    Ok(())
}

/// The sampled loop's section of the text report.
fn sampled_text(d: &flexarm::digital::SampledAnalysis) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\nSampled loop ([hardware]: {} Hz{}; linear, ideal converters):",
        d.sample_rate_hz,
        if d.computation_delay {
            ", one-tick computation delay"
        } else {
            ""
        }
    );
    let m = &d.margins;
    let _ = writeln!(o, "  gain crossovers |L(e^jωT)| = 1:");
    if m.gain_crossovers_rad_s.is_empty() {
        let _ = writeln!(o, "    none");
    }
    for (w, pm) in m.gain_crossovers_rad_s.iter().zip(&m.phase_margins_deg) {
        let _ = writeln!(o, "    ω = {w:>12.6} rad/s   phase margin {pm:>8.3} deg");
    }
    for k in &d.delay_margins_ticks {
        let _ = writeln!(o, "    delay margin {k:.4} ticks");
    }
    let _ = writeln!(o, "  phase crossovers ∠L(e^jωT) = −180°:");
    if m.phase_crossovers_rad_s.is_empty() {
        let _ = writeln!(o, "    none");
    }
    for (w, gm) in m.phase_crossovers_rad_s.iter().zip(&m.gain_margins) {
        let _ = writeln!(o, "    ω = {w:>12.6} rad/s   gain margin {gm:>10.5}");
    }
    let _ = writeln!(
        o,
        "  spectral radius ρ = {:.6} (decay rate {:.4} 1/s): {}",
        d.spectral_radius,
        d.decay_rate_per_s,
        if d.stable { "STABLE" } else { "NOT STABLE" }
    );
    let _ = writeln!(
        o,
        "  lowest stable sample rate {}",
        d.lowest_stable_sample_rate_hz
            .map_or("none up to 10 kHz".to_string(), |f| format!("{f:.3} Hz"))
    );
    let _ = writeln!(
        o,
        "  critical gain at this rate {}",
        opt(d.critical_gain_per_s, "1/s")
    );
    o
}

/// The JSON report (module docs).
pub fn json_value(scheme: &str, a: &Analysis) -> serde_json::Value {
    let m = &a.margins;
    let g = &a.gain_stability;
    let r = &a.robustness;
    serde_json::json!({
        "scheme": scheme,
        "gain_per_s": a.gain_per_s,
        "stable": a.stable,
        "verdict": a.verdict,
        "critical_gain_per_s": g.critical_gain_per_s,
        "critical_omega_rad_s": g.critical_omega_rad_s,
        "magnitude_per_unit_gain_at_critical": g.magnitude_per_unit_gain_at_critical,
        "stable_gain_intervals_per_s": g.stable_intervals.iter()
            .map(|iv| [Some(iv.lo_per_s), iv.hi_per_s]).collect::<Vec<_>>(),
        "gain_margins": m.phase_crossovers.iter().map(|c| c.gain_margin).collect::<Vec<_>>(),
        "gain_margins_db": m.phase_crossovers.iter().map(|c| c.gain_margin_db).collect::<Vec<_>>(),
        "phase_crossovers_rad_s": m.phase_crossovers.iter().map(|c| c.omega_rad_s).collect::<Vec<_>>(),
        "phase_margins_deg": m.gain_crossovers.iter().map(|c| c.phase_margin_deg).collect::<Vec<_>>(),
        "gain_crossovers_rad_s": m.gain_crossovers.iter().map(|c| c.omega_rad_s).collect::<Vec<_>>(),
        "min_phase_deg": m.min_phase_deg,
        "min_phase_rad_s": m.min_phase_rad_s,
        "min_phase_is_stationary": m.min_phase_is_stationary,
        "imaginary_axis_zeros_rad_s": m.axis_zeros_rad_s,
        "imaginary_axis_poles_rad_s": m.axis_poles_rad_s,
        "closed_loop_poles": a.closed_loop_poles.iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
        "closed_loop_pole_details": a.closed_loop_poles,
        "nyquist": {
            "open_loop_rhp_poles": a.nyquist.open_loop_rhp_poles,
            "encirclements_cw": a.nyquist.encirclements_cw,
            "closed_loop_rhp_poles": a.nyquist.closed_loop_rhp_poles,
            "verdict": a.nyquist.verdict,
            "indented_poles": a.nyquist.indented_poles,
            "indented_zeros": a.nyquist.indented_zeros,
        },
        "verdicts_agree": a.verdicts_agree,
        "delay_margins_s": r.delay_margins_s,
        "min_delay_margin_s": r.min_delay_margin_s,
        "delay_margin_note": r.min_delay_margin_s.is_none()
            .then_some("no gain crossover: no delay puts L on -1 (+inf)"),
        "sensitivity_peak": finite(r.sensitivity_peak.value),
        "sensitivity_peak_rad_s": finite(r.sensitivity_peak.omega_rad_s),
        "complementary_sensitivity_peak": finite(r.complementary_sensitivity_peak.value),
        "complementary_sensitivity_peak_rad_s": finite(r.complementary_sensitivity_peak.omega_rad_s),
        "disk_gain_margin": [Some(r.disk_gain_margin.lo), r.disk_gain_margin.hi],
        "disk_phase_margin_deg": r.disk_phase_margin_rad.to_degrees(),
        "bandwidth_rad_s": r.bandwidth_rad_s,
        "resonant_peak_db": finite(r.resonant_peak_db),
        "open_loop": r.open_loop,
        "closed_loop": r.closed_loop,
    })
}

/// `Some(v)` for a finite `v`, else `None` (JSON `null`).
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "none".to_string(), |x| format!("{x:.6} {unit}"))
}

/// The human-readable report.
pub fn text(name: &str, scheme: &str, a: &Analysis) -> String {
    let m = &a.margins;
    let g = &a.gain_stability;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{name}\n  arm-tip feedback, scheme `{scheme}`, loop gain G = {} 1/s",
        a.gain_per_s
    );
    let _ = writeln!(
        o,
        "\nOpen loop L(s) = {}",
        a.factors
            .iter()
            .map(|f| f.label.as_str())
            .collect::<Vec<_>>()
            .join(" · ")
    );
    let _ = writeln!(o, "\nGain crossovers |L| = 1:");
    if m.gain_crossovers.is_empty() {
        let _ = writeln!(o, "  none");
    }
    for c in &m.gain_crossovers {
        let _ = writeln!(
            o,
            "  ω = {:>12.6} rad/s   phase {:>9.3} deg   phase margin {:>8.3} deg",
            c.omega_rad_s, c.phase_deg, c.phase_margin_deg
        );
    }
    let _ = writeln!(o, "Phase crossovers ∠L = −180° (mod 360°):");
    if m.phase_crossovers.is_empty() {
        let _ = writeln!(o, "  none");
    }
    for c in &m.phase_crossovers {
        let _ = writeln!(
            o,
            "  ω = {:>12.6} rad/s   |L| {:>10.5}   gain margin {:>10.5} ({:.2} dB)",
            c.omega_rad_s, c.magnitude, c.gain_margin, c.gain_margin_db
        );
    }
    for w in &m.axis_zeros_rad_s {
        let _ = writeln!(o, "  (L has a zero on the imaginary axis at ±{w:.6}j: L(jω) passes through 0, the phase jumps +180°; not a crossover)");
    }
    let _ = writeln!(
        o,
        "Least phase: {:.3} deg at {:.6} rad/s{}",
        m.min_phase_deg,
        m.min_phase_rad_s,
        if m.min_phase_is_stationary {
            ""
        } else {
            " (end of the analysed range: the phase keeps approaching its asymptote)"
        }
    );
    o.push_str(&robustness_text(a));
    let _ = writeln!(o, "\nStability against the loop gain (from D(s) + K N(s)):");
    if g.stable_intervals.is_empty() {
        let _ = writeln!(o, "  no positive gain is stable");
    }
    for iv in &g.stable_intervals {
        let _ = match iv.hi_per_s {
            Some(h) => writeln!(o, "  stable for {} < K < {h:.6} 1/s", iv.lo_per_s),
            None => writeln!(o, "  stable for every K > {} 1/s", iv.lo_per_s),
        };
    }
    let _ = writeln!(
        o,
        "  critical gain G_L = {}",
        opt(g.critical_gain_per_s, "1/s")
    );
    if let (Some(w), Some(mag)) = (
        g.critical_omega_rad_s,
        g.magnitude_per_unit_gain_at_critical,
    ) {
        let _ = writeln!(o, "    a closed-loop pole crosses the imaginary axis at ±{w:.6}j rad/s, where |L/G| = {mag:.5} (= 1/G_L)");
    }
    let _ = writeln!(o, "\nClosed-loop poles (roots of D + N):");
    for p in &a.closed_loop_poles {
        let _ = writeln!(
            o,
            "  {:>14.6} {:+14.6}j   ω_n {:>12.6} rad/s   ζ {:>9.5}",
            p.re, p.im, p.natural_frequency_rad_s, p.damping_ratio
        );
    }
    let ny = &a.nyquist;
    let _ = writeln!(o, "\nNyquist: P = {} open-loop RHP poles, N = {} clockwise encirclements of −1, Z = N + P = {} (contour indented around {} axis pole(s), {} axis zero(s))",
        ny.open_loop_rhp_poles,
        ny.encirclements_cw.map_or("undefined".into(), |n| n.to_string()),
        ny.closed_loop_rhp_poles.map_or("undefined".into(), |z| z.to_string()),
        ny.indented_poles.len(), ny.indented_zeros.len());
    let _ = writeln!(
        o,
        "\nVerdict: {} (closed-loop poles: {:?}; Nyquist: {:?}{})",
        if a.stable { "STABLE" } else { "NOT STABLE" },
        a.verdict,
        ny.verdict,
        if a.verdicts_agree {
            ", agree"
        } else {
            ", DISAGREE"
        }
    );
    o
}

fn at_omega(w: f64) -> String {
    if w.is_finite() {
        format!("at {w:.6} rad/s")
    } else {
        "as ω → ∞".to_string()
    }
}

/// The robustness section of the text report.
fn robustness_text(a: &Analysis) -> String {
    let r = &a.robustness;
    let mut o = String::new();
    let _ = writeln!(o, "\nRobustness:");
    if r.delay_margins_s.is_empty() {
        let _ = writeln!(o, "  delay margin +∞ (no gain crossover)");
    }
    for (d, c) in r.delay_margins_s.iter().zip(&a.margins.gain_crossovers) {
        let _ = writeln!(
            o,
            "  delay margin {:>12.6} ms at the gain crossover ω = {:.6} rad/s",
            d * 1e3,
            c.omega_rad_s
        );
    }
    if let Some(d) = r.min_delay_margin_s {
        let _ = writeln!(o, "  smallest delay margin {:.6} ms", d * 1e3);
    }
    let (ms, mt) = (&r.sensitivity_peak, &r.complementary_sensitivity_peak);
    let _ = writeln!(
        o,
        "  sensitivity peak Ms = {:.6} ({:.3} dB) {}",
        ms.value,
        20.0 * ms.value.log10(),
        at_omega(ms.omega_rad_s)
    );
    let _ = writeln!(
        o,
        "  complementary sensitivity peak Mt = {:.6} ({:.3} dB) {}",
        mt.value,
        r.resonant_peak_db,
        at_omega(mt.omega_rad_s)
    );
    let _ = writeln!(
        o,
        "  disk margins from Ms: gain [{:.5}, {}], phase ±{:.3} deg",
        r.disk_gain_margin.lo,
        r.disk_gain_margin
            .hi
            .map_or("∞".to_string(), |h| format!("{h:.5}")),
        r.disk_phase_margin_rad.to_degrees()
    );
    let _ = writeln!(
        o,
        "  closed-loop bandwidth (−3 dB from |T(0)| = {:.6}) {}",
        r.closed_loop_dc_gain,
        opt(r.bandwidth_rad_s, "rad/s")
    );
    o
}
