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
