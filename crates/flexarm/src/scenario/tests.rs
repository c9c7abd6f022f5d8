//! Unit tests of the scenario parser: every error class is located (key, line, column), and
//! valid files give the values they say.

use super::*;
use crate::Error;
use proptest::prelude::*;

fn parse(text: &str) -> Result<Scenario, Error> {
    Scenario::from_toml_str(text, "test.toml")
}

/// The scenario error of `text`, which must be invalid.
fn err(text: &str) -> ScenarioError {
    match parse(text) {
        Err(Error::Scenario(e)) => e,
        Err(other) => panic!("expected a scenario error, got {other:?}"),
        Ok(_) => panic!("expected an error for:\n{text}"),
    }
}

/// Asserts the error's key, line and column, that its message names the key's last part, and
/// that the rendered diagnostic shows the location.
#[track_caller]
fn assert_at(e: &ScenarioError, key: &str, line: usize, column: usize) {
    assert_eq!(
        (e.key(), e.line(), e.column()),
        (key, line, column),
        "{}",
        e.rendered()
    );
    let last = key.rsplit('.').next().unwrap_or(key);
    assert!(
        e.message().contains(last),
        "message does not name `{last}`: {}",
        e.message()
    );
    assert!(
        e.rendered().contains(&format!("test.toml:{line}:{column}")),
        "{}",
        e.rendered()
    );
    assert!(e.rendered().contains('^'), "{}", e.rendered());
}

const DEG: f64 = crate::RAD_PER_DEG;

#[test]
fn empty_text_is_the_paper_default() {
    let s = Scenario::from_toml_str("", "").unwrap();
    assert_eq!(s, Scenario::paper_default());
}

#[test]
fn the_issue_example_parses_to_the_paper_default() {
    let text = r#"
name = "Quadratic spline, no correction (Fig. 4)"
[servo]
time_constant_s = 0.005
gain_per_s = 3.40
[arm]
mass_kg = 0.60
stiffness_n_per_m = 33.0
damping_ratio = 0.01
[command]
profile = "quadratic_spline"
distance_deg = 45.0
duration_s = 1.75
acceleration_deg_s2 = 120.0
[feedforward]
correction = "none"
[simulation]
duration_s = 5.0
step_s = 0.001
[metrics]
settling_band_deg = 0.5
"#;
    assert_eq!(parse(text).unwrap(), Scenario::paper_default());
}

#[test]
fn degrees_are_converted_and_integers_accepted() {
    let s = parse("[command]\nprofile = \"ramp\"\ndistance_deg = 90\nduration_s = 2\n[metrics]\nsettling_band_deg = 1").unwrap();
    assert!((s.command.distance_rad() - 90.0 * DEG).abs() < 1e-15);
    assert_eq!(s.command.duration_s(), 2.0);
    assert_eq!(s.command.kind(), crate::command::ProfileKind::Ramp);
    assert!((s.metrics.settling_band_rad - DEG).abs() < 1e-15);
}

#[test]
fn every_profile_parses() {
    for (name, kind) in [
        (
            "quadratic_spline",
            crate::command::ProfileKind::QuadraticSpline,
        ),
        ("quintic", crate::command::ProfileKind::Quintic),
        ("septic", crate::command::ProfileKind::Septic),
        ("ramp", crate::command::ProfileKind::Ramp),
        ("step", crate::command::ProfileKind::Step),
    ] {
        let s = parse(&format!("[command]\nprofile = \"{name}\"")).unwrap();
        assert_eq!(s.command.kind(), kind);
    }
}

#[test]
fn name_defaults_to_the_file_stem() {
    let s = Scenario::from_toml_str("[feedforward]\ncorrection = \"simple\"", "dir/my-run.toml")
        .unwrap();
    assert_eq!(s.name, "my-run");
    assert_eq!(s.correction, crate::feedforward::Correction::Simple);
}

#[test]
fn beam_form_gives_the_tables_arm() {
    let text = "[arm]\ndamping_ratio = 0.02\n[arm.beam]\nlength_m = 0.743\nwidth_m = 0.0254\nthickness_m = 0.003175\nyoungs_modulus_pa = 68.9e9\ndensity_kg_per_m3 = 2700.0\npayload_kg = 0.56\n";
    let s = parse(text).unwrap();
    let b = s.beam.expect("beam kept");
    assert_eq!(b, crate::paper::beam());
    let a = s.plant.arm;
    assert!((a.stiffness_n_per_m() - 33.0).abs() / 33.0 < 0.05);
    assert!((a.mass_kg() - 0.60).abs() < 0.01);
    assert_eq!(a.damping_ratio(), 0.02);
    // The design model defaults to the plant.
    assert_eq!(s.design_model, s.plant);
}

