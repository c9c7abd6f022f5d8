//! The typed path against the text path: the same scenario, bit for bit, for every shipped
//! sweep and for random values of every typed key on several bases; and the design-model rule.

use super::*;
use crate::feedforward::Correction;
use crate::scenario::Scenario;
use crate::Error;

fn sweeps_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/sweeps")
}

/// Every combination of `sweep`: the typed path (when the sweep has one) and the text path
/// give equal outcomes — the same scenario, or both an error.
fn assert_paths_agree(sweep: &Sweep, what: &str) -> usize {
    let Some(t) = &sweep.typed else { return 0 };
    let mut n = 0;
    for i in 0..sweep.spec.len() {
        let setting: Vec<(usize, usize)> = sweep.spec.indices(i).into_iter().enumerate().collect();
        let typed = t.scenario(&setting);
        let text = sweep.text_scenario_with(&setting, "test");
        match (&typed, &text) {
            (Ok(a), Ok(b)) => assert_eq!(a, b, "{what}: combination {i}"),
            (Err(_), Err(_)) => {}
            _ => panic!("{what}: combination {i}: typed {typed:?} but text {text:?}"),
        }
        n += 1;
    }
    n
}

#[test]
fn typed_and_text_paths_agree_on_every_shipped_sweep() {
    let mut typed = 0;
    for entry in std::fs::read_dir(sweeps_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for rule in [DesignModelRule::Nominal, DesignModelRule::FollowsPlant] {
            let mut spec = SweepSpec::from_toml_str(&text, "s.toml").unwrap();
            spec.design_model = rule;
            let base = path.parent().unwrap().join(&spec.base);
            let base_text = std::fs::read_to_string(&base).unwrap();
            let sweep = Sweep::new(spec, &base_text, "base.toml").unwrap();
            // Typed unless a key is outside the typed table (`shaper.type`).
            let untyped = sweep
                .spec
                .axes
                .iter()
                .any(|a| crate::scenario::keys::lookup(&a.key).is_none());
            assert_eq!(sweep.is_typed(), !untyped, "{}", path.display());
            typed += assert_paths_agree(&sweep, &path.display().to_string());
        }
    }
    assert!(typed > 1000, "{typed} combinations compared");
}

/// A small deterministic generator (xorshift), for values inside, at and outside each key's range.
fn values(seed: &mut u64, n: usize) -> Vec<f64> {
    let mut out = vec![0.0, -1.0, 1e308, 1e-300, 0.25, 1.0, 2.0];
    for _ in 0..n {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        let u = (*seed >> 11) as f64 / (1u64 << 53) as f64;
        out.push(10f64.powf(-4.0 + 7.0 * u));
    }
    out
}

const BASES: &[&str] = &[
    "[simulation]\nduration_s = 2.0\nstep_s = 0.01\n",
    "[command]\nprofile = \"quintic\"\ndistance_deg = 30\nduration_s = 1.5\n[feedforward]\ncorrection = \"full\"\n",
    "[feedback]\nscheme = \"double_lead\"\nlead_s = 0.1\n[simulation]\nduration_s = 3.0\n",
    "[feedback]\nscheme = \"pd_forward\"\n[design_model.arm]\nmass_kg = 0.5\n",
    "[arm]\ndamping_ratio = 0.02\n[arm.beam]\nlength_m = 0.8\n",
    "[command]\nprofile = \"step\"\ndistance_deg = 10.0\n[metrics]\nsettling_band_deg = 1.0\n",
    "[shaper]\ntype = \"zv\"\n[command]\nprofile = \"septic\"\n",
];

/// Random values of every typed key, one at a time, on several bases: the same outcome.
#[test]
fn typed_and_text_paths_agree_on_random_values_of_every_key() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut compared = 0;
    for base in BASES {
        for d in crate::scenario::keys::KEYS {
            for rule in DesignModelRule::NAMES {
                let list = if d.key == "feedforward.correction" {
                    "[\"none\", \"simple\", \"full\", \"fulll\"]".to_string()
                } else {
                    let v: Vec<String> = values(&mut seed, 12)
                        .iter()
                        .map(|x| toml::Value::Float(*x).to_string())
                        .collect();
                    format!("[{}]", v.join(", "))
                };
                let text = format!(
                    "base = \"b.toml\"\ndesign_model = \"{rule}\"\n[vary]\n\"{}\" = {list}\n",
                    d.key
                );
                let spec = SweepSpec::from_toml_str(&text, "s.toml").unwrap();
                let sweep = Sweep::new(spec, base, "b.toml").unwrap();
                compared += assert_paths_agree(&sweep, &format!("{base:?} {}", d.key));
            }
        }
    }
    assert!(compared > 2000, "{compared}");
}

