//! Sweeps: every shipped sweep parses, its base loads, and its combinations are valid
//! scenarios; a combination's scenario equals the base with the varied keys set.

use flexarm::scenario::Scenario;
use flexarm::sweep::{Sweep, SweepSpec};
use std::path::PathBuf;

fn sweeps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/sweeps")
}

fn load(path: &std::path::Path) -> Sweep {
    let text = std::fs::read_to_string(path).unwrap();
    let spec = SweepSpec::from_toml_str(&text, &path.display().to_string()).unwrap();
    let base = path.parent().unwrap().join(&spec.base);
    let base_text = std::fs::read_to_string(&base).unwrap();
    Sweep::new(spec, &base_text, &base.display().to_string()).unwrap()
}

#[test]
fn every_shipped_sweep_is_valid() {
    let mut n = 0;
    for entry in std::fs::read_dir(sweeps_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let sweep = load(&path);
            for i in 0..sweep.spec.len() {
                if let Err(e) = sweep.scenario(i) {
                    panic!("{}: combination {i}: {e}", path.display());
                }
            }
            n += 1;
        }
    }
    assert!(n >= 2, "expected the two shipped sweeps, found {n}");
}

#[test]
fn a_combination_is_the_base_with_its_keys_set() {
    let sweep = load(&sweeps_dir().join("payload-robustness.toml"));
    let base_path = sweeps_dir().join(&sweep.spec.base);
    let base =
        Scenario::from_toml_str(&std::fs::read_to_string(&base_path).unwrap(), "base").unwrap();
    // Combination 0: correction none, the first mass (0.3 kg), design mass 0.60 kg.
    let s = sweep.scenario(0).unwrap();
    assert_eq!(s.plant().arm.mass_kg(), 0.3);
    assert_eq!(s.design_model().arm.mass_kg(), 0.6);
    assert_eq!(s.correction(), flexarm::feedforward::Correction::None);
    // Everything not varied is the base's.
    assert_eq!(s.command(), base.command());
    assert_eq!(s.plant().servo, base.plant().servo);
    assert_eq!(
        s.plant().arm.stiffness_n_per_m(),
        base.plant().arm.stiffness_n_per_m()
    );
    assert_eq!(s.simulation(), base.simulation());
}