/// Issue 17: the modal form `[arm] natural_frequency_hz`, `damping_ratio`, optional `mass_kg`.
#[test]
fn modal_arm_form_parses() {
    let s = parse("[arm]\nnatural_frequency_hz = 2.5\ndamping_ratio = 0.03\n").unwrap();
    let a = s.plant.arm;
    let w = 2.0 * std::f64::consts::PI * 2.5;
    assert!((a.omega_a_rad_s() / w - 1.0).abs() < 1e-15);
    assert_eq!(a.damping_ratio(), 0.03);
    // `mass_kg` defaults to the paper's 0.60 kg.
    assert_eq!(a.mass_kg(), 0.60);
    assert!((a.stiffness_n_per_m() / (0.60 * w * w) - 1.0).abs() < 1e-15);
    let heavy = parse("[arm]\nmass_kg = 2\nnatural_frequency_hz = 2.5\n").unwrap();
    assert_eq!(heavy.plant.arm.mass_kg(), 2.0);
    assert!((heavy.plant.arm.omega_a_rad_s() / w - 1.0).abs() < 1e-15);
    // Also under [design_model.arm] (the mass defaults to the plant's there).
    let d = parse("[design_model.arm]\nnatural_frequency_hz = 1\n").unwrap();
    assert!(
        (d.design_model.arm.omega_a_rad_s() / (2.0 * std::f64::consts::PI) - 1.0).abs() < 1e-15
    );
    assert_eq!(d.plant, Scenario::paper_default().plant);
}

/// The modal form and the stiffness form of the same arm give the same apparatus (1e-12).
#[test]
fn modal_arm_form_equals_the_stiffness_form() {
    for (m, k, z) in [
        (0.60, 33.0, 0.01),
        (2.0, 19.7392088, 0.005),
        (0.6, 213.18, 0.03),
    ] {
        let f = f64::sqrt(k / m) / (2.0 * std::f64::consts::PI);
        let modal = parse(&format!(
            "[arm]\nmass_kg = {m}\nnatural_frequency_hz = {f:e}\ndamping_ratio = {z}\n"
        ))
        .unwrap();
        let stiff = parse(&format!(
            "[arm]\nmass_kg = {m}\nstiffness_n_per_m = {k}\ndamping_ratio = {z}\n"
        ))
        .unwrap();
        let (a, b) = (modal.plant, stiff.plant);
        assert_eq!(a.servo, b.servo);
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        assert_eq!(a.arm.mass_kg(), b.arm.mass_kg());
        assert_eq!(a.arm.damping_ratio(), b.arm.damping_ratio());
        assert!(rel(a.arm.stiffness_n_per_m(), b.arm.stiffness_n_per_m()) < 1e-12);
        assert!(rel(a.arm.omega_a_rad_s(), b.arm.omega_a_rad_s()) < 1e-12);
        assert!(rel(a.arm.damping_n_s_per_m(), b.arm.damping_n_s_per_m()) < 1e-12);
    }
}

/// Both `natural_frequency_hz` and `stiffness_n_per_m`: one error, at the second of the two;
/// with a beam, at the frequency; out of range, at the frequency.
#[test]
fn modal_arm_form_conflicts_are_located() {
    assert_at(
        &err("[arm]\nnatural_frequency_hz = 1.2\nstiffness_n_per_m = 33\n"),
        "arm.stiffness_n_per_m",
        3,
        1,
    );
    assert_at(
        &err("[arm]\nstiffness_n_per_m = 33\nmass_kg = 1\nnatural_frequency_hz = 1.2\n"),
        "arm.natural_frequency_hz",
        4,
        1,
    );
    assert_at(
        &err("[design_model.arm]\nstiffness_n_per_m = 33\nnatural_frequency_hz = 1.2\n"),
        "design_model.arm.natural_frequency_hz",
        3,
        1,
    );
    assert_at(
        &err("[arm]\nnatural_frequency_hz = 1.2\n[arm.beam]\nlength_m = 0.7\n"),
        "arm.natural_frequency_hz",
        2,
        1,
    );
    assert_at(
        &err("[arm]\nnatural_frequency_hz = 2e6\n"),
        "arm.natural_frequency_hz",
        2,
        24,
    );
    assert_at(
        &err("[arm]\nnatural_frequency_hz = 0\n"),
        "arm.natural_frequency_hz",
        2,
        24,
    );
    // k = m·(2πf)² beyond its range: at the frequency, naming k.
    let e = err("[arm]\nmass_kg = 1e4\nnatural_frequency_hz = 1e3\n");
    assert_at(&e, "arm.natural_frequency_hz", 3, 24);
    assert!(e.message().contains("k = m"), "{}", e.message());
}

#[test]
fn servo_internals() {
    let text = "[servo]\nmotor_time_constant_s = 0.05\namplifier_gain = 10\nmotor_gain_rad_per_v_s = 3\ntacho_v_s_per_rad = 0.3\nposition_gain_v_per_rad = 2\ntransmission_ratio = 0.01\n";
    let s = parse(text).unwrap();
    // 1 + K_a K_m H = 10: τ_d = 0.005 s, G = K_p K_d r = 2·3·0.01.
    assert!((s.plant.servo.time_constant_s() - 0.005).abs() < 1e-15);
    assert!((s.plant.servo.gain_per_s() - 0.06).abs() < 1e-15);
}

