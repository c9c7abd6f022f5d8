//! The accuracy study of docs/identification.md (issue 17): how the identified τ_d, G, ω_a and
//! ζ_a depend on the noise level, the log's length and the excitation, and how the classical
//! log decrement and half-power bandwidth (`flexarm::identify::{log_decrement,
//! half_power_bandwidth}`) do on the same logs. Writes `docs/identification/accuracy.csv` and
//! `accuracy.png`.
//!
//! ```text
//! cargo run --release -p flexarm-cli --example identify_accuracy
//! ```
//!
//! The plant is the paper's apparatus (servo-position feedback, no correction, so that the
//! command excites the arm), logged at 1 ms by flexarm's exact simulation: hub, tip and
//! deflection angles, each with seeded Gaussian noise of a fraction of its peak (as
//! `crates/flexarm/tests/integration/identify.rs`). Each setting is fitted for [`SEEDS`] seeds;
//! the CSV has the RMS and the largest relative error over them. It lives here rather than in
//! `crates/flexarm/examples` because it draws with `flexarm-plot`, which the library does not
//! depend on.

use flexarm::command::Profile;
use flexarm::feedforward::Correction;
use flexarm::identify::{
    half_power_bandwidth, identify, log_decrement, Channel, Log, ModalEstimate, Options,
};
use flexarm::scenario::Scenario;
use flexarm::RAD_PER_DEG;
use flexarm_plot::{Figure, LinePlot, RefLine, Scale, Series, PALETTE};
use std::fmt::Write as _;

/// Seeds per setting.
const SEEDS: u64 = 10;
/// Noise levels (fraction of each channel's peak).
const NOISE: [f64; 4] = [0.001, 0.003, 0.01, 0.03];
/// Log lengths (s); the move takes 1.75 s.
const LENGTHS_S: [f64; 4] = [2.5, 3.5, 5.0, 10.0];
/// The methods and parameters of a row.
const PARAMS: [&str; 4] = ["tau_d", "G", "omega_a", "zeta_a"];

/// The excitations: the paper's 45 deg in 1.75 s.
fn excitation(name: &str) -> Profile {
    let d = 45.0 * RAD_PER_DEG;
    match name {
        "spline" => Profile::quadratic_spline(d, 1.75, 120.0 * RAD_PER_DEG),
        "quintic" => Profile::quintic(d, 1.75),
        "ramp" => Profile::ramp(d, 1.75),
        _ => unreachable!("no excitation {name}"),
    }
    .expect("the paper's motions are valid")
}

/// One log: the scenario's exact run with noise on the hub, tip and deflection (seeded).
fn log_of(s: &Scenario, noise: f64, seed: u64) -> Log {
    Log::synthetic(
        &flexarm::run::simulate(s)
            .expect("simulates")
            .into_response(),
        noise,
        seed,
    )
    .expect("a valid log")
}

/// Relative errors over the seeds of one setting: per method, per parameter (NaN where a
/// method gave nothing).
#[derive(Default)]
struct Errors {
    fit: [Vec<f64>; 4],
    log_decrement: [Vec<f64>; 2],
    half_power: [Vec<f64>; 2],
}

fn run(profile: Profile, duration_s: f64, noise: f64) -> Errors {
    let s = Scenario::builder()
        .name("accuracy")
        .command(profile)
        .correction(Correction::None)
        .duration_s(duration_s)
        .build()
        .expect("a valid scenario");
    let p = s.plant();
    let truth = [
        p.servo.time_constant_s(),
        p.servo.gain_per_s(),
        p.arm.omega_a_rad_s(),
        p.arm.damping_ratio(),
    ];
    let mut e = Errors::default();
    for seed in 0..SEEDS {
        let log = log_of(&s, noise, 1000 + seed);
        let id = identify(&log, Options::default()).expect("fits");
        let got = [
            id.time_constant_s.value,
            id.gain_per_s.value,
            id.omega_a_rad_s.map_or(f64::NAN, |x| x.value),
            id.damping_ratio.map_or(f64::NAN, |x| x.value),
        ];
        for i in 0..4 {
            e.fit[i].push(got[i] / truth[i] - 1.0);
        }
        let d = log.channel(Channel::Deflection).expect("logged");
        let classical = |m: Option<ModalEstimate>| {
            m.map_or([f64::NAN; 2], |m| {
                [
                    m.omega_a_rad_s / truth[2] - 1.0,
                    m.damping_ratio / truth[3] - 1.0,
                ]
            })
        };
        let ld = classical(log_decrement(log.t_s(), log.command_rad(), d));
        let hp = classical(half_power_bandwidth(log.t_s(), log.command_rad(), d));
        for i in 0..2 {
            e.log_decrement[i].push(ld[i]);
            e.half_power[i].push(hp[i]);
        }
    }
    e
}

