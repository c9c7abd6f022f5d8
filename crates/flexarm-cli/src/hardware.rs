//! `flexarm hardware SCENARIO --out DIR`: what the digital hardware does to the paper's schemes —
//! the sampled-data stability limit and the tracking metrics against sample rate and A/D
//! resolution. Writes `stability.{csv,svg,png}`, `tracking.{csv,svg,png}`,
//! `resolution-<loop>.{csv,svg,png}` (double lead, P-D forward, a custom loop) and
//! `summary.json` (see docs/hardware.md).

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::digital::{critical_gain, lowest_stable_sample_rate};
use flexarm::feedback::FeedbackScheme;
use flexarm::sampled::{fault_code, DriveMode, HardwareSettings, SampledResult, SampledSimulator};
use flexarm::scenario::Scenario;
use flexarm::DEG_PER_RAD;
use flexarm_plot::{Figure, Heatmap, LinePlot, Marker, RefLine, Scale, Series};
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `flexarm hardware`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); its plant, command and correction are used for every scheme, its
    /// `[hardware]` (or the paper's 12-bit board at 1 kHz) is the board.
    pub scenario: Option<PathBuf>,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// The schemes compared: servo-position feedback and the paper's three tip-feedback loops (and
/// the scenario's own loop if it is a custom one).
fn schemes(s: &Scenario) -> Vec<(String, Option<FeedbackScheme>)> {
    let mut v = vec![
        ("servo-position".to_string(), None),
        ("tip, uncompensated".to_string(), Some(FeedbackScheme::None)),
        (
            "double lead a = 0.2 s".to_string(),
            Some(FeedbackScheme::DoubleLead { lead_s: 0.2 }),
        ),
        (
            "P-D forward + P-D²".to_string(),
            Some(FeedbackScheme::PdForward {
                pd_s: 0.2,
                pd2_s2: 0.04,
            }),
        ),
    ];
    if let Some(fb @ FeedbackScheme::Custom { .. }) = s.feedback() {
        v.push(("custom (scenario)".to_string(), Some(fb.clone())));
    }
    v
}

/// The largest gain the critical-gain scan looks at (1/s).
const MAX_GAIN: f64 = 1e4;

/// The shortest run of the tracking study (s): long enough for the paper's loops to settle, so
/// that what remains at the end is the hardware's doing (quantisation limit cycles, noise).
const MIN_STUDY_S: f64 = 20.0;

/// One colour per scheme, the same in every panel.
fn color(i: usize) -> flexarm_plot::Color {
    flexarm_plot::PALETTE[i % flexarm_plot::PALETTE.len()]
}

/// Log-spaced values from `lo` to `hi`, `n` of them.
fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// The scenario with another arrangement. Tip-feedback runs use the uncorrected command unless
/// the scenario's own loop is tip feedback (the paper's tip-feedback figures use a ramp with no
/// correction; a correction designed for servo-position feedback does not fit them).
fn with_scheme(s: &Scenario, fb: &Option<FeedbackScheme>) -> anyhow::Result<Scenario> {
    Ok(s.to_builder()
        .feedback(fb.clone())
        .hardware(None)
        .duration_s(s.simulation().duration_s.max(MIN_STUDY_S))
        .build()?)
}

/// One tracking run's numbers (deg, s); NaN when the loop is unstable or a fault stopped it.
#[derive(Clone, Copy, Debug, serde::Serialize)]
struct Tracking {
    max_tracking_error_deg: f64,
    residual_vibration_deg: f64,
    settling_time_s: f64,
}

fn tracking(s: &Scenario, hw: &HardwareSettings) -> anyhow::Result<Tracking> {
    let nan = Tracking {
        max_tracking_error_deg: f64::NAN,
        residual_vibration_deg: f64::NAN,
        settling_time_s: f64::NAN,
    };
    if s.loop_model(hw).spectral_radius()? >= 1.0 {
        return Ok(nan);
    }
    let r: SampledResult = SampledSimulator::new(
        &s.controller_spec(),
        &s.plant(),
        s.simulation().duration_s,
        hw,
    )?
    .run();
    if r.first_fault().is_some() {
        return Ok(nan);
    }
    let m = flexarm::run::metrics(&r.response, s)?;
    Ok(Tracking {
        max_tracking_error_deg: m.max_tracking_error_deg,
        residual_vibration_deg: m.residual_vibration_deg,
        settling_time_s: m.settling_time_s.unwrap_or(f64::NAN),
    })
}