#[test]
fn design_model_overrides_only_what_it_names() {
    let s =
        parse("[design_model.arm]\nmass_kg = 0.5\n[design_model.servo]\ngain_per_s = 2.0").unwrap();
    assert_eq!(s.plant, crate::paper::apparatus());
    assert_eq!(s.design_model.arm.mass_kg(), 0.5);
    assert_eq!(s.design_model.arm.stiffness_n_per_m(), 33.0);
    assert_eq!(s.design_model.servo.gain_per_s(), 2.0);
    assert_eq!(s.design_model.servo.time_constant_s(), 0.005);
}

#[test]
fn feedback_schemes_and_defaults() {
    assert_eq!(parse("").unwrap().feedback, None);
    assert_eq!(
        parse("[feedback]\nscheme = \"none\"").unwrap().feedback,
        Some(FeedbackScheme::None)
    );
    assert_eq!(
        parse("[feedback]\nscheme = \"double_lead\"")
            .unwrap()
            .feedback,
        Some(FeedbackScheme::DoubleLead { lead_s: 0.2 })
    );
    assert_eq!(
        parse("[feedback]\nscheme = \"pd_forward\"\npd2_s2 = 0.05")
            .unwrap()
            .feedback,
        Some(FeedbackScheme::PdForward {
            pd_s: 0.2,
            pd2_s2: 0.05
        })
    );
    let s = parse(
        "[feedback]\nscheme = \"custom\"\nforward_num = [1, 0.2]\nfeedback_num = [1.0, 0.4, 0.04]",
    )
    .unwrap();
    let Some(FeedbackScheme::Custom { forward, feedback }) = s.feedback else {
        panic!("custom expected")
    };
    assert_eq!(forward.num().coeffs(), &[1.0, 0.2]);
    assert_eq!(forward.den().coeffs(), &[1.0]);
    assert_eq!(feedback.num().coeffs(), &[1.0, 0.4, 0.04]);
}

// ---- error classes -------------------------------------------------------------------------

#[test]
fn syntax_error_is_located() {
    let e = err("[arm]\nmass_kg = \n");
    assert_eq!((e.key(), e.line()), ("", 2), "{}", e.rendered());
    assert!(e.message().contains("invalid TOML"), "{}", e.message());
    let e = err("[arm]\nmass_kg = 1\nmass_kg = 2\n");
    assert_eq!((e.line(), e.column()), (3, 1), "{}", e.rendered());
    assert!(e.message().contains("duplicate key"));
}

#[test]
fn non_positive_values() {
    assert_at(&err("[arm]\nmass_kg = -0.6\n"), "arm.mass_kg", 2, 11);
    assert_at(
        &err("[arm]\nstiffness_n_per_m = 0\n"),
        "arm.stiffness_n_per_m",
        2,
        21,
    );
    assert_at(
        &err("[servo]\ntime_constant_s = -0.005\n"),
        "servo.time_constant_s",
        2,
        19,
    );
    assert_at(
        &err("[servo]\ngain_per_s = 0.0\n"),
        "servo.gain_per_s",
        2,
        14,
    );
    assert_at(
        &err("[command]\nduration_s = 0\n"),
        "command.duration_s",
        2,
        14,
    );
    assert_at(
        &err("[simulation]\nduration_s = -5\n"),
        "simulation.duration_s",
        2,
        14,
    );
    assert_at(
        &err("[simulation]\nstep_s = 0\n"),
        "simulation.step_s",
        2,
        10,
    );
    assert_at(
        &err("[metrics]\nsettling_band_deg = 0\n"),
        "metrics.settling_band_deg",
        2,
        21,
    );
    assert_at(
        &err("[arm.beam]\nlength_m = 0\n"),
        "arm.beam.length_m",
        2,
        12,
    );
    assert_at(
        &err("[design_model.arm]\nmass_kg = -1\n"),
        "design_model.arm.mass_kg",
        2,
        11,
    );
    let e = err("[arm]\nmass_kg = -0.6\n");
    assert!(e.message().contains("must be positive"), "{}", e.message());
}

#[test]
fn negative_damping_ratio() {
    let e = err("[arm]\nmass_kg = 0.6\ndamping_ratio = -0.01\n");
    assert_at(&e, "arm.damping_ratio", 3, 17);
    assert!(e.message().contains("must not be negative"));
    // Zero damping is allowed.
    assert_eq!(
        parse("[arm]\ndamping_ratio = 0")
            .unwrap()
            .plant
            .arm
            .damping_ratio(),
        0.0
    );
}

#[test]
fn nan_and_infinity() {
    for lit in ["nan", "inf", "-inf", "+nan"] {
        let e = err(&format!("[servo]\ngain_per_s = {lit}\n"));
        assert_at(&e, "servo.gain_per_s", 2, 14);
        assert!(e.message().contains("finite"), "{}", e.message());
    }
    assert_at(
        &err("[command]\ndistance_deg = nan\n"),
        "command.distance_deg",
        2,
        16,
    );
    assert_at(
        &err("[arm]\n[arm.beam]\npayload_kg = inf\n"),
        "arm.beam.payload_kg",
        3,
        14,
    );
}

