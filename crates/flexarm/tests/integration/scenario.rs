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
