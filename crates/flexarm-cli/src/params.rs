//! `flexarm params [SCENARIO] [--json]`: the apparatus's parameters and what follows from them.

use crate::load;
use flexarm::plant::{Apparatus, Beam};
use serde::Serialize;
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
}

/// Everything `params` reports about an apparatus (SI units and Hz, names with unit suffixes).
#[derive(Debug, Serialize)]
struct ApparatusParams {
    time_constant_s: f64,
    gain_per_s: f64,
    omega_d_rad_s: f64,
    omega_d_hz: f64,
    zeta_d: f64,
    /// Position-loop poles as `[re, im]` (rad/s).
    servo_poles_rad_s: [[f64; 2]; 2],
    /// Steady lag behind a constant-speed command per unit speed, `1/G` (deg per deg/s = s).
    velocity_lag_deg_per_deg_s: f64,
    mass_kg: f64,
    stiffness_n_per_m: f64,
    zeta_a: f64,
    damping_n_s_per_m: f64,
    omega_a_rad_s: f64,
    omega_a_hz: f64,
    inertia_over_stiffness_s2: f64,
    /// `ω_a/(2ζ_a)`; `null` without damping (infinite).
    lead_corner_rad_s: Option<f64>,
}

/// The beam the arm was derived from.
#[derive(Debug, Serialize)]
struct BeamParams {
    length_m: f64,
    width_m: f64,
    thickness_m: f64,
    youngs_modulus_pa: f64,
    density_kg_per_m3: f64,
    payload_kg: f64,
    second_moment_m4: f64,
    mass_per_length_kg_per_m: f64,
    beam_stiffness_n_per_m: f64,
    bare_omega_1_rad_s: f64,
    bare_omega_1_hz: f64,
    reflected_mass_kg: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    scenario: String,
    #[serde(flatten)]
    plant: ApparatusParams,
    #[serde(skip_serializing_if = "Option::is_none")]
    beam: Option<BeamParams>,
    /// `[arm.beam] modes`: every mode's frequency (Hz, ascending).
    #[serde(skip_serializing_if = "Option::is_none")]
    mode_frequencies_hz: Option<Vec<f64>>,
    /// Every mode's damping ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    mode_damping_ratios: Option<Vec<f64>>,
    /// Every mode's participation factor of the hub's angular acceleration, `Γ_i` of the
    /// mass-normalised mode (√kg·m).
    #[serde(skip_serializing_if = "Option::is_none")]
    mode_participation: Option<Vec<f64>>,
    /// Every mode's share of the quasi-static tip deflection under a constant hub acceleration,
    /// `Γ_i φ_i(L)/ω_i²` over the cantilever's exact deflection (dimensionless).
    #[serde(skip_serializing_if = "Option::is_none")]
    mode_static_tip_share: Option<Vec<f64>>,
    /// Present only when the design model differs from the plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    design_model: Option<ApparatusParams>,
}

fn apparatus_params(a: &Apparatus) -> ApparatusParams {
    let (s, arm) = (&a.servo, &a.arm);
    let p = s.poles();
    let corner = arm.lead_corner_rad_s();
    ApparatusParams {
        time_constant_s: s.time_constant_s(),
        gain_per_s: s.gain_per_s(),
        omega_d_rad_s: s.omega_d_rad_s(),
        omega_d_hz: s.omega_d_rad_s() / (2.0 * PI),
        zeta_d: s.zeta_d(),
        servo_poles_rad_s: [[p[0].re, p[0].im], [p[1].re, p[1].im]],
        velocity_lag_deg_per_deg_s: s.velocity_lag_s(),
        mass_kg: arm.mass_kg(),
        stiffness_n_per_m: arm.stiffness_n_per_m(),
        zeta_a: arm.damping_ratio(),
        damping_n_s_per_m: arm.damping_n_s_per_m(),
        omega_a_rad_s: arm.omega_a_rad_s(),
        omega_a_hz: arm.omega_a_rad_s() / (2.0 * PI),
        inertia_over_stiffness_s2: arm.inertia_over_stiffness_s2(),
        lead_corner_rad_s: corner.is_finite().then_some(corner),
    }
}

fn beam_params(b: &Beam) -> BeamParams {
    BeamParams {
        length_m: b.length_m,
        width_m: b.width_m,
        thickness_m: b.thickness_m,
        youngs_modulus_pa: b.youngs_modulus_pa,
        density_kg_per_m3: b.density_kg_per_m3,
        payload_kg: b.payload_kg,
        second_moment_m4: b.second_moment_m4(),
        mass_per_length_kg_per_m: b.mass_per_length_kg_per_m(),
        beam_stiffness_n_per_m: b.stiffness_n_per_m(),
        bare_omega_1_rad_s: b.bare_omega_1_rad_s(),
        bare_omega_1_hz: b.bare_omega_1_rad_s() / (2.0 * PI),
        reflected_mass_kg: b.reflected_mass_kg(),
    }
}

/// Runs `flexarm params`.
///
/// # Errors
/// An unreadable or invalid scenario.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let s = load::scenario(args.scenario.as_deref())?;
    let modes = s.modal_beam().map(|m| m.modes());
    let per_mode = |f: &dyn Fn(&flexarm::plant::Mode) -> f64| {
        modes.map(|ms| ms.iter().map(f).collect::<Vec<f64>>())
    };
    let exact_static = s.modal_beam().map(|m| {
        // The cantilever under its inertial load per rad/s² (plant::modal's derivation).
        let b = m.section();
        let (l, ei) = (b.length_m, b.flexural_rigidity_n_m2);
        11.0 * b.mass_per_length_kg_per_m * l.powi(5) / (120.0 * ei)
            + b.tip_mass_kg * l.powi(4) / (3.0 * ei)
            + b.tip_inertia_kg_m2 * l * l / (2.0 * ei)
    });
    let report = Report {
        scenario: s.name().to_string(),
        plant: apparatus_params(&s.plant()),
        beam: s.beam().as_ref().map(beam_params),
        mode_frequencies_hz: per_mode(&|m| m.omega_rad_s / (2.0 * PI)),
        mode_damping_ratios: per_mode(&|m| m.damping_ratio),
        mode_participation: per_mode(&|m| m.participation),
        mode_static_tip_share: per_mode(&|m| {
            m.static_tip_m_per_rad_s2 / exact_static.unwrap_or(f64::NAN)
        }),
        design_model: (s.design_model() != s.plant()).then(|| apparatus_params(&s.design_model())),
    };
    if args.json {
        let bytes = crate::io::json_pretty(&report)?;
        crate::console::print(&String::from_utf8_lossy(&bytes))?;
    } else {
        crate::console::print(&table(&report))?;
    }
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