#[test]
fn wrong_types() {
    let e = err("[arm]\nmass_kg = \"0.6\"\n");
    assert_at(&e, "arm.mass_kg", 2, 11);
    assert!(e.message().contains("must be a number, found a string"));
    assert!(e.help().unwrap().contains("without quotes"));
    assert_at(&err("[arm]\nmass_kg = true\n"), "arm.mass_kg", 2, 11);
    assert_at(&err("[arm]\nmass_kg = [1]\n"), "arm.mass_kg", 2, 11);
    assert_at(&err("name = 4\n"), "name", 1, 8);
    assert_at(&err("servo = 4\n"), "servo", 1, 9);
    assert_at(&err("[command]\nprofile = 3\n"), "command.profile", 2, 11);
    let e = err("[[servo]]\ngain_per_s = 1\n");
    assert_eq!(e.key(), "servo", "{}", e.rendered());
    let e = err("[feedback]\nscheme = \"custom\"\nforward_num = 1\n");
    assert_at(&e, "feedback.forward_num", 3, 15);
    let e = err("[feedback]\nscheme = \"custom\"\nforward_num = [1, \"x\"]\n");
    assert_at(&e, "feedback.forward_num[1]", 3, 19);
}

#[test]
fn unknown_keys_with_suggestions() {
    let e = err("[arm]\nmas_kg = 0.6\n");
    assert_at(&e, "arm.mas_kg", 2, 1);
    assert_eq!(e.help(), Some("did you mean `mass_kg`?"));
    let e = err("[simulation]\nduration = 5\n");
    assert_eq!(e.help(), Some("did you mean `duration_s`?"));
    let e = err("[servo]\ncolour = 1\n");
    assert_at(&e, "servo.colour", 2, 1);
    assert!(e.help().unwrap().contains("`gain_per_s`"), "{:?}", e.help());
    let e = err("nmae = \"x\"\n");
    assert_at(&e, "nmae", 1, 1);
    assert_eq!(e.help(), Some("did you mean `name`?"));
    let e = err("[servos]\ngain_per_s = 1\n");
    assert_at(&e, "servos", 1, 2);
    assert_eq!(e.help(), Some("did you mean `servo`?"));
    let e = err("[arm.beam]\nlenght_m = 1\n");
    assert_at(&e, "arm.beam.lenght_m", 2, 1);
    assert_eq!(e.help(), Some("did you mean `length_m`?"));
    let e = err("[design_model]\nservo = { gain = 1 }\n");
    assert_at(&e, "design_model.servo.gain", 2, 11);
    assert_eq!(e.help(), Some("did you mean `gain_per_s`?"));
}

#[test]
fn spline_too_slow_names_the_minimum() {
    let e = err("[command]\ndistance_deg = 45\nduration_s = 1.75\nacceleration_deg_s2 = 50\n");
    assert_at(&e, "command.acceleration_deg_s2", 4, 23);
    // 4·45/1.75² = 58.775510 deg/s².
    assert!(e.message().contains("58.775510 deg/s^2"), "{}", e.message());
    // Without an acceleration the default (120) is too slow for 180 deg: point at the distance
    // only when the duration is not given.
    let e = err("[command]\ndistance_deg = 180\n");
    assert_at(&e, "command.distance_deg", 2, 16);
    assert!(e.message().contains("(the default)"));
    // The exact triangle profile is accepted.
    let min = 4.0 * 45.0 / (1.75f64 * 1.75);
    assert!(parse(&format!("[command]\nacceleration_deg_s2 = {min:?}")).is_ok());
}

#[test]
fn step_longer_than_duration() {
    let e = err("[simulation]\nduration_s = 1\nstep_s = 2\n");
    assert_at(&e, "simulation.step_s", 3, 10);
    let e = err("[simulation]\nduration_s = 1e5\nstep_s = 1e-6\n");
    assert_at(&e, "simulation.step_s", 3, 10);
    assert!(e.message().contains("at most"));
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let e = err("[command]\nprofile = \"quintik\"\n");
    assert_at(&e, "command.profile", 2, 11);
    let help = e.help().unwrap();
    assert!(help.contains("did you mean \"quintic\""), "{help}");
    assert!(
        help.contains("\"septic\"") && help.contains("\"step\""),
        "{help}"
    );
    let e = err("[feedforward]\ncorrection = \"best\"\n");
    assert_at(&e, "feedforward.correction", 2, 14);
    assert!(e.help().unwrap().contains("\"none\", \"simple\", \"full\""));
    let e = err("[feedback]\nscheme = \"lead\"\n");
    assert_at(&e, "feedback.scheme", 2, 10);
    assert!(e.help().unwrap().contains("\"double_lead\""));
}

