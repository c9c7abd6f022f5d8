//! Issue 12 with the digital controller: the sampled-data loop (`[hardware]`) with the beam in
//! N modes — the spillover study of docs/beam.md ("The sampled controller on the beam"), the
//! modal sampled run against the lumped one, exactness of the one-tick map, the refusals.

use flexarm::digital::ModalLoopModel;
use flexarm::run;
use flexarm::scenario::Scenario;

/// The paper's ramp (45 deg in 1.5 s) on the paper's beam and payload (`[arm.beam]` defaults,
/// every modal damping 0.01) with `modes` (`None`: the lumped arm), tip feedback `scheme` and
/// the `[hardware]` lines `hw` at `rate_hz`.
fn on_the_board(modes: Option<usize>, scheme: &str, rate_hz: f64, hw: &str) -> Scenario {
    let beam = modes.map_or(String::new(), |n| format!("[arm.beam]\nmodes = {n}\n"));
    let text = format!(
        "name = \"sampled spillover\"\n\
         [arm]\ndamping_ratio = 0.01\n\
         {beam}\
         [command]\nprofile = \"ramp\"\ndistance_deg = 45.0\nduration_s = 1.5\n\
         [feedback]\n{scheme}\n\
         [simulation]\nduration_s = 5.0\nstep_s = 0.001\n\
         [hardware]\nsample_rate_hz = {rate_hz}\n{hw}"
    );
    Scenario::from_toml_str(&text, "issue12-sampled.toml").unwrap()
}

/// Fig. 11's double lead on the board of examples/hw-fig11-double-lead.toml (12-bit, the
/// integrated accelerometer made leaky).
const DOUBLE_LEAD: (&str, &str) = (
    "scheme = \"double_lead\"\nlead_s = 0.2\n",
    "adc_bits = 12\ndac_bits = 12\nvelocity_estimate = \"leaky\"\nvelocity_corner_rad_s = 0.5\n",
);

/// Fig. 13's P-D forward with P-D² feedback on the 12-bit board of
/// examples/hw-pd-forward-12bit.toml without its noise, backlash and friction (the drive's
/// current limit kept; the jerk through the board's derivative filter, 100 rad/s).
const PD_FORWARD: (&str, &str) = (
    "scheme = \"pd_forward\"\npd_s = 0.2\npd2_s2 = 0.04\n",
    "adc_bits = 12\ndac_bits = 12\nvelocity_limit_deg_s = 120.0\n",
);

/// The pole that decides: the most unstable one (largest |z|) when ρ ≥ 1, else the
/// least-damped oscillatory one; as its s-plane equivalent `ln z / T` (|p| rad/s, ζ = −Re p/|p|),
/// with the open-loop mode nearest |p| in ratio (0: none within a factor 2).
fn deciding_pole(model: &ModalLoopModel) -> (f64, f64, f64, usize) {
    let t = model.lumped.hardware.sample_s();
    let z = model.eigenvalues().unwrap().unwrap();
    let rho = z.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let s: Vec<_> = z
        .iter()
        .filter(|z| z.norm() > 0.0)
        .map(|z| (z.norm(), z.ln() / t))
        .collect();
    let pick = if rho >= 1.0 {
        s.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap().1
    } else {
        s.iter()
            .filter(|(_, p)| p.im.abs() > 1e-9 * p.norm())
            .map(|(_, p)| *p)
            .min_by(|a, b| (-a.re / a.norm()).total_cmp(&(-b.re / b.norm())))
            .unwrap()
    };
    let w = pick.norm();
    let nearest = model
        .beam
        .modes()
        .iter()
        .enumerate()
        .map(|(i, m)| (i + 1, (w / m.omega_rad_s).ln().abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, r)| *r < 2f64.ln())
        .map_or(0, |(i, _)| i);
    (rho, w, -pick.re / w, nearest)
}

/// The sampled spillover table of docs/beam.md: every number there is printed here, and the
/// verdicts asserted (`cargo test -p flexarm --test integration issue12_sampled_spillover --
/// --nocapture`).
#[test]
fn issue12_sampled_spillover() {
    println!("| design | rate (Hz) | N | ρ | stable | deciding pole |p| (rad/s) | its ζ | nearest mode | critical G (1/s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, (scheme, hw)) in [
        ("double lead", DOUBLE_LEAD),
        ("P-D forward + P-D²", PD_FORWARD),
    ] {
        for rate in [5000.0, 1000.0, 200.0, 50.0] {
            for n in [1, 2, 3, 4, 8] {
                let s = on_the_board(Some(n), scheme, rate, hw);
                let model = run::modal_loop_model(&s).unwrap();
                let (rho, w, zeta, nearest) = deciding_pole(&model);
                let st = run::stability(&s).unwrap();
                assert_eq!(st.stable, rho < 1.0);
                println!(
                    "| {name} | {rate} | {n} | {rho:.6} | {} | {w:.2} | {zeta:.4} | {nearest} | {} |",
                    if st.stable { "yes" } else { "**no**" },
                    st.critical_gain_per_s.map_or("—".into(), |k| format!("{k:.4}")),
                );
                // A stable loop is simulated without a non-finite value; an unstable one is
                // an error naming its poles, never a diverging run.
                match run::simulate(&s) {
                    Ok(sim) => {
                        assert!(st.stable);
                        assert!(sim.response().arm_rad().iter().all(|v| v.is_finite()));
                    }
                    Err(e) => {
                        assert!(!st.stable, "{e}");
                        assert!(matches!(e, flexarm::Error::UnstableLoop { .. }), "{e}");
                    }
                }
            }
        }
    }
}
