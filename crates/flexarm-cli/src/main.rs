//! `flexarm` — the command-line tool: scenario files in, tables, CSV, JSON and plots out.
//!
//! Glue only: clap parses the arguments, [`load`] reads and validates a scenario, the library
//! computes, [`io`] writes. One module per subcommand; to add one, write `mysub.rs` with an
//! `Args` struct (clap derive) and `pub fn run(args: &Args) -> anyhow::Result<()>`, then add its
//! `mod` line, its [`Command`] variant and its match arm below.

mod analyze;
mod bode;
mod hardware;
mod io;
mod load;
mod nyquist;
mod params;
mod reproduce;
mod simulate;
mod sweep;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Models, simulates and analyses a servo-driven flexible arm (the paper's apparatus by default).
#[derive(Debug, Parser)]
#[command(name = "flexarm", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Print the apparatus's parameters (the paper's Table) and what follows from them.
    Params(params::Args),
    /// Simulate a scenario; write response.csv, response.svg, response.png and metrics.json.
    Simulate(simulate::Args),
    /// Reproduce the paper's figures and check its claims; write figNN.csv/svg/png, claims.md/json.
    Reproduce(reproduce::Args),
    /// Run a parameter sweep; stream DIR/sweep.csv and plot a metric.
    Sweep(sweep::Args),
    /// What the digital hardware does to the schemes: stability limit and tracking against
    /// sample rate and converter resolution; write stability/tracking/resolution plots.
    Hardware(hardware::Args),
    /// Stability analysis of an arm-tip feedback loop: margins, critical gain, poles, Nyquist.
    Analyze(analyze::Args),
    /// Bode diagram of the open loop's factors and total; write bode.csv/svg/png.
    Bode(bode::Args),
    /// Nyquist diagram of the open loop (and a zoom near −1); write nyquist.csv/svg/png.
    Nyquist(nyquist::Args),
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Params(a) => params::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Hardware(a) => hardware::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Bode(a) => bode::run(a),
        Command::Nyquist(a) => nyquist::run(a),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // clap prints help/version to stdout (exit 0) and usage errors to stderr (exit 2).
        Err(e) => e.exit(),
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", render_error(&e));
            ExitCode::FAILURE
        }
    }
}

/// A scenario error is shown as its rendered diagnostic (source line and caret); anything else
/// as the `anyhow` chain, `outer: inner: …`.
fn render_error(e: &anyhow::Error) -> String {
    for cause in e.chain() {
        if let Some(flexarm::Error::Scenario(s)) = cause.downcast_ref::<flexarm::Error>() {
            return s.rendered().trim_end().to_string();
        }
    }
    format!("error: {e:#}")
}