#[test]
fn keys_that_do_not_belong() {
    let e = err("[command]\nprofile = \"quintic\"\nacceleration_deg_s2 = 120\n");
    assert_at(&e, "command.acceleration_deg_s2", 3, 1);
    let e = err("[command]\nprofile = \"step\"\nduration_s = 1\n");
    assert_at(&e, "command.duration_s", 3, 1);
    let e = err("[feedback]\nscheme = \"double_lead\"\npd_s = 0.2\n");
    assert_at(&e, "feedback.pd_s", 3, 1);
    assert!(e.help().unwrap().contains("pd_forward"));
    let e = err("[feedback]\nlead_s = 0.2\n");
    assert_at(&e, "feedback.scheme", 1, 1);
    let e = err("[arm]\nmass_kg = 0.6\n[arm.beam]\nlength_m = 0.7\n");
    assert_at(&e, "arm.mass_kg", 2, 1);
    let e = err("[servo]\ngain_per_s = 3\namplifier_gain = 10\n");
    assert_at(&e, "servo.gain_per_s", 2, 1);
    let e = err("[servo]\namplifier_gain = 10\n");
    assert_at(&e, "servo.motor_time_constant_s", 1, 1);
    let e = err("[feedback]\nscheme = \"custom\"\nforward_den = [0, 0]\n");
    assert_at(&e, "feedback.forward_den", 3, 15);
}

#[test]
fn corrections_the_profile_cannot_take() {
    let e = err("[command]\nprofile = \"ramp\"\n[feedforward]\ncorrection = \"simple\"\n");
    assert_at(&e, "feedforward.correction", 4, 14);
    assert!(e.message().contains("impulses"), "{}", e.message());
    let e = err("[feedforward]\ncorrection = \"full\"\n");
    assert_at(&e, "feedforward.correction", 2, 14);
    assert!(
        parse("[command]\nprofile = \"quintic\"\n[feedforward]\ncorrection = \"full\"").is_ok()
    );
}

#[test]
fn columns_count_characters() {
    // A multi-byte character before the value on the same line.
    let e = err("[arm]\n\"mäss\" = 1\n");
    assert_eq!((e.line(), e.column()), (2, 1), "{}", e.rendered());
    let e = err("name = \"ü\"; x\n");
    assert_eq!(e.line(), 1);
}

#[test]
fn exactly_one_error_even_with_many_problems() {
    let e = err("[arm]\nmass_kg = -1\nstiffness_n_per_m = -1\n[servo]\ngain_per_s = \"x\"\n");
    // One error, for one key; the rendered diagnostic has one caret line.
    assert_eq!(e.rendered().matches("error").count(), 1, "{}", e.rendered());
}

/// Found by fuzzing (fuzz/README.md): a quintic over 1e-300 s parsed, and its command was NaN
/// from the first sample on. The profile now rejects a duration whose derivatives overflow,
/// and the error is located at the key flexarm-rt names.
#[test]
fn profile_too_short_for_its_derivatives() {
    let e = err("[command]\nprofile = \"quintic\"\nduration_s = 1e-300\n");
    assert_at(&e, "command.duration_s", 3, 14);
}

/// Found while fuzzing (fuzz/README.md): with backlash, a subnormal `substep_s` made
/// ⌈T/substep⌉ saturate to `usize::MAX` substeps per tick — `flexarm simulate` never finished.
/// Now the number of plant substeps is bounded and the error points at `substep_s`, or at the
/// nonlinearity when the default substep over a very long run is what is too fine.
#[test]
fn substeps_beyond_the_bound_are_located() {
    let e =
        err("[simulation]\nduration_s = 0.01\n[hardware]\nbacklash_deg = 0.1\nsubstep_s = 1e-11\n");
    assert_at(&e, "hardware.substep_s", 5, 13);
    assert!(e.message().contains("plant substeps"), "{}", e.message());
    // 3000 s at 10 Hz with the default 10 µs substep: 3·10⁴ ticks × 10⁴ substeps.
    let e = err("[simulation]\nduration_s = 3000.0\nstep_s = 0.01\n[hardware]\nsample_rate_hz = 10.0\ncoulomb_friction_deg_s = 0.3\n");
    assert_at(&e, "hardware.coulomb_friction_deg_s", 6, 26);
    // Without a nonlinearity there are no substeps, and the same run is fine.
    parse("[simulation]\nduration_s = 3000.0\nstep_s = 0.01\n[hardware]\nsample_rate_hz = 10.0\nsubstep_s = 1e-11\n").unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Arbitrary text never panics the parser, and any error is located inside the text.
    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        if let Err(e) = parse(&text) {
            let Error::Scenario(e) = e else { panic!("not a scenario error: {e:?}") };
            prop_assert!(e.line() >= 1 && e.line() <= text.lines().count().max(1) + 1);
            prop_assert!(!e.rendered().is_empty());
        }
    }

    /// Text built from scenario-like pieces (so that it often parses far enough to reach the
    /// value checks) never panics either.
    #[test]
    fn scenario_like_text_never_panics(
        lines in proptest::collection::vec(
            prop_oneof![
                Just("[servo]".to_string()), Just("[arm]".to_string()), Just("[arm.beam]".to_string()),
                Just("[command]".to_string()), Just("[feedback]".to_string()), Just("[simulation]".to_string()),
                Just("[design_model.arm]".to_string()), Just("[feedforward]".to_string()), Just("[metrics]".to_string()),
                (prop::sample::select(vec![
                    "mass_kg", "stiffness_n_per_m", "damping_ratio", "time_constant_s", "gain_per_s",
                    "profile", "distance_deg", "duration_s", "acceleration_deg_s2", "step_s", "scheme",
                    "lead_s", "forward_num", "forward_den", "length_m", "payload_kg", "correction",
                    "amplifier_gain", "settling_band_deg", "name",
                ]), prop::sample::select(vec![
                    "0", "-1", "1e308", "1e-308", "nan", "-inf", "\"quintic\"", "\"custom\"", "\"step\"",
                    "[0, 0]", "[1, 2.5]", "[]", "true", "0.001", "45", "1.75", "120", "9223372036854775807",
                    "0x7fffffffffffffff", "\"ü\"", "{ a = 1 }",
                ])).prop_map(|(k, v)| format!("{k} = {v}")),
            ],
            0..12,
        )
    ) {
        let text = lines.join("\n");
        let _ = parse(&text);
    }
}