/// RMS of the relative errors in % (NaN if any is missing).
fn rms_pct(v: &[f64]) -> f64 {
    100.0 * (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The largest |relative error| in % (NaN if any is missing).
fn max_pct(v: &[f64]) -> f64 {
    if v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    100.0 * v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// One study's curves: x values and, per (method, parameter), the RMS error per x.
struct Study {
    x: Vec<f64>,
    curves: Vec<(String, Vec<f64>)>,
}

fn record(csv: &mut String, study: &mut Study, name: &str, setting: &str, x: f64, e: &Errors) {
    study.x.push(x);
    let mut rows: Vec<(String, &[f64])> = PARAMS
        .iter()
        .zip(&e.fit)
        .map(|(p, v)| (format!("fit {p}"), v.as_slice()))
        .collect();
    for (m, v) in [
        ("log decrement", &e.log_decrement),
        ("half-power", &e.half_power),
    ] {
        rows.push((format!("{m} omega_a"), v[0].as_slice()));
        rows.push((format!("{m} zeta_a"), v[1].as_slice()));
    }
    for (label, v) in rows {
        let (rms, max) = (rms_pct(v), max_pct(v));
        let (method, param) = label.rsplit_once(' ').expect("two words");
        writeln!(
            csv,
            "{name},{setting},{method},{param},{rms:.6},{max:.6},{}",
            v.len()
        )
        .expect("a string");
        match study.curves.iter_mut().find(|c| c.0 == label) {
            Some(c) => c.1.push(rms),
            None => study.curves.push((label, vec![rms])),
        }
    }
}

fn panel(title: &str, xlabel: &str, study: &Study, only: &[&str], x_log: bool) -> LinePlot {
    let mut p = LinePlot::new(title, xlabel, "RMS relative error [%]")
        .with_scales(if x_log { Scale::Log } else { Scale::Linear }, Scale::Log);
    for (k, label) in only.iter().enumerate() {
        if let Some((_, y)) = study.curves.iter().find(|c| c.0 == *label) {
            let mut s = Series::new(*label, study.x.clone(), y.clone())
                .with_color(PALETTE[k % PALETTE.len()])
                .with_points();
            if label.starts_with("log") {
                s = s.dashed();
            } else if label.starts_with("half") {
                s = s.dotted();
            }
            p = p.with_series(s);
        }
    }
    p
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut csv =
        String::from("study,setting,method,parameter,rms_error_pct,max_error_pct,seeds\n");
    let spline = excitation("spline");

    let mut noise = Study {
        x: vec![],
        curves: vec![],
    };
    for n in NOISE {
        eprintln!("noise {n}");
        let e = run(spline, 5.0, n);
        record(
            &mut csv,
            &mut noise,
            "noise",
            &format!("{}%", 100.0 * n),
            100.0 * n,
            &e,
        );
    }
    let mut length = Study {
        x: vec![],
        curves: vec![],
    };
    for l in LENGTHS_S {
        eprintln!("length {l}");
        let e = run(spline, l, 0.01);
        record(&mut csv, &mut length, "length", &format!("{l}s"), l, &e);
    }
    let mut exc = Study {
        x: vec![],
        curves: vec![],
    };
    for (k, name) in ["spline", "quintic", "ramp"].iter().enumerate() {
        eprintln!("excitation {name}");
        let e = run(excitation(name), 5.0, 0.01);
        record(&mut csv, &mut exc, "excitation", name, (k + 1) as f64, &e);
    }

    let fit = ["fit tau_d", "fit G", "fit omega_a", "fit zeta_a"];
    let compare = [
        "fit zeta_a",
        "log decrement zeta_a",
        "half-power zeta_a",
        "fit omega_a",
        "log decrement omega_a",
        "half-power omega_a",
    ];
    let fig = Figure::new(format!(
        "Identification accuracy, the paper's apparatus, no correction ({SEEDS} seeds each)"
    ))
    .with_columns(2)
    .with_panel(panel(
        "Fit vs noise (spline, 5 s log)",
        "noise [% of each channel's peak]",
        &noise,
        &fit,
        true,
    ))
    .with_panel(panel(
        "Fit vs log decrement and half-power (spline, 5 s)",
        "noise [% of each channel's peak]",
        &noise,
        &compare,
        true,
    ))
    .with_panel(panel(
        "Fit vs log length (spline, 1 % noise)",
        "log length [s] (the move takes 1.75 s)",
        &length,
        &fit,
        false,
    ))
    .with_panel(
        panel(
            "Fit vs excitation (1 % noise, 5 s log, 45 deg in 1.75 s)",
            "excitation: 1 spline, 2 quintic, 3 ramp",
            &exc,
            &fit,
            false,
        )
        .with_x_range(0.7, 3.3)
        .with_v_line(RefLine::new(1.0).with_label("spline"))
        .with_v_line(RefLine::new(2.0).with_label("quintic"))
        .with_v_line(RefLine::new(3.0).with_label("ramp")),
    )
    .with_size(1600, 1100);

    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/identification");
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("accuracy.csv"), csv)?;
    std::fs::write(dir.join("accuracy.png"), fig.to_png()?)?;
    eprintln!("wrote {}", dir.display());
    Ok(())
}
