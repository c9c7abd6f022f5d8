//! `flexarm serve [SCENARIO] [--port 8080] [--bind 127.0.0.1]`: the designer in the browser
//! (the `flexarm-serve` crate), started on the scenario (the paper's Fig. 4 without one).

use crate::load;
use anyhow::Context;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

/// Arguments of `flexarm serve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML) the page starts with; without it, the paper's Fig. 4.
    pub scenario: Option<PathBuf>,
    /// TCP port (0: any free port, printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on: loopback unless given (0.0.0.0 serves every interface).
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
}

/// Runs `flexarm serve` until interrupted.
///
/// # Errors
/// An unreadable or invalid scenario, an address that cannot be bound.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let text = match &args.scenario {
        Some(p) => {
            let text = load::toml_text(p, "scenario file")?;
            // The page's parser has no directory: a scenario naming a command table is refused
            // there, so it is refused here too (located at `command.file`).
            flexarm::scenario::Scenario::from_toml_str(&text, &p.display().to_string())?;
            text
        }
        None => String::new(),
    };
    let limits = flexarm_serve::Limits::default();
    let rt = flexarm_serve::runtime(&limits).context("cannot start the server's threads")?;
    let state = flexarm_serve::AppState::new(limits, text);
    let addr = SocketAddr::new(args.bind, args.port);
    let loopback = args.bind.is_loopback();
    rt.block_on(flexarm_serve::serve(
        addr,
        state,
        |bound| {
            crate::console::eprint_line(&format!(
                "flexarm serve: http://{bound}/ (Ctrl-C stops){}",
                if loopback {
                    ""
                } else {
                    " — listening beyond loopback: anyone who reaches this address can use it"
                }
            ));
        },
        std::future::pending(),
    ))
    .with_context(|| format!("cannot serve on {addr}"))
}