/// Issue 10: a correction with arm-tip feedback is refused at the correction's value, saying
/// why (the corrections invert the servo-position arrangement), not run as a silent mix.
#[test]
fn corrections_are_refused_with_tip_feedback() {
    for c in ["simple", "full"] {
        let text = format!(
            "[command]\nprofile = \"quintic\"\n[feedforward]\ncorrection = \"{c}\"\n[feedback]\nscheme = \"double_lead\"\n"
        );
        let e = err(&text);
        assert_at(&e, "feedforward.correction", 4, 14);
        assert!(e.message().contains("servo-position"), "{}", e.message());
        assert!(e.help().unwrap().contains("\"none\""));
    }
    // `none` is fine.
    parse("[command]\nprofile = \"ramp\"\n[feedforward]\ncorrection = \"none\"\n[feedback]\nscheme = \"double_lead\"\n").unwrap();
}

/// Issue 11: every key has a range, checked at parse time at the key the file gave, with the
/// value as written in the shortest form. One value beyond each key's bound (the key, its
/// line, its column); the line is the last of the text.
#[test]
fn issue_11_every_value_has_a_range() {
    let cases: &[(&str, &str, usize)] = &[
        ("[servo]\ntime_constant_s = 1e4\n", "servo.time_constant_s", 19),
        ("[servo]\ngain_per_s = 1e308\n", "servo.gain_per_s", 14),
        ("[servo]\nmotor_time_constant_s = 0.1\namplifier_gain = 1\nmotor_gain_rad_per_v_s = 1\ntacho_v_s_per_rad = 1\nposition_gain_v_per_rad = 1\ntransmission_ratio = 1e308\n", "servo.transmission_ratio", 22),
        ("[arm]\nmass_kg = 1e308\n", "arm.mass_kg", 11),
        ("[arm]\nstiffness_n_per_m = 1e308\n", "arm.stiffness_n_per_m", 21),
        ("[arm]\ndamping_ratio = 1e308\n", "arm.damping_ratio", 17),
        ("[design_model.arm]\nmass_kg = 1e-9\n", "design_model.arm.mass_kg", 11),
        ("[arm.beam]\nlength_m = 1e-320\n", "arm.beam.length_m", 12),
        ("[arm.beam]\nwidth_m = 1e308\n", "arm.beam.width_m", 11),
        ("[arm.beam]\nthickness_m = 1e308\n", "arm.beam.thickness_m", 15),
        ("[arm.beam]\nyoungs_modulus_pa = 1e308\n", "arm.beam.youngs_modulus_pa", 21),
        ("[arm.beam]\ndensity_kg_per_m3 = 1e308\n", "arm.beam.density_kg_per_m3", 21),
        ("[arm.beam]\npayload_kg = 1e308\n", "arm.beam.payload_kg", 14),
        ("[command]\ndistance_deg = -1e308\n", "command.distance_deg", 16),
        ("[command]\nprofile = \"quintic\"\nduration_s = 1e308\n", "command.duration_s", 14),
        ("[command]\nacceleration_deg_s2 = 1e308\n", "command.acceleration_deg_s2", 23),
        ("[feedback]\nscheme = \"double_lead\"\nlead_s = 1e308\n", "feedback.lead_s", 10),
        ("[feedback]\nscheme = \"pd_forward\"\npd_s = 1e308\n", "feedback.pd_s", 8),
        ("[feedback]\nscheme = \"pd_forward\"\npd2_s2 = 1e308\n", "feedback.pd2_s2", 10),
        ("[feedback]\nscheme = \"custom\"\nforward_num = [1, 1e308]\n", "feedback.forward_num", 15),
        ("[feedback]\nscheme = \"custom\"\nforward_den = [1e-300, 1]\n", "feedback.forward_den", 15),
        ("[feedback]\nscheme = \"custom\"\nfeedback_num = [1e13]\n", "feedback.feedback_num", 16),
        ("[feedback]\nscheme = \"custom\"\nfeedback_den = [1e12, 1e-13]\n", "feedback.feedback_den", 16),
        ("[simulation]\nduration_s = 1e308\n", "simulation.duration_s", 14),
        ("[simulation]\nstep_s = 1e-308\n", "simulation.step_s", 10),
        ("[metrics]\nsettling_band_deg = 1e308\n", "metrics.settling_band_deg", 21),
        ("[hardware]\nsample_rate_hz = 1e308\n", "hardware.sample_rate_hz", 18),
        ("[hardware]\nhub_range_deg = 1e308\n", "hardware.hub_range_deg", 17),
        ("[hardware]\ndeflection_range_deg = 1e308\n", "hardware.deflection_range_deg", 24),
        ("[hardware]\naccel_range_deg_s2 = 1e308\n", "hardware.accel_range_deg_s2", 22),
        ("[hardware]\ndac_velocity_range_deg_s = 1e308\n", "hardware.dac_velocity_range_deg_s", 28),
        ("[hardware]\ndac_position_range_deg = 1e308\n", "hardware.dac_position_range_deg", 26),
        ("[hardware]\nhub_noise_deg = 1e308\n", "hardware.hub_noise_deg", 17),
        ("[hardware]\ndeflection_noise_deg = 11\n", "hardware.deflection_noise_deg", 24),
        ("[hardware]\naccel_noise_deg_s2 = 1e308\n", "hardware.accel_noise_deg_s2", 22),
        ("[hardware]\naccel_bias_deg_s2 = -1e308\n", "hardware.accel_bias_deg_s2", 21),
        ("[hardware]\nvelocity_limit_deg_s = 1e308\n", "hardware.velocity_limit_deg_s", 24),
        ("[hardware]\nbacklash_deg = 1e308\n", "hardware.backlash_deg", 16),
        ("[hardware]\ncoulomb_friction_deg_s = 1e308\n", "hardware.coulomb_friction_deg_s", 26),
        ("[hardware]\nstatic_friction_deg_s = 1e308\n", "hardware.static_friction_deg_s", 25),
        ("[hardware]\nsubstep_s = 1e308\n", "hardware.substep_s", 13),
        ("[hardware]\nvelocity_corner_rad_s = 1e-308\n", "hardware.velocity_corner_rad_s", 25),
        ("[hardware]\nderivative_filter_rad_s = 1e308\n", "hardware.derivative_filter_rad_s", 27),
        ("[hardware]\nprewarp_rad_s = 1e308\n", "hardware.prewarp_rad_s", 17),
        ("[hardware]\ndiscretization = \"matched\"\nmatch_rad_s = 1e308\n", "hardware.match_rad_s", 15),
        ("[hardware]\nstop_rate_deg_s2 = 1e308\n", "hardware.stop_rate_deg_s2", 20),
    ];
    for (text, key, column) in cases {
        let e = err(text);
        let line = text.lines().count();
        assert_at(&e, key, line, *column);
        // The value as written, never hundreds of digits.
        assert!(
            !e.message().contains("0000000000"),
            "{key}: {}",
            e.message()
        );
    }
    // What issue 11 found: `inf` in response.csv, a NaN tick, the wrong key, no key at all.
    for (text, key, shown) in [
        (
            "[hardware]\nhub_noise_deg = 1e308\n",
            "hardware.hub_noise_deg",
            "1e308",
        ),
        (
            "[hardware]\naccel_noise_deg_s2 = 1e308\n",
            "hardware.accel_noise_deg_s2",
            "1e308",
        ),
        (
            "[metrics]\nsettling_band_deg = 1e308\n",
            "metrics.settling_band_deg",
            "at most 180 (got 1e308)",
        ),
        (
            "[arm]\nstiffness_n_per_m = 1e308\n",
            "arm.stiffness_n_per_m",
            "at most 1e9 (got 1e308)",
        ),
        (
            "[arm.beam]\nlength_m = 1e-320\n",
            "arm.beam.length_m",
            "at least 1e-6 (got 1e-320)",
        ),
        (
            "[simulation]\nduration_s = 1e308\n",
            "simulation.duration_s",
            "at most 1e6 (got 1e308)",
        ),
        (
            "[feedback]\nscheme = \"double_lead\"\nlead_s = 1e308\n",
            "feedback.lead_s",
            "at most 1000 (got 1e308)",
        ),
    ] {
        let e = err(text);
        assert_eq!(e.key(), key);
        assert!(e.message().contains(shown), "{key}: {}", e.message());
        assert!(!e.message().contains("mass_kg") || key.ends_with("mass_kg"));
        assert!(!e.message().contains("NaN"), "{}", e.message());
    }
}

