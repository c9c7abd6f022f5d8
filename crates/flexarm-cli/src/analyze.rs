//! `flexarm analyze SCENARIO [--json]`: the stability analysis of the loop a scenario closes —
//! crossovers and margins, least phase, critical gain, closed-loop poles, Nyquist count; for
//! arm-tip feedback the loop through the tip, for a servo-position scenario (no `[feedback]`)
//! the servo's position loop and the response from command to tip with the correction and
//! shaper.
//!
//! The JSON object is built by [`flexarm::json::scenario_analysis`] (its docs list the keys).

use crate::load;
use anyhow::{anyhow, Context};
use flexarm::freq::{Analysis, OpenLoop};
use flexarm::scenario::Scenario;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `flexarm analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A scenario's arm-tip feedback loop: the lumped arm's, or the loop through the beam's modes
/// (`[arm.beam] modes`).
pub struct AnalysedLoop {
    /// The scheme's name (`double_lead`, …).
    pub scheme: String,
    /// The open loop as labelled factors.
    pub open_loop: OpenLoop,
    /// The number of beam modes the loop runs through (`None`: the lumped arm).
    pub modes: Option<usize>,
}

/// The loop of a scenario with `[feedback]`, analysed (`flexarm::freq::responses` on its
/// open loop gives the curves to plot).
///
/// # Errors
/// No `[feedback]` section, or an analysis error.
pub fn analysis(s: &Scenario) -> anyhow::Result<(AnalysedLoop, Analysis)> {
    let Some(fb) = s.feedback() else {
        return Err(anyhow!(
            "scenario `{}` has no [feedback] section: the stability analysis is for arm-tip \
             feedback (add e.g. [feedback] scheme = \"double_lead\")",
            s.name()
        ));
    };
    let open_loop = flexarm::run::open_loop(s)?;
    let a = flexarm::freq::analyze(&open_loop).context("the frequency analysis failed")?;
    // With `[feedback]`, the loop runs through the beam's modes whenever it has them.
    let modes = s.modal_beam().map(|beam| beam.modes().len());
    let lp = AnalysedLoop {
        scheme: fb.name().into(),
        open_loop,
        modes,
    };
    Ok((lp, a))
}

/// Runs `flexarm analyze`.
///
/// # Errors
/// An unreadable or invalid scenario, no `[feedback]`, or an analysis error.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    if s.feedback().is_none() {
        let a = flexarm::run::analyze_servo_position(&s)
            .context("the servo-position analysis failed")?;
        if args.json {
            let v = flexarm::json::servo_position_analysis(&a);
            crate::outln!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            crate::console::print(&servo_text(s.name(), &a))?;
        }
        return Ok(());
    }
    let (lp, a) = analysis(&s)?;
    // The discrete margins are not computed through the beam's modes.
    let sampled = match lp.modes {
        Some(_) => None,
        None => flexarm::run::analyze_sampled(&s).context("the sampled-loop analysis failed")?,
    };
    if args.json {
        let mut v = flexarm::json::analysis_with_sampled(&lp.scheme, &a, sampled.as_ref())?;
        v["loop"] = "tip_feedback".into();
        if let Some(n) = lp.modes {
            v["modes"] = n.into();
        }
        crate::outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let mut t = text(s.name(), &lp.scheme, &a, &lp.open_loop);
        if let Some(n) = lp.modes {
            t = t.replacen(
                "\nOpen loop L(s)",
                &format!(
                    "\nThrough the beam in {n} mode{}:\nOpen loop L(s)",
                    if n == 1 { "" } else { "s" }
                ),
                1,
            );
        }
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

/// The text report of a servo-position scenario.
pub fn servo_text(name: &str, a: &flexarm::freq::servo_position::ServoPositionAnalysis) -> String {
    let l = &a.position_loop;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{name}\n  servo-position loop (no [feedback]), G = {} 1/s",
        l.gain_per_s
    );
    let _ = writeln!(
        o,
        "\nPosition loop L(s) = (a) servo G/(1 + τ_d s) · (b) integrator 1/s"
    );
    for c in &l.margins.gain_crossovers {
        let _ = writeln!(
            o,
            "  gain crossover ω = {:.6} rad/s   phase margin {:.3} deg",
            c.omega_rad_s, c.phase_margin_deg
        );
    }
    if l.margins.phase_crossovers.is_empty() {
        let _ = writeln!(o, "  no phase crossover: the gain margin is infinite");
    }
    o.push_str(&robustness_text(l));
    let _ = writeln!(o, "\nPoles of servo and arm (Eq. 11):");
    for p in &a.apparatus_poles {
        let _ = writeln!(
            o,
            "  {:>14.6} {:+14.6}j   ω_n {:>12.6} rad/s   ζ {:>9.5}",
            p.re, p.im, p.natural_frequency_rad_s, p.damping_ratio
        );
    }
    let c = &a.command_to_tip;
    let shaped = c.shaper_times_s.len() > 1;
    let _ = writeln!(
        o,
        "\nCommand to tip Y/Y_c = P(s)·C(s){}, correction `{}`{}:",
        if shaped { "·Sh(jω)" } else { "" },
        c.correction,
        if shaped {
            format!(", shaper of {} impulses", c.shaper_times_s.len())
        } else {
            String::new()
        }
    );
    let db = |v: f64| 20.0 * v.log10();
    let _ = writeln!(
        o,
        "  at ω_a = {:.6} rad/s: |Y/Y_c| = {:.6} ({:.3} dB); uncorrected {:.6} ({:.3} dB)",
        c.omega_a_rad_s,
        c.magnitude_at_omega_a,
        db(c.magnitude_at_omega_a),
        c.uncorrected_magnitude_at_omega_a,
        db(c.uncorrected_magnitude_at_omega_a)
    );
    let _ = writeln!(
        o,
        "  peak {:.6} ({:.3} dB) {}{}; uncorrected {:.6} ({:.3} dB) {}",
        c.peak.value,
        db(c.peak.value),
        at_omega(c.peak.omega_rad_s),
        if c.peak_is_exact {
            ""
        } else {
            " (grid-guarded search up to the range's top)"
        },
        c.uncorrected_peak.value,
        db(c.uncorrected_peak.value),
        at_omega(c.uncorrected_peak.omega_rad_s)
    );
    let _ = writeln!(o, "  static gain {:.6}", c.dc_gain);
    o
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
    for (k, t) in d.delay_margins_ticks.iter().zip(&d.delay_margins_s) {
        let _ = writeln!(o, "    delay margin {k:.4} ticks ({:.6} ms)", t * 1e3);
    }
    let _ = writeln!(o, "  phase crossovers ∠L(e^jωT) = −180°:");
    if m.phase_crossovers_rad_s.is_empty() {
        let _ = writeln!(o, "    none");
    }
    for (w, gm) in m.phase_crossovers_rad_s.iter().zip(&m.gain_margins) {
        let _ = writeln!(o, "    ω = {w:>12.6} rad/s   gain margin {gm:>10.5}");
    }
    match (d.sensitivity_peak, d.sensitivity_peak_rad_s) {
        (Some(ms), Some(w)) => {
            let _ = writeln!(
                o,
                "  sensitivity peak Ms = {ms:.6} ({:.3} dB) at {w:.6} rad/s",
                20.0 * ms.log10()
            );
        }
        _ => {
            let _ = writeln!(
                o,
                "  sensitivity peak: a closed-loop pole on the unit circle"
            );
        }
    }
    if let (Some(mt), Some(w)) = (
        d.complementary_sensitivity_peak,
        d.complementary_sensitivity_peak_rad_s,
    ) {
        let _ = writeln!(
            o,
            "  complementary sensitivity peak Mt = {mt:.6} ({:.3} dB) at {w:.6} rad/s",
            20.0 * mt.log10()
        );
    }
    let _ = writeln!(
        o,
        "  closed-loop bandwidth (−3 dB of |T|) {}",
        opt(d.bandwidth_rad_s, "rad/s")
    );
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

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "none".to_string(), |x| format!("{x:.6} {unit}"))
}

/// The human-readable report.
pub fn text(name: &str, scheme: &str, a: &Analysis, ol: &OpenLoop) -> String {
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
        ol.factors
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
    if !a.stable {
        // Margins measure how far a stable loop is from instability; this one is past it.
        let _ = writeln!(
            o,
            "  (the closed loop is unstable: the delay margins, peaks and disk margins below describe L's \
             frequency response, they are not robustness margins)"
        );
    }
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
