//! `flexarm params [SCENARIO] [--json]`: the apparatus's parameters and what follows from them.

use crate::load;
use flexarm::json::{ApparatusParams, Report};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `flexarm params`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); without it, the paper's Table.
    pub scenario: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// List the scenario's keys instead (key, value, unit, default or set, what it is), from
    /// the library's one key table (`Scenario::keys`); with `--json`, an array of objects.
    #[arg(long)]
    pub keys: bool,
}

/// Runs `flexarm params`.
///
/// # Errors
/// An unreadable or invalid scenario.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(args.scenario.as_deref())?;
    if args.keys {
        return print_keys(&s, args.json);
    }
    let report = flexarm::json::params(&s);
    if args.json {
        let bytes = crate::io::json_pretty(&report)?;
        crate::console::print(&String::from_utf8_lossy(&bytes))?;
    } else {
        crate::console::print(&table(&report))?;
    }
    Ok(())
}

/// `--keys`: the scenario's keys as a table or a JSON array.
fn print_keys(s: &flexarm::Scenario, json: bool) -> anyhow::Result<()> {
    use flexarm::scenario::{KeyValue, Origin};
    let keys = s.keys();
    let origin = |o: Origin| match o {
        Origin::Default => "default",
        Origin::Set => "set",
    };
    if json {
        let rows: Vec<serde_json::Value> = keys
            .iter()
            .map(|k| {
                let value = match &k.value {
                    KeyValue::Number(x) => serde_json::json!(x),
                    KeyValue::Text(t) => serde_json::json!(t),
                };
                serde_json::json!({
                    "key": k.key, "value": value, "unit": k.unit,
                    "origin": origin(k.origin), "doc": k.doc,
                })
            })
            .collect();
        let bytes = crate::io::json_pretty(&rows)?;
        crate::console::print(&String::from_utf8_lossy(&bytes))?;
        return Ok(());
    }
    let width = keys.iter().map(|k| k.key.len()).max().unwrap_or(0);
    let mut out = String::new();
    for k in &keys {
        let value = format!("{} {}", k.value, k.unit);
        let _ = writeln!(
            out,
            "{:width$}  {:<22} {:<8} {}",
            k.key,
            value.trim_end(),
            origin(k.origin),
            k.doc
        );
    }
    crate::console::print(&out)?;
    Ok(())
}

fn pole(p: [f64; 2]) -> String {
    if p[1] == 0.0 {
        format!("{:.2}", p[0])
    } else {
        format!(
            "{:.2} {} {:.2}j",
            p[0],
            if p[1] < 0.0 { '-' } else { '+' },
            p[1].abs()
        )
    }
}

fn apparatus_table(out: &mut String, p: &ApparatusParams) {
    let _ = writeln!(out, "  Servo (velocity drive in a position loop, Eqs. 1-4)");
    let _ = writeln!(
        out,
        "    drive time constant   tau_d = {:.6} s",
        p.time_constant_s
    );
    let _ = writeln!(
        out,
        "    overall gain          G     = {:.4} 1/s",
        p.gain_per_s
    );
    let _ = writeln!(
        out,
        "    natural frequency     w_d   = {:.3} rad/s = {:.3} Hz",
        p.omega_d_rad_s, p.omega_d_hz
    );
    let _ = writeln!(out, "    damping ratio         z_d   = {:.3}", p.zeta_d);
    let _ = writeln!(
        out,
        "    position-loop poles         = {}, {} rad/s",
        pole(p.servo_poles_rad_s[0]),
        pole(p.servo_poles_rad_s[1])
    );
    let _ = writeln!(
        out,
        "    velocity lag          1/G   = {:.4} deg per deg/s ({:.2} deg at 30 deg/s)",
        p.velocity_lag_deg_per_deg_s,
        30.0 * p.velocity_lag_deg_per_deg_s
    );
    let _ = writeln!(out, "  Arm (first mode, Eqs. 9-10)");
    let _ = writeln!(out, "    mass                  m     = {:.4} kg", p.mass_kg);
    let _ = writeln!(
        out,
        "    stiffness             k     = {:.3} N/m",
        p.stiffness_n_per_m
    );
    let _ = writeln!(out, "    damping ratio         z_a   = {:.4}", p.zeta_a);
    let _ = writeln!(
        out,
        "    damping               c     = {:.5} N s/m",
        p.damping_n_s_per_m
    );
    let _ = writeln!(
        out,
        "    natural frequency     w_a   = {:.3} rad/s = {:.3} Hz",
        p.omega_a_rad_s, p.omega_a_hz
    );
    let _ = writeln!(
        out,
        "    m/k = 1/w_a^2               = {:.5} s^2",
        p.inertia_over_stiffness_s2
    );
    match p.lead_corner_rad_s {
        Some(c) => {
            let _ = writeln!(out, "    lead corner   w_a/(2 z_a)   = {c:.1} rad/s");
        }
        None => {
            let _ = writeln!(
                out,
                "    lead corner   w_a/(2 z_a)   = infinite (no damping)"
            );
        }
    }
}

fn table(r: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{}", r.scenario);
    let _ = writeln!(out, "Plant");
    apparatus_table(&mut out, &r.plant);
    if let Some(b) = &r.beam {
        let _ = writeln!(out, "  Beam (clamped-free, Eqs. 6-8)");
        let _ = writeln!(
            out,
            "    L = {} m, b = {} m, h = {} m, E = {:.4e} Pa, rho = {} kg/m^3, payload M = {} kg",
            b.length_m,
            b.width_m,
            b.thickness_m,
            b.youngs_modulus_pa,
            b.density_kg_per_m3,
            b.payload_kg
        );
        let _ = writeln!(
            out,
            "    second moment         I     = {:.4e} m^4",
            b.second_moment_m4
        );
        let _ = writeln!(
            out,
            "    tip stiffness 3EI/L^3 k     = {:.3} N/m",
            b.beam_stiffness_n_per_m
        );
        let _ = writeln!(
            out,
            "    bare-beam first mode  w_1   = {:.3} rad/s = {:.3} Hz",
            b.bare_omega_1_rad_s, b.bare_omega_1_hz
        );
        let _ = writeln!(
            out,
            "    reflected mass k/w_1^2 m_r  = {:.4} kg",
            b.reflected_mass_kg
        );
    }
    if let (Some(f), Some(z), Some(g), Some(share)) = (
        &r.mode_frequencies_hz,
        &r.mode_damping_ratios,
        &r.mode_participation,
        &r.mode_static_tip_share,
    ) {
        let _ = writeln!(
            out,
            "  Beam modes (Euler-Bernoulli, tip mass; simulated instead of the first mode above)"
        );
        let _ = writeln!(
            out,
            "    mode  frequency (rad/s)  (Hz)      damping  participation  static tip share"
        );
        for (i, (((f, z), g), sh)) in f.iter().zip(z).zip(g).zip(share).enumerate() {
            let _ = writeln!(
                out,
                "    {:>4}  {:>17.3}  {:>8.3}  {:>7.4}  {:>13.5}  {:>16.3e}",
                i + 1,
                2.0 * PI * f,
                f,
                z,
                g,
                sh
            );
        }
    }
    if let Some(d) = &r.design_model {
        let _ = writeln!(out, "Design model (what the correction assumes)");
        apparatus_table(&mut out, d);
    }
    out
}