/// One scheme's row of `summary.json`.
#[derive(Debug, serde::Serialize)]
struct SchemeSummary {
    scheme: String,
    /// The lowest sample rate (Hz) at the scenario's gain (linear, ideal converters) above which
    /// the loop is stable, scanned over 1 Hz–10 kHz; null for servo-position (no loop is closed
    /// through the controller) and for a loop unstable at every rate.
    lowest_stable_sample_rate_hz: Option<f64>,
    /// The same with a one-tick computation delay.
    lowest_stable_sample_rate_with_delay_hz: Option<f64>,
    /// The smallest destabilising gain (1/s) at the board's rate; null: stable up to 10⁴.
    critical_gain_at_board_rate_per_s: Option<f64>,
    /// The same at 10 kHz.
    critical_gain_at_10khz_per_s: Option<f64>,
    /// Whether the linear loop is stable at the board's rate and the scenario's gain.
    stable_at_board_rate: bool,
}

/// `summary.json`.
#[derive(Debug, serde::Serialize)]
struct Summary {
    scenario: String,
    gain_per_s: f64,
    board_sample_rate_hz: f64,
    board_adc_bits: Option<u32>,
    board_dac_bits: Option<u32>,
    schemes: Vec<SchemeSummary>,
}

/// Runs `flexarm hardware`.
///
/// # Errors
/// An unreadable or invalid scenario, a failed analysis, plot or write; nothing is written then.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(args.scenario.as_deref())?;
    let board = s
        .hardware()
        .cloned()
        .unwrap_or_else(|| HardwareSettings::paper_board(1000.0));
    let gain = s.design_model().servo.gain_per_s();
    let schemes = schemes(&s);
    let rates = logspace(2.0, 5000.0, 61);

    // --- stability -------------------------------------------------------------------------
    let mut stab_rows: Vec<[f64; 4]> = Vec::new();
    let mut gain_plot = LinePlot::new(
        format!("Critical gain of the sampled-data loop (linear, ideal converters; gap: stable to G = {MAX_GAIN})"),
        "sample rate [Hz]",
        "critical gain G_crit [1/s]",
    )
    .with_scales(Scale::Log, Scale::Log)
    .with_h_line(RefLine::new(gain).with_label(format!("G = {gain}")));
    let mut sigma_plot = LinePlot::new(
        "Least-stable closed-loop pole ln|z|max / T (−0.5 1/s: the velocity estimator's own mode)",
        "sample rate [Hz]",
        "decay rate σ [1/s] (< 0: stable)",
    )
    .with_scales(Scale::Log, Scale::Linear)
    .with_y_range(-6.0, 6.0)
    .with_h_line(RefLine::new(0.0).with_label("stability limit"));
    let mut summaries = Vec::new();
    for (i, (name, fb)) in schemes.iter().enumerate() {
        let sc = with_scheme(&s, fb)?;
        let model = sc.loop_model(&board);
        let per_rate: Vec<anyhow::Result<(f64, f64, f64)>> = rates
            .par_iter()
            .map(|&f| {
                let m = model.at_rate(f);
                let sigma = m.decay_rate_per_s()?;
                let gc = if fb.is_some() {
                    critical_gain(&m, MAX_GAIN)?.unwrap_or(f64::NAN)
                } else {
                    f64::NAN
                };
                Ok((f, sigma, gc))
            })
            .collect();
        let mut sig = Vec::new();
        let mut gcs = Vec::new();
        for r in per_rate {
            let (f, sigma, gc) = r?;
            stab_rows.push([i as f64, f, sigma, gc]);
            sig.push(sigma);
            gcs.push(gc);
        }
        sigma_plot = sigma_plot
            .with_series(Series::new(name.clone(), rates.clone(), sig).with_color(color(i)));
        let lowest = if fb.is_some() {
            lowest_stable_sample_rate(&model, 1.0, 10_000.0)?
        } else {
            None
        };
        let mut delayed = board.clone();
        delayed.computation_delay = true;
        let lowest_delay = if fb.is_some() {
            lowest_stable_sample_rate(&sc.loop_model(&delayed), 1.0, 10_000.0)?
        } else {
            None
        };
        if fb.is_some() {
            gain_plot = gain_plot
                .with_series(Series::new(name.clone(), rates.clone(), gcs).with_color(color(i)));
            if let Some(f) = lowest {
                gain_plot = gain_plot.with_marker(Marker::new(f, gain, format!("{f:.1} Hz")));
            }
        }
        summaries.push(SchemeSummary {
            scheme: name.clone(),
            lowest_stable_sample_rate_hz: lowest,
            lowest_stable_sample_rate_with_delay_hz: lowest_delay,
            critical_gain_at_board_rate_per_s: if fb.is_some() {
                critical_gain(&model, MAX_GAIN)?
            } else {
                None
            },
            critical_gain_at_10khz_per_s: if fb.is_some() {
                critical_gain(&model.at_rate(10_000.0), MAX_GAIN)?
            } else {
                None
            },
            stable_at_board_rate: model.spectral_radius()? < 1.0,
        });
    }
    // Stability depends on the plant and each scheme, not on the scenario's command or scheme
    // (the scenario is named in summary.json).
    let stability = Figure::new("Stability of the sampled-data loop, every scheme")
        .with_panel(gain_plot)
        .with_panel(sigma_plot)
        .with_columns(1)
        .with_size(1200, 1300);
    let n = stab_rows.len();
    let col = |j: usize| (0..n).map(|i| stab_rows[i][j]).collect::<Vec<f64>>();
    let stability_csv = io::csv_columns(
        &[
            "scheme_index",
            "sample_rate_hz",
            "decay_rate_per_s",
            "critical_gain_per_s",
        ],
        &[&col(0), &col(1), &col(2), &col(3)],
    )?;

    // --- tracking against sample rate ---------------------------------------------------------
    let t_rates = logspace(3.0, 2000.0, 29);
    let boards: [(&str, Option<u32>); 2] = [("ideal", None), ("12-bit", Some(12))];
    let mut err_plot = LinePlot::new(
        "Largest tracking error |y − y_c|",
        "sample rate [Hz]",
        "max tracking error [deg]",
    )
    .with_scales(Scale::Log, Scale::Log);
    let mut vib_plot = LinePlot::new(
        format!(
            "Residual vibration (last second of a {:.0} s run)",
            s.simulation().duration_s.max(MIN_STUDY_S)
        ),
        "sample rate [Hz]",
        "residual vibration [deg]",
    )
    .with_scales(Scale::Log, Scale::Log);
    let mut track_rows: Vec<[f64; 6]> = Vec::new();
    for (i, (name, fb)) in schemes.iter().enumerate() {
        let sc = with_scheme(&s, fb)?;
        for (bname, bits) in boards {
            let rows: Vec<anyhow::Result<Tracking>> = t_rates
                .par_iter()
                .map(|&f| {
                    let mut hw = board.clone();
                    hw.sample_rate_hz = f;
                    hw.adc_bits = bits;
                    hw.dac_bits = bits;
                    tracking(&sc, &hw)
                })
                .collect();
            let rows: Vec<Tracking> = rows.into_iter().collect::<anyhow::Result<_>>()?;
            for (f, r) in t_rates.iter().zip(&rows) {
                track_rows.push([
                    i as f64,
                    bits.map_or(0.0, f64::from),
                    *f,
                    r.max_tracking_error_deg,
                    r.residual_vibration_deg,
                    r.settling_time_s,
                ]);
            }
            if rows.iter().all(|r| r.max_tracking_error_deg.is_nan()) {
                continue;
            }
            let label = format!("{name}, {bname}");
            let mut a = Series::new(
                label.clone(),
                t_rates.clone(),
                rows.iter().map(|r| r.max_tracking_error_deg).collect(),
            );
            let mut b = Series::new(
                label,
                t_rates.clone(),
                rows.iter().map(|r| r.residual_vibration_deg).collect(),
            );
            a = a.with_color(color(i));
            b = b.with_color(color(i));
            if bits.is_some() {
                a = a.dashed();
                b = b.dashed();
            }
            err_plot = err_plot.with_series(a);
            vib_plot = vib_plot.with_series(b);
        }
    }
    let tracking_fig = Figure::new(
        "Tracking against sample rate (solid: ideal converters, dashed: 12-bit A/D and D/A)",
    )
    .with_panel(err_plot)
    .with_panel(vib_plot)
    .with_columns(1)
    .with_size(1200, 1300);
    let n = track_rows.len();
    let tc = |j: usize| (0..n).map(|i| track_rows[i][j]).collect::<Vec<f64>>();
    let tracking_csv = io::csv_columns(
        &[
            "scheme_index",
            "converter_bits",
            "sample_rate_hz",
            "max_tracking_error_deg",
            "residual_vibration_deg",
            "settling_time_s",
        ],
        &[&tc(0), &tc(1), &tc(2), &tc(3), &tc(4), &tc(5)],
    )?;

    // --- resolution × sample rate, for each compensated tip-feedback loop ---------------------
    let mut maps = Vec::new();
    for (name, fb) in &schemes {
        let Some(fb) = fb else { continue };
        if matches!(fb, FeedbackScheme::None) {
            continue;
        }
        let slug = match fb {
            FeedbackScheme::DoubleLead { .. } => "double-lead",
            FeedbackScheme::PdForward { .. } => "pd-forward",
            _ => "custom",
        };
        let (csv, heat) = resolution_map(&s, &board, name, fb)?;
        maps.push((slug, csv, heat));
    }
    let summary = Summary {
        scenario: s.name().to_string(),
        gain_per_s: gain,
        board_sample_rate_hz: board.sample_rate_hz,
        board_adc_bits: board.adc_bits,
        board_dac_bits: board.dac_bits,
        schemes: summaries,
    };

    let mut out = Outputs::new();
    out.add("stability.csv", stability_csv);
    out.add(
        "stability.svg",
        stability.to_svg().context("cannot draw stability.svg")?,
    );
    out.add(
        "stability.png",
        stability.to_png().context("cannot draw stability.png")?,
    );
    out.add("tracking.csv", tracking_csv);
    out.add(
        "tracking.svg",
        tracking_fig.to_svg().context("cannot draw tracking.svg")?,
    );
    out.add(
        "tracking.png",
        tracking_fig.to_png().context("cannot draw tracking.png")?,
    );
    for (slug, csv, heat) in &maps {
        let f = |ext: &str| format!("resolution-{slug}.{ext}");
        out.add(f("csv"), csv.clone());
        out.add(
            f("svg"),
            heat.to_svg()
                .with_context(|| format!("cannot draw {}", f("svg")))?,
        );
        out.add(
            f("png"),
            heat.to_png()
                .with_context(|| format!("cannot draw {}", f("png")))?,
        );
    }
    out.add("summary.json", io::json_pretty(&summary)?);
    out.commit(&args.out)?;

    crate::outln!("{}", s.name());
    for (i, sch) in summary.schemes.iter().enumerate() {
        let f = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.2} Hz"));
        crate::outln!(
            "  [{i}] {:<24} lowest stable rate {:>10}  (with a 1-tick delay {:>10})  stable at {} Hz: {}",
            sch.scheme,
            f(sch.lowest_stable_sample_rate_hz),
            f(sch.lowest_stable_sample_rate_with_delay_hz),
            board.sample_rate_hz,
            sch.stable_at_board_rate
        );
    }
    crate::outln!("wrote {}", args.out.display());
    Ok(())
}

