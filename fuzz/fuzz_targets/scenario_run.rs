//! A valid scenario, run as the CLI runs it (`flexarm simulate`, `analyze`, the sweep's
//! stability; the sampled-data simulation for `[hardware]`): errors are fine, panics, hangs and
//! non-finite results are not. See `flexarm_fuzz::run` for the work limits per input.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(s) = flexarm::scenario::Scenario::from_toml_str(text, "fuzz.toml") else {
        return;
    };
    flexarm_fuzz::run(&s);
});
