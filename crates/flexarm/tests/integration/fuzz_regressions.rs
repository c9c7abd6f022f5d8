//! Regression tests for what the fuzz targets found (`fuzz/README.md`): each input, minimised,
//! run as the CLI runs it. Every one used to panic, hang or report a NaN/∞ without an error;
//! now it is a located parse error, a clear library error, or a finite result. Unit tests
//! beside the fixes check the mechanisms (`lti::expm`, `Poly::roots`, the metrics, …).

use flexarm::scenario::{Scenario, ScenarioError};
use flexarm::Error;
use std::time::{Duration, Instant};

/// Far above what any of these takes once fixed (milliseconds), far below "never returns".
const BUDGET: Duration = Duration::from_secs(20);

fn parse(text: &str) -> Result<Scenario, Error> {
    Scenario::from_toml_str(text, "fuzz.toml")
}

#[track_caller]
fn located(text: &str) -> ScenarioError {
    match parse(text) {
        Err(Error::Scenario(e)) => e,
        other => panic!("expected a located error, got {other:?}"),
    }
}

#[track_caller]
fn assert_at(e: &ScenarioError, key: &str, line: usize, column: usize) {
    assert_eq!(
        (e.key(), e.line(), e.column()),
        (key, line, column),
        "{}",
        e.rendered()
    );
}

/// What `flexarm simulate` and `flexarm analyze` run, with every number checked: `Ok` results
/// are finite, errors are fine, and it all returns within [`BUDGET`].
fn run_like_the_cli(s: &Scenario) -> (Option<Error>, Option<Error>) {
    let start = Instant::now();
    let sim = match &s.hardware() {
        Some(_) => flexarm::run::sampled(s).map(|r| r.response),
        None => flexarm::run::simulate(s).map(flexarm::run::Simulation::into_response),
    };
    let sim_err = match sim {
        Ok(r) => {
            for col in [
                r.command_rad(),
                r.corrected_command_rad(),
                r.servo_rad(),
                r.arm_rad(),
            ] {
                assert!(col.iter().all(|v| v.is_finite()));
            }
            let m = flexarm::run::metrics(&r, s).unwrap();
            for v in [
                m.overshoot_deg,
                m.residual_vibration_deg,
                m.peak_command_deg,
                m.max_tracking_error_deg,
                m.residual_window_start_s,
            ] {
                assert!(v.is_finite(), "{m:?}");
            }
            for v in [m.velocity_lag_deg, m.settling_time_s, m.reach_time_s]
                .into_iter()
                .flatten()
            {
                assert!(v.is_finite(), "{m:?}");
            }
            None
        }
        Err(e) => Some(e),
    };
    let analysis_err = s.feedback().and_then(|fb| {
        let st = flexarm::run::stability(s).unwrap();
        assert!(st.closed_loop_poles.iter().flatten().all(|v| v.is_finite()));
        match flexarm::feedback::TipFeedback::new(s.plant(), fb.clone()).and_then(|l| l.analyze()) {
            Ok(a) => {
                assert!(a.margins.min_phase_deg.is_finite());
                None
            }
            Err(e) => Some(e),
        }
    });
    assert!(start.elapsed() < BUDGET, "took {:?}", start.elapsed());
    (sim_err, analysis_err)
}

/// With backlash, `substep_s = 1e-300` gave `usize::MAX` substeps per tick: `flexarm simulate`
/// never finished.
#[test]
fn subnormal_substep_with_backlash() {
    let text =
        "[simulation]\nduration_s = 0.01\n[hardware]\nbacklash_deg = 0.1\nsubstep_s = 1e-300\n";
    assert_at(&located(text), "hardware.substep_s", 5, 13);
}

/// A run shorter than the spline's acceleration phase reported `velocity_lag_deg = -inf`.
#[test]
fn run_ends_before_the_cruise() {
    let s = parse("[simulation]\nduration_s = 0.2\n").unwrap();
    assert!(matches!(run_like_the_cli(&s), (None, None)));
    let m = flexarm::run::metrics(
        &flexarm::run::simulate(&s)
            .map(flexarm::run::Simulation::into_response)
            .unwrap(),
        &s,
    )
    .unwrap();
    assert_eq!(m.velocity_lag_deg, None);
}

