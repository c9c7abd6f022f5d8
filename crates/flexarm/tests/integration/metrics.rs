//! Metrics on the paper's scenarios against the independent tool's: tests/data/feedforward/
//! metrics.json, computed by make_reference.py from its own solve_ivp simulation with the
//! definitions of docs/metrics.md.

fn simulate(
    s: &flexarm::scenario::Scenario,
) -> Result<flexarm::response::SimResult, flexarm::Error> {
    flexarm::run::simulate(s).map(flexarm::run::Simulation::into_response)
}

use super::simulation::{case, data_dir, CASES};

/// The trajectories agree to ~1e-6 deg (simulation tests), so the metrics agree to that too;
/// the interpolated times to that over the arm's slope through the band edge.
const DEG_TOLERANCE: f64 = 1e-4;
const TIME_TOLERANCE_S: f64 = 1e-4;

#[test]
fn metrics_match_the_python_fixture() {
    let text = std::fs::read_to_string(data_dir().join("metrics.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = v["cases"].as_object().unwrap();
    assert_eq!(cases.len(), CASES.len());
    for name in CASES {
        let s = case(name);
        let m = flexarm::run::metrics(&simulate(&s).unwrap(), &s).unwrap();
        let ours = serde_json::to_value(m).unwrap();
        let theirs = &cases[name];
        for key in [
            "velocity_lag_deg",
            "overshoot_deg",
            "residual_vibration_deg",
            "peak_command_deg",
            "max_tracking_error_deg",
            "residual_window_start_s",
        ] {
            let (a, b) = (ours[key].as_f64().unwrap(), theirs[key].as_f64().unwrap());
            assert!((a - b).abs() < DEG_TOLERANCE, "{name}.{key}: {a} vs {b}");
        }
        for key in ["settling_time_s", "reach_time_s"] {
            match (ours[key].as_f64(), theirs[key].as_f64()) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() < TIME_TOLERANCE_S, "{name}.{key}: {a} vs {b}")
                }
                (a, b) => panic!("{name}.{key}: {a:?} vs {b:?}"),
            }
        }
    }
}

/// The paper's E_ss = 30/G: a long cruise makes the measured lag approach it.
#[test]
fn velocity_lag_approaches_v_over_g() {
    let deg = flexarm::RAD_PER_DEG;
    // 30 deg/s for 5.75 s: 120 deg/s² for 0.25 s each end.
    let s = case("fig04_spline_none")
        .to_builder()
        .command(
            flexarm::command::Profile::quadratic_spline(180.0 * deg, 6.25, 120.0 * deg).unwrap(),
        )
        .duration_s(8.0)
        .build()
        .unwrap();
    let m = flexarm::run::metrics(&simulate(&s).unwrap(), &s).unwrap();
    let expected = 30.0 / flexarm::paper::GAIN_PER_S;
    let lag = m.velocity_lag_deg.unwrap();
    assert!((lag - expected).abs() < 1e-3, "{lag} vs {expected}");
}

/// The peak servo velocity comes from the simulated state, not from differencing the hub
/// column. With the full correction on the exact plant the arm follows the quintic y_c exactly,
/// so the hub must move as `k x + c ẋ = m ÿ_c + c ẏ_c + k y_c` (the arm's equation solved for
/// x): `ẋ = ẏ_c + (m/k) y⃛_c + (c/k) ÿ_c` up to the lag `1/(1 + (c/k) s)` with c/k = 2.7 ms,
/// whose effect is of order `((c/k) ω)²` — below 10⁻⁴ here. At the middle of the move that is
/// 48.21 − 4.58 = 43.63 deg/s.
#[test]
fn peak_servo_velocity_is_the_hub_motion_the_full_correction_asks_for() {
    let s = flexarm::scenario::Scenario::from_toml_str(
        "[command]\nprofile = \"quintic\"\ndistance_deg = 45.0\nduration_s = 1.75\n\
         [feedforward]\ncorrection = \"full\"\n",
        "q.toml",
    )
    .unwrap();
    let sim = flexarm::run::simulate(&s).unwrap();
    let m = flexarm::run::metrics(sim.response(), &s).unwrap();
    let got = m.peak_servo_velocity_deg_s.unwrap();
    let arm = s.plant().arm;
    let (mk, ck) = (
        arm.mass_kg() / arm.stiffness_n_per_m(),
        2.0 * arm.damping_ratio() / arm.omega_a_rad_s(),
    );
    let p = s.command();
    let expect = (0..=17500)
        .map(|i| {
            let d = p.eval_all(1.75 * i as f64 / 17500.0);
            (d[1] + mk * d[3] + ck * d[2]).abs()
        })
        .fold(0.0, f64::max)
        .to_degrees();
    assert!((got - expect).abs() < 2e-4 * expect, "{got} vs {expect}");
    assert!((got - 43.63).abs() < 0.01, "{got}");
    // The sampled-data run does not carry it.
    let hw = flexarm::scenario::Scenario::from_toml_str(
        "[command]\nprofile = \"quintic\"\n[hardware]\nsample_rate_hz = 1000.0\n",
        "hw.toml",
    )
    .unwrap();
    let sim = flexarm::run::simulate(&hw).unwrap();
    assert_eq!(
        flexarm::run::metrics(sim.response(), &hw)
            .unwrap()
            .peak_servo_velocity_deg_s,
        None
    );
}

/// The peak servo velocity of every engine (the servo loop, both tip-feedback loops — the P-D
/// forward's with output shifts — and the beam in 3 modes) against a check that only a test may
/// make: the largest central difference of the hub column at a 10 µs step.
#[test]
fn peak_servo_velocity_of_every_engine_matches_a_fine_difference() {
    let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for (file, extra) in [
        ("fig06-spline-simple.toml", ""),
        ("fig11-double-lead.toml", ""),
        ("fig13-pd-forward.toml", ""),
        ("fig08-quintic-full.toml", "modes"),
    ] {
        let text = std::fs::read_to_string(examples.join(file)).unwrap();
        let mut s = flexarm::scenario::Scenario::from_toml_str(&text, file).unwrap();
        if extra == "modes" {
            let beam =
                "[arm]\ndamping_ratio = 0.01\n[arm.beam]\nlength_m = 0.743\nwidth_m = 0.0254\n\
                        thickness_m = 0.003175\nyoungs_modulus_pa = 68.9e9\n\
                        density_kg_per_m3 = 2700.0\npayload_kg = 0.56\nmodes = 3\n\
                        [command]\nprofile = \"quintic\"\nduration_s = 1.75\n\
                        [feedforward]\ncorrection = \"full\"\n";
            s = flexarm::scenario::Scenario::from_toml_str(beam, "beam.toml").unwrap();
        }
        s = s.to_builder().step_s(1e-5).build().unwrap();
        let sim = flexarm::run::simulate(&s).unwrap();
        let r = sim.response();
        let got = flexarm::run::metrics(r, &s)
            .unwrap()
            .peak_servo_velocity_deg_s
            .unwrap();
        let x = r.servo_rad();
        let fd = (1..x.len() - 1)
            .map(|k| ((x[k + 1] - x[k - 1]) / 2e-5).abs())
            .fold(0.0, f64::max)
            .to_degrees();
        assert!((got - fd).abs() < 1e-3 * fd, "{file}: {got} vs {fd}");
    }
}
