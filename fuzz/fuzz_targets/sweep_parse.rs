//! `SweepSpec::from_toml_str` on any UTF-8 text, then — for a valid spec — `Sweep::new` with a
//! fixed valid base scenario (Fig. 6) and the scenarios of the first few combinations, and the
//! plot's bookkeeping. Every error must be a scenario error located inside the sweep text.
#![no_main]

use flexarm::sweep::{PlotData, Sweep, SweepRow, SweepSpec};
use libfuzzer_sys::fuzz_target;

const BASE_TEXT: &str = include_str!("../../examples/fig06-spline-simple.toml");

/// Combinations built per input (each is a TOML round trip and a scenario parse).
const COMBINATIONS: usize = 4;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let spec = match SweepSpec::from_toml_str(text, "fuzz-sweep.toml") {
        Ok(spec) => spec,
        Err(e) => return flexarm_fuzz::check_located(text, &e),
    };
    let n = spec.len();
    assert!(
        n >= 1 && n <= flexarm::sweep::MAX_COMBINATIONS,
        "{n} combinations"
    );
    // The last combination's indices and values exist (grid: the first key slowest).
    assert_eq!(spec.values(n - 1).len(), spec.axes.len());
    let mut plot = PlotData::new(&spec);
    let sweep = Sweep::new(spec, BASE_TEXT, "base.toml").expect("the base scenario is valid");
    for i in (0..n.min(COMBINATIONS)).chain(std::iter::once(n - 1)) {
        match sweep.scenario(i) {
            Ok(s) => flexarm_fuzz::check_finite("combination scenario", &s),
            Err(e) => flexarm_fuzz::check_located(text, &e),
        }
        if let Some(p) = plot.as_mut() {
            p.add(
                &sweep.spec,
                &SweepRow {
                    index: i,
                    metrics: None,
                    stable: true,
                    critical_gain_per_s: Some(1.0),
                },
            );
        }
    }
    if let Some(p) = &plot {
        let _ = p.title();
        let _ = p.value(0, 0);
    }
});