/// `step_s = 1e-300`: a breakpoint's interval index overflowed (`attempt to add with overflow`
/// with debug assertions, a wrapped index without). Fixed in the engine; since issue 11 such a
/// run is also outside the ranges, refused at its key.
#[test]
fn subnormal_step() {
    let e = located("[simulation]\nduration_s = 1e-300\nstep_s = 1e-300\n");
    assert_at(&e, "simulation.duration_s", 2, 14);
    assert!(e.message().contains("(got 1e-300)"), "{}", e.message());
}

/// The libFuzzer crash `crash-4d3f83d…` (Fig. 10's scenario with `gain_per_s = 0.121e308`):
/// the analysis reported `min_phase_deg = inf`. Plant rates are now bounded at parse time (and
/// since issue 11 every value has its range, shown in the shortest form).
#[test]
fn astronomical_servo_gain() {
    let text = "[servo]\ngain_per_s = 0.121e308\n[command]\nprofile = \"ramp\"\n\
                [feedback]\nscheme = \"none\"\n";
    let e = located(text);
    assert_at(&e, "servo.gain_per_s", 2, 14);
    assert!(
        e.message().contains("at most 1e6 (got 1.21e307)"),
        "{}",
        e.message()
    );
    // The other rates of the plant, each at its key.
    assert_at(
        &located("[servo]\ntime_constant_s = 1e-300\n"),
        "servo.time_constant_s",
        2,
        19,
    );
    assert_at(&located("[arm]\nmass_kg = 1e-300\n"), "arm.mass_kg", 2, 11);
    assert_at(
        &located("[arm]\ndamping_ratio = 1e300\n"),
        "arm.damping_ratio",
        2,
        17,
    );
}

/// A 10³⁰⁰ m beam made the arm's mass NaN; the error named `mass_kg`, a key the file does not
/// have. It named the beam's table; since issue 11 the length has a range, and the error is at
/// the key. An arm that valid dimensions cannot make still names the beam, at its table.
#[test]
fn astronomical_beam() {
    let e = located("[arm.beam]\nlength_m = 1e300\n");
    assert_at(&e, "arm.beam.length_m", 2, 12);
    let e = located("[arm.beam]\nlength_m = 1000\nthickness_m = 1e-6\n");
    assert_at(&e, "arm.beam", 1, 1);
    assert!(e.message().contains("beam"), "{}", e.message());
}

/// A quintic over 1e-300 s: the command was NaN from t = 0.
#[test]
fn quintic_over_a_subnormal_duration() {
    let e = located("[command]\nprofile = \"quintic\"\nduration_s = 1e-300\n");
    assert_at(&e, "command.duration_s", 3, 14);
}

/// A velocity-estimator corner of 10³⁰⁰ rad/s: the estimate was NaN from the first tick.
#[test]
fn velocity_corner_above_nyquist() {
    let text = "[feedback]\nscheme = \"double_lead\"\n[hardware]\nvelocity_corner_rad_s = 1e300\n";
    assert_at(&located(text), "hardware.velocity_corner_rad_s", 4, 25);
}

/// `forward_num = [1e300]`: the analysis never returned (nalgebra's balancing of a companion
/// matrix with an overflowing norm), then gave NaN poles; the simulation's matrix exponential
/// never returned either. The poles became finite and what overflows an error; since issue 11
/// the coefficient is outside its range, refused at its key (the compensator's scale check
/// behind it is exercised by `issue11::numerics_are_bounded_past_the_scale_check`).
#[test]
fn astronomical_custom_compensator() {
    let e = located(
        "[feedback]\nscheme = \"custom\"\nforward_num = [1e300]\n[simulation]\nduration_s = 0.01\n",
    );
    assert_at(&e, "feedback.forward_num", 3, 15);
    assert!(e.message().contains("(got 1e300)"), "{}", e.message());
}

/// `forward_den = [0, 1e-300]` (C = 10³⁰⁰/s): the simulation's matrix exponential never
/// returned (a finite but huge non-normal matrix made nalgebra's squaring count overflow).
/// Since issue 11 the coefficient is outside its range, refused at its key.
#[test]
fn subnormal_custom_integrator() {
    let e = located("[feedback]\nscheme = \"custom\"\nforward_den = [0, 1e-300]\n[simulation]\nduration_s = 0.01\n");
    assert_at(&e, "feedback.forward_den", 3, 15);
}

/// A 10³⁰⁰ s run in 10 steps: the command's samples were infinite, returned as a result.
/// Since issue 11 the duration is outside its range, refused at its key.
#[test]
fn astronomical_run() {
    let e = located("[simulation]\nduration_s = 1e300\nstep_s = 1e299\n");
    assert_at(&e, "simulation.duration_s", 2, 14);
}