/// The residual vibration of one loop over sample rate × converter bits (6–16), as CSV and a
/// heat map (log colour scale; NaN where the linear loop is unstable or the watchdog stopped it).
fn resolution_map(
    s: &Scenario,
    board: &HardwareSettings,
    name: &str,
    fb: &FeedbackScheme,
) -> anyhow::Result<(String, Heatmap)> {
    let sc = with_scheme(s, &Some(fb.clone()))?;
    let rates = logspace(3.0, 2000.0, 20);
    let bits: Vec<u32> = (6..=16).collect();
    let cells: Vec<(usize, usize)> = (0..bits.len())
        .flat_map(|i| (0..rates.len()).map(move |j| (i, j)))
        .collect();
    let vals: Vec<anyhow::Result<f64>> = cells
        .par_iter()
        .map(|&(i, j)| {
            let mut hw = board.clone();
            hw.sample_rate_hz = rates[j];
            hw.adc_bits = Some(bits[i]);
            hw.dac_bits = Some(bits[i]);
            Ok(tracking(&sc, &hw)?.residual_vibration_deg)
        })
        .collect();
    let mut z = vec![vec![f64::NAN; rates.len()]; bits.len()];
    let mut rows: Vec<[f64; 3]> = Vec::new();
    for (&(i, j), v) in cells.iter().zip(vals) {
        let v = v?;
        z[i][j] = v;
        rows.push([f64::from(bits[i]), rates[j], v]);
    }
    let mut heat = Heatmap::new(
        format!(
            "{name}: residual vibration (last second of {:.0} s) by sample rate and resolution",
            sc.simulation().duration_s
        ),
        "sample rate [Hz]",
        "A/D and D/A resolution [bits]",
        rates,
        bits.iter().map(|&b| f64::from(b)).collect(),
        z,
    )
    .with_scales(Scale::Log, Scale::Linear)
    .with_colorbar_label("residual vibration [deg] (log scale)")
    .with_nan_label("unstable or stopped");
    heat.z_scale = Scale::Log;
    let n = rows.len();
    let c = |j: usize| (0..n).map(|i| rows[i][j]).collect::<Vec<f64>>();
    let csv = io::csv_columns(
        &["converter_bits", "sample_rate_hz", "residual_vibration_deg"],
        &[&c(0), &c(1), &c(2)],
    )?;
    Ok((csv, heat))
}