/// Issue 11: the ranges refuse no sensible study — every bound itself is accepted.
#[test]
fn issue_11_the_bounds_themselves_are_accepted() {
    for text in [
        "[servo]\ntime_constant_s = 1e-6\ngain_per_s = 1e6\n",
        "[servo]\ntime_constant_s = 1000\ngain_per_s = 1e-6\n",
        "[arm]\nmass_kg = 1e4\nstiffness_n_per_m = 1e9\ndamping_ratio = 1000\n",
        "[arm]\nmass_kg = 1e-6\nstiffness_n_per_m = 1e-6\ndamping_ratio = 0\n",
        "[command]\nprofile = \"quintic\"\ndistance_deg = -1e4\nduration_s = 1e6\n[simulation]\nduration_s = 1e6\nstep_s = 1\n",
        "[feedback]\nscheme = \"pd_forward\"\npd_s = 1000\npd2_s2 = 0\n",
        "[feedback]\nscheme = \"custom\"\nforward_num = [1e12, 1e5]\nforward_den = [1, 4e-6, 6e-12, 4e-18, 1e-24]\n",
        "[metrics]\nsettling_band_deg = 180\n",
        "[hardware]\nhub_range_deg = 1e4\nhub_noise_deg = 1e4\naccel_bias_deg_s2 = -3000\nseed = 9223372036854775807\n",
    ] {
        parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    }
}