/// Issue 27 defect 2: a sweep over the plant keeps the base's design model unless told
/// otherwise, and says so; `follows_plant` redesigns the correction for every plant.
#[test]
fn issue27_a_plant_sweep_keeps_the_nominal_design_model_by_default() {
    let base = "[command]\nprofile = \"quintic\"\n[feedforward]\ncorrection = \"full\"\n\
                [simulation]\nduration_s = 4.0\nstep_s = 0.002\n";
    let vary = "[vary]\n\"arm.mass_kg\" = [0.6, 0.9]\n";
    let run = |head: &str| {
        let spec = SweepSpec::from_toml_str(&format!("base = \"b.toml\"\n{head}{vary}"), "s.toml")
            .unwrap();
        let sweep = Sweep::new(spec, base, "b.toml").unwrap();
        assert!(sweep.varies_plant() && sweep.is_typed());
        let heavy = sweep.scenario(1).unwrap();
        let rows = sweep.run(Shard::WHOLE).unwrap();
        let residual = rows[1].metrics.unwrap().residual_vibration_deg;
        (
            sweep.spec.design_model,
            heavy.design_model().arm.mass_kg(),
            residual,
        )
    };
    let (rule, dm_mass, nominal) = run("");
    assert_eq!((rule, dm_mass), (DesignModelRule::Nominal, 0.6));
    assert!(rule.describe().starts_with("nominal"));
    // Designed for 0.6 kg, run at 0.9 kg: the full correction leaves a vibration.
    assert!(nominal > 0.1, "{nominal}");
    let (rule, dm_mass, follows) = run("design_model = \"follows_plant\"\n");
    assert_eq!((rule, dm_mass), (DesignModelRule::FollowsPlant, 0.9));
    // Redesigned for the true plant, the full correction is exact.
    assert!(follows < 1e-3, "{follows}");
    // The same through a sweep made in code.
    let base_s = Scenario::from_toml_str(base, "b.toml").unwrap();
    let s = Sweep::over(&base_s)
        .vary("arm.mass_kg", [0.9])
        .build()
        .unwrap();
    assert_eq!(s.scenario(0).unwrap().design_model().arm.mass_kg(), 0.6);
    let s = Sweep::over(&base_s)
        .vary("arm.mass_kg", [0.9])
        .design_model(DesignModelRule::FollowsPlant)
        .build()
        .unwrap();
    assert_eq!(s.scenario(0).unwrap().design_model().arm.mass_kg(), 0.9);
    let e = SweepSpec::from_toml_str(
        &format!("base = \"b.toml\"\ndesign_model = \"plant\"\n{vary}"),
        "s.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("follows_plant"), "{e}");
}

/// A sweep in code equals the same sweep written as a file over the same base's text.
#[test]
fn a_sweep_in_code_is_the_sweep_file_it_writes() {
    let base_text = BASES[2];
    let base = Scenario::from_toml_str(base_text, "b.toml").unwrap();
    let code = Sweep::over(&base)
        .vary("feedback.lead_s", [0.05, 0.2])
        .vary_range("servo.gain_per_s", 0.5, 30.0, 4, true)
        .vary("feedforward.correction", ["none"])
        .build()
        .unwrap();
    let spec = SweepSpec::from_toml_str(code.spec.text(), "s.toml").unwrap();
    let file = Sweep::new(spec, base_text, "b.toml").unwrap();
    assert_eq!(code.spec.len(), 8);
    assert_eq!(
        code.run(Shard::WHOLE).unwrap(),
        file.run(Shard::WHOLE).unwrap()
    );
    // A key without a typed setter, and an invalid value, are located in the sweep's text.
    let e = Sweep::over(&base)
        .vary("hardware.sample_rate_hz", [100.0])
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("typed setters"), "{e}");
    let s = Sweep::over(&base)
        .vary("arm.mass_kg", [0.5, -1.0])
        .build()
        .unwrap();
    let Err(Error::Scenario(se)) = s.scenario(1) else {
        panic!("expected an error")
    };
    assert_eq!(se.key(), "vary.arm.mass_kg");
    assert!(
        se.message().contains("arm.mass_kg = -1"),
        "{}",
        se.message()
    );
    assert_eq!(s.scenario(0).unwrap().correction(), Correction::None);
}
