//! `flexarm simulate SCENARIO --out DIR`: one exact simulation, its CSV, plots and metrics.

use crate::io::{self, Outputs};
use crate::load;
use anyhow::Context;
use flexarm::scenario::Scenario;
use flexarm::sim::SimResult;
use flexarm::DEG_PER_RAD;
use flexarm_plot::{Band, LinePlot, RefLine, Series, PALETTE};
use std::path::{Path, PathBuf};

/// Arguments of `flexarm simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// The header of `response.csv`.
pub const RESPONSE_HEADER: [&str; 5] = [
    "t_s",
    "command_deg",
    "corrected_command_deg",
    "servo_deg",
    "arm_deg",
];

/// Runs `flexarm simulate`.
///
/// # Errors
/// An unreadable or invalid scenario, a failed simulation, plot or write. Nothing is written
/// unless everything was computed.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(Some(&args.scenario))?;
    // With [hardware]: the sampled-data simulation of the digital controller (helper-hardware).
    let sampled = match s.hardware() {
        Some(_) => Some(flexarm::run::sampled(&s).context("sampled-data simulation failed")?),
        None => None,
    };
    let r = match &sampled {
        Some(x) => x.response.clone(),
        None => flexarm::run::simulate(&s)
            .map(flexarm::run::Simulation::into_response)
            .context("simulation failed")?,
    };
    let m = flexarm::run::metrics(&r, &s).context("computing the metrics failed")?;

    let mut out = Outputs::new();
    match &sampled {
        Some(x) => out.add("response.csv", crate::hardware::sampled_csv(x)?),
        None => out.add("response.csv", response_csv(&r)?),
    }
    let plot = response_plot(&s, &r);
    out.add(
        "response.svg",
        plot.to_svg().context("cannot draw response.svg")?,
    );
    out.add(
        "response.png",
        plot.to_png().context("cannot draw response.png")?,
    );
    out.add("metrics.json", io::json_pretty(&m)?);
    out.commit(&args.out)?;

    crate::outln!("{}", s.name());
    if let Some((t, f)) = sampled.as_ref().and_then(|x| x.first_fault()) {
        crate::outln!("  controller fault at t = {t} s: {f:?} (controlled stop)");
    }
    print_metrics(&m)?;
    crate::outln!("wrote {}", files(&args.out, &out.names()));
    Ok(())
}

fn files(dir: &Path, names: &[&str]) -> String {
    names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * DEG_PER_RAD).collect()
}

/// `response.csv`: time (s) and the four signals (deg), one row per sample.
pub fn response_csv(r: &SimResult) -> anyhow::Result<String> {
    io::csv_columns(
        &RESPONSE_HEADER,
        &[
            r.t_s(),
            &deg(r.command_rad()),
            &deg(r.corrected_command_rad()),
            &deg(r.servo_rad()),
            &deg(r.arm_rad()),
        ],
    )
}

/// The response plot: command, corrected command (when it differs), servo and arm in degrees
/// against time, with the target.
pub fn response_plot(s: &Scenario, r: &SimResult) -> LinePlot {
    let t = r.t_s().to_vec();
    let corrected_differs = r
        .command_rad()
        .iter()
        .zip(r.corrected_command_rad())
        .any(|(a, b)| a != b);
    let target = s.command().distance_rad() * DEG_PER_RAD;
    let band = s.metrics().settling_band_rad * DEG_PER_RAD;
    let mut plot = LinePlot::new(s.name(), "time [s]", "angle [deg]");
    if corrected_differs {
        plot = plot.with_series(
            Series::new(
                format!("corrected command ({})", s.correction().name()),
                t.clone(),
                deg(r.corrected_command_rad()),
            )
            .with_color(PALETTE[4]),
        );
    }
    // The desired command is drawn last, dashed, so that it stays visible where the arm
    // follows it exactly.
    let command_label = if corrected_differs {
        "desired command"
    } else {
        "command"
    };
    // Fixed colours, so that a signal looks the same in every figure.
    plot.with_series(Series::new("servo", t.clone(), deg(r.servo_rad())).with_color(PALETTE[1]))
        .with_series(Series::new("arm tip", t.clone(), deg(r.arm_rad())).with_color(PALETTE[2]))
        .with_series(
            Series::new(command_label, t, deg(r.command_rad()))
                .dashed()
                .with_color(PALETTE[0]),
        )
        .with_band(Band::around(target, band).with_label(format!("settling band ±{band} deg")))
        .with_h_line(RefLine::new(target).with_label(format!("target {target} deg")))
}

fn print_metrics(m: &flexarm::metrics::Metrics) -> anyhow::Result<()> {
    let time = |t: Option<f64>| {
        t.map_or("never (within the run)".to_string(), |t| {
            format!("{t:.4} s")
        })
    };
    crate::outln!(
        "  velocity lag            {}",
        m.velocity_lag_deg.map_or(
            "not measured (no sample in the cruise or at peak speed)".into(),
            |l| format!("{l:.4} deg")
        )
    );
    crate::outln!("  arm overshoot           {:.4} deg", m.overshoot_deg);
    crate::outln!("  reaches the band at     {}", time(m.reach_time_s));
    crate::outln!("  settling time           {}", time(m.settling_time_s));
    crate::outln!(
        "  residual vibration      {:.4} deg (from {:.2} s)",
        m.residual_vibration_deg,
        m.residual_window_start_s
    );
    crate::outln!("  peak command            {:.4} deg", m.peak_command_deg);
    crate::outln!(
        "  max tracking error      {:.4} deg",
        m.max_tracking_error_deg
    );
    Ok(())
}
