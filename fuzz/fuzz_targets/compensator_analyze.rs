//! The numerics behind a valid scenario file: a custom compensator
//! (`FeedbackScheme::Custom { forward, feedback }`, as `[feedback] scheme = "custom"` gives)
//! with arbitrary coefficients — few, but of any magnitude from subnormal to `f64::MAX` —
//! on the paper's apparatus, run through `flexarm::run::analyze` (what `flexarm analyze`,
//! `bode` and `nyquist` compute and draw: margins, crossovers, gain stability, closed-loop
//! poles, the factors' and the total's frequency responses, the Nyquist data) and
//! `flexarm::run::stability` (the sweep's verdict). Errors are fine; a panic, a NaN or ∞ in
//! an `Ok` result, or a hang (libFuzzer's `-timeout`) are not. Decoding: `flexarm_fuzz::Bytes`.
#![no_main]

use flexarm::feedback::FeedbackScheme;
use flexarm::lti::Tf;
use flexarm::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut b = flexarm_fuzz::Bytes::new(data);
    let mut poly = || b.coefficients(flexarm_fuzz::MAX_COEFFICIENTS);
    let (fnum, fden, hnum, hden) = (poly(), poly(), poly(), poly());
    let (Ok(forward), Ok(feedback)) = (Tf::new(fnum, fden), Tf::new(hnum, hden)) else {
        return;
    };
    let Ok(s) = Scenario::builder()
        .feedback(FeedbackScheme::Custom { forward, feedback })
        .build()
    else {
        return;
    };
    if let Ok((_, a, r)) = flexarm::run::analyze_with_responses(&s) {
        flexarm_fuzz::check_analysis(&a);
        flexarm_fuzz::check_responses(&r);
    }
    if let Ok(st) = flexarm::run::stability(&s) {
        flexarm_fuzz::check_finite("run::stability", &st);
    }
});