/// The header of `response.csv` for a sampled-data run: the continuous columns, then the
/// quantised signals. `drive_command_deg_s` (tip feedback) or `drive_command_deg`
/// (servo-position); `fault` is [`fault_code`].
pub fn sampled_header(drive: DriveMode) -> [&'static str; 11] {
    [
        "t_s",
        "command_deg",
        "corrected_command_deg",
        "servo_deg",
        "arm_deg",
        "motor_deg",
        "tip_measured_deg",
        "accel_measured_deg_s2",
        "velocity_estimate_deg_s",
        match drive {
            DriveMode::Velocity => "drive_command_deg_s",
            DriveMode::Position => "drive_command_deg",
        },
        "fault",
    ]
}

/// `response.csv` of a sampled-data run (angles in deg).
///
/// # Errors
/// Internal column mismatches only.
pub fn sampled_csv(r: &SampledResult) -> anyhow::Result<String> {
    let deg = |v: &[f64]| v.iter().map(|x| x * DEG_PER_RAD).collect::<Vec<f64>>();
    let p = &r.response;
    let faults: Vec<f64> = r.fault.iter().map(|f| fault_code(*f)).collect();
    io::csv_columns(
        &sampled_header(r.drive.unwrap_or(DriveMode::Velocity)),
        &[
            p.t_s(),
            &deg(p.command_rad()),
            &deg(p.corrected_command_rad()),
            &deg(p.servo_rad()),
            &deg(p.arm_rad()),
            &deg(&r.motor_rad),
            &deg(&r.tip_measured_rad),
            &deg(&r.accel_measured_rad_s2),
            &deg(&r.velocity_estimate_rad_s),
            &deg(&r.drive_command),
            &faults,
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_csv_has_the_quantised_columns() {
        let s = Scenario::builder().duration_s(0.1).build().unwrap();
        let r = SampledSimulator::new(
            &s.controller_spec(),
            &s.plant(),
            s.simulation().duration_s,
            &HardwareSettings::paper_board(100.0),
        )
        .unwrap()
        .run();
        let csv = sampled_csv(&r).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap(),
            "t_s,command_deg,corrected_command_deg,servo_deg,arm_deg,motor_deg,tip_measured_deg,\
             accel_measured_deg_s2,velocity_estimate_deg_s,drive_command_deg,fault"
        );
        assert_eq!(lines.count(), 11);
    }
}
