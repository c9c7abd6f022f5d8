//! Scenario files: every shipped example parses, and the reference example is the paper's
//! default written out.

use flexarm::scenario::Scenario;
use std::path::PathBuf;

fn examples_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn load(name: &str) -> Scenario {
    let path = examples_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    match Scenario::from_toml_str(&text, &path.display().to_string()) {
        Ok(s) => s,
        Err(flexarm::Error::Scenario(e)) => panic!("{}", e.rendered()),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn every_example_parses() {
    let mut n = 0;
    for entry in std::fs::read_dir(examples_dir()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // `sweep-*.toml` are sweep files (a base scenario and the keys to vary), not scenarios.
        if path.extension().is_some_and(|e| e == "toml") && !name.starts_with("sweep") {
            load(&name);
            n += 1;
        }
    }
    assert!(n >= 2, "expected the example scenarios, found {n}");
}

#[test]
fn fig04_example_is_the_paper_default() {
    assert_eq!(load("fig04-spline-none.toml"), Scenario::paper_default());
}

#[test]
fn beam_example_gives_the_tables_arm() {
    let s = load("beam-payload.toml");
    // Notes: k = 3EI/L³ ≈ 34 N/m against the Table's 33; m = m_r + M ≈ 0.039 + 0.56.
    let arm = s.plant().arm;
    assert!((arm.stiffness_n_per_m() - 33.0).abs() / 33.0 < 0.05);
    assert!((arm.mass_kg() - 0.60).abs() < 0.01);
    assert_eq!(s.beam(), Some(flexarm::paper::beam()));
}

/// Issue 10, item 4: the builder makes the parser's cross-field checks, with the same key and
/// message (the parser adds the line and column).
#[test]
fn builder_and_parser_share_the_checks() {
    use flexarm::command::Profile;
    use flexarm::feedforward::Correction;
    use flexarm::hardware::HardwareSettings;
    use flexarm::scenario::Scenario;
    let deg = flexarm::RAD_PER_DEG;
    let fine = HardwareSettings {
        backlash_rad: 0.1 * deg,
        substep_s: 1e-9,
        ..HardwareSettings::ideal(1000.0)
    };
    let cases: Vec<(&str, flexarm::scenario::ScenarioBuilder)> = vec![
        (
            "[simulation]\nstep_s = 10.0\n",
            Scenario::builder().step_s(10.0),
        ),
        (
            "[simulation]\nduration_s = 3000.0\nstep_s = 0.001\n",
            Scenario::builder().duration_s(3000.0).step_s(0.001),
        ),
        (
            "[feedforward]\ncorrection = \"full\"\n",
            Scenario::builder().correction(Correction::Full),
        ),
        (
            "[hardware]\nsample_rate_hz = 1e9\n",
            Scenario::builder().hardware(HardwareSettings::ideal(1e9)),
        ),
        (
            "[hardware]\nsample_rate_hz = 100\nvelocity_corner_rad_s = 400\n",
            Scenario::builder().hardware(HardwareSettings {
                velocity_estimate: flexarm_rt::signal::VelocityEstimate::Complementary {
                    corner_rad_s: 400.0,
                },
                ..HardwareSettings::ideal(100.0)
            }),
        ),
        (
            "[hardware]\nsubstep_s = 1e-9\nbacklash_deg = 0.1\n",
            Scenario::builder().hardware(fine),
        ),
    ];
    for (text, builder) in cases {
        let parsed = Scenario::from_toml_str(text, "t.toml").unwrap_err();
        let flexarm::Error::Scenario(p) = &parsed else {
            panic!("{parsed:?}")
        };
        let built = builder.build().unwrap_err();
        let flexarm::Error::InvalidScenario { key, message, help } = &built else {
            panic!("{text}: {built:?}")
        };
        assert_eq!(p.message(), message, "{text}");
        assert_eq!(p.help(), help.as_deref(), "{text}");
        // The parser blames the key the file gave; the builder the one it was handed.
        assert_eq!(key.split('.').next(), p.key().split('.').next(), "{text}");
    }
    // Values out of range are the types' own checks, naming the field.
    let e = Scenario::builder().step_s(-1.0).build().unwrap_err();
    assert!(
        matches!(&e, flexarm::Error::InvalidParameter { name, .. } if name == "simulation.step_s"),
        "{e:?}"
    );
    let e = Scenario::builder()
        .feedback(flexarm::feedback::FeedbackScheme::DoubleLead { lead_s: -0.1 })
        .build()
        .unwrap_err();
    assert!(
        matches!(&e, flexarm::Error::InvalidParameter { name, .. } if name == "lead_s"),
        "{e:?}"
    );
    // A valid scenario survives the round trip, and the builder's defaults are the parser's.
    let s = Scenario::from_toml_str("[command]\nprofile = \"quintic\"\n", "q.toml").unwrap();
    assert_eq!(s.to_builder().build().unwrap(), s);
    let b = Scenario::builder()
        .name("q")
        .command(Profile::quintic(45.0 * deg, 1.75).unwrap())
        .build()
        .unwrap();
    assert_eq!(b, s);
}

/// A static friction below the Coulomb friction: one rule (`HardwareSettings::validate`),
/// located by the parser at the key in degrees.
#[test]
fn static_friction_below_coulomb_is_located() {
    let text = "[hardware]\ncoulomb_friction_deg_s = 2\nstatic_friction_deg_s = 1\n";
    let e = flexarm::scenario::Scenario::from_toml_str(text, "t.toml").unwrap_err();
    let flexarm::Error::Scenario(e) = e else {
        panic!()
    };
    assert_eq!((e.key(), e.line()), ("hardware.static_friction_deg_s", 3));
    assert!(e.message().contains("Coulomb"), "{}", e.message());
}

/// Issue 11: the builder checks the ranges of the parser, with the same key and message (the
/// value shown in the file's units, degrees).
#[test]
fn issue_11_builder_and_parser_share_the_ranges() {
    use flexarm::command::Profile;
    use flexarm::hardware::HardwareSettings;
    use flexarm::scenario::Scenario;
    let deg = flexarm::RAD_PER_DEG;
    let noisy = HardwareSettings {
        hub_noise_rad: 200.0 * deg,
        ..HardwareSettings::ideal(1000.0)
    };
    let fast = HardwareSettings {
        derivative_filter_rad_s: 1e300,
        ..HardwareSettings::ideal(1000.0)
    };
    let long_name = "x".repeat(201);
    let cases: Vec<(String, flexarm::scenario::ScenarioBuilder)> = vec![
        (
            "[metrics]\nsettling_band_deg = 200\n".into(),
            Scenario::builder().settling_band_rad(200.0 * deg),
        ),
        (
            "[simulation]\nduration_s = 1e308\n".into(),
            Scenario::builder().duration_s(1e308),
        ),
        (
            "[command]\nprofile = \"quintic\"\ndistance_deg = 2e4\n".into(),
            Scenario::builder().command(Profile::quintic(2e4 * deg, 1.75).unwrap()),
        ),
        (
            "[command]\nprofile = \"ramp\"\nduration_s = 1e7\n".into(),
            Scenario::builder().command(Profile::ramp(45.0 * deg, 1e7).unwrap()),
        ),
        (
            "[hardware]\nhub_noise_deg = 200\n".into(),
            Scenario::builder().hardware(noisy),
        ),
        (
            "[hardware]\nderivative_filter_rad_s = 1e300\n".into(),
            Scenario::builder().hardware(fast),
        ),
        (
            format!("name = \"{long_name}\"\n"),
            Scenario::builder().name(long_name.clone()),
        ),
        (
            "name = \"a\\u0000b\"\n".into(),
            Scenario::builder().name("a\u{0}b"),
        ),
    ];
    for (text, builder) in cases {
        let parsed = Scenario::from_toml_str(&text, "t.toml").unwrap_err();
        let flexarm::Error::Scenario(p) = &parsed else {
            panic!("{parsed:?}")
        };
        let built = builder.build().unwrap_err();
        let flexarm::Error::InvalidScenario { key, message, help } = &built else {
            panic!("{text}: {built:?}")
        };
        assert_eq!(key, p.key(), "{text}");
        assert_eq!(p.message(), message, "{text}");
        assert_eq!(p.help(), help.as_deref(), "{text}");
    }
    // The plant's own types refuse what is out of range, naming the field as the file does.
    let e = flexarm::plant::Arm::new(0.6, 1e308, 0.01).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid `stiffness_n_per_m`: must be at most 1e9 (got 1e308)"
    );
}
