//! `Scenario::from_toml_str` on any UTF-8 text: `Ok`, or a scenario error located inside the
//! text (line and column); never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match flexarm::scenario::Scenario::from_toml_str(text, "fuzz.toml") {
        Ok(s) => {
            // What the parser promises about a valid scenario.
            assert!(s.n_intervals() >= 1 && s.n_intervals() <= flexarm::scenario::MAX_INTERVALS);
            flexarm_fuzz::check_finite("scenario", &s);
        }
        Err(e) => flexarm_fuzz::check_located(text, &e),
    }
});