/// Issue 11: a `name` is at most `MAX_NAME_CHARS` characters of printable text.
#[test]
fn issue_11_names_are_bounded() {
    use crate::limits::MAX_NAME_CHARS;
    let ok = format!("name = \"{}\"\n", "é".repeat(MAX_NAME_CHARS));
    assert_eq!(parse(&ok).unwrap().name().chars().count(), MAX_NAME_CHARS);
    let long = format!(
        "# a comment\nname = \"{}\"\n",
        "x".repeat(MAX_NAME_CHARS + 1)
    );
    let e = err(&long);
    assert_at(&e, "name", 2, 8);
    assert!(e.message().contains("201 characters"), "{}", e.message());
    for name in ["a\\u0007b", "two\\nlines", "tab\\there", "del\\u007f"] {
        let e = err(&format!("name = \"{name}\"\n"));
        assert_at(&e, "name", 1, 8);
        assert!(e.message().contains("control character"), "{}", e.message());
    }
    // A file stem that is no valid name is not taken as one.
    let s = Scenario::from_toml_str("", &format!("{}.toml", "x".repeat(300))).unwrap();
    assert_eq!(s.name(), Scenario::paper_default().name());
}

/// Issue 11: `seed` is read as the integer it is (TOML integers are i64); every one from 0 to
/// 2⁶³ − 1 is an exact seed, anything else is refused at the key.
#[test]
fn issue_11_seed_is_an_exact_integer() {
    let seed = |text: &str| parse(text).unwrap().hardware().unwrap().seed;
    assert_eq!(
        seed("[hardware]\nseed = 9223372036854775807\n"),
        i64::MAX as u64
    );
    assert_eq!(
        seed("[hardware]\nseed = 9007199254740993\n"),
        9_007_199_254_740_993
    );
    assert_eq!(seed("[hardware]\nseed = 0x10\n"), 16);
    // A whole float is exact up to 2⁵³ (a sweep writes floats).
    assert_eq!(seed("[hardware]\nseed = 1e3\n"), 1000);
    assert_eq!(seed("[hardware]\nseed = 9007199254740992.0\n"), 1 << 53);
    for (text, what) in [
        (
            "[hardware]\nseed = -1\n",
            "from 0 to 9223372036854775807 (got -1)",
        ),
        ("[hardware]\nseed = 1.5\n", "must be an integer"),
        (
            "[hardware]\nseed = 9007199254740994.0\n",
            "must be an integer",
        ),
        ("[hardware]\nseed = 1e300\n", "must be an integer"),
        ("[hardware]\nseed = \"7\"\n", "must be an integer"),
    ] {
        let e = err(text);
        assert_at(&e, "hardware.seed", 2, 8);
        assert!(e.message().contains(what), "{}", e.message());
    }
    let bits = parse("[hardware]\nadc_bits = 12.0\n").unwrap();
    assert_eq!(bits.hardware().unwrap().adc_bits, Some(12));
    let e = err("[hardware]\nadc_bits = 12.5\n");
    assert_at(&e, "hardware.adc_bits", 2, 12);
}

/// Issue 11: the parser's rule for a correction with arm-tip feedback, and its message, are
/// the builder's (one function in `checks`).
#[test]
fn issue_11_builder_refuses_corrections_with_tip_feedback() {
    let text = "[command]\nprofile = \"septic\"\n[feedforward]\ncorrection = \"full\"\n\
                [feedback]\nscheme = \"double_lead\"\n";
    let parsed = err(text);
    assert_at(&parsed, "feedforward.correction", 4, 14);
    for correction in [Correction::Simple, Correction::Full] {
        let built = Scenario::builder()
            .command(flexarm_rt::Profile::septic(45.0 * DEG, 1.75).unwrap())
            .correction(correction)
            .feedback(FeedbackScheme::PAPER_DOUBLE_LEAD)
            .build()
            .unwrap_err();
        let Error::InvalidScenario { key, message, help } = &built else {
            panic!("{built:?}")
        };
        assert_eq!(key, "feedforward.correction");
        assert!(
            message.contains("cannot be combined with [feedback]"),
            "{message}"
        );
        if correction == Correction::Full {
            assert_eq!(message, parsed.message());
            assert_eq!(help.as_deref(), parsed.help());
        }
    }
}

proptest! {
    /// Issue 11: a number in a message reads back as exactly the value (the shortest form).
    #[test]
    fn issue_11_numbers_in_messages_round_trip(bits in any::<u64>()) {
        let x = f64::from_bits(bits);
        prop_assume!(x.is_finite());
        let shown = crate::error::Number(x).to_string();
        prop_assert_eq!(shown.parse::<f64>().unwrap().to_bits(), x.to_bits());
        prop_assert!(shown.len() <= 24, "{}", shown);
    }
}
