//! The numerics behind a valid scenario file: a custom compensator
//! (`FeedbackScheme::Custom { forward, feedback }`, as `[feedback] scheme = "custom"` gives)
//! with arbitrary coefficients — few, but of any magnitude from subnormal to `f64::MAX` —
//! on the paper's apparatus, run through `flexarm::run::analyze` (what `flexarm analyze`,
//! `bode` and `nyquist` compute and draw: margins, crossovers, gain stability, closed-loop
//! poles, the factors' and the total's frequency responses, the Nyquist data) and
//! `flexarm::run::stability` (the sweep's verdict). Errors are fine; a panic, a NaN or ∞ in
//! an `Ok` result, or a hang (libFuzzer's `-timeout`) are not. Then a long forward numerator
//! (up to 63 coefficients, from the bytes that follow): above the degree cap it must be
//! refused. Decoding: `flexarm_fuzz::Bytes`.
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
    // Issue 23: the degree cap. The bytes after the four polynomials give a long forward
    // numerator (0–63 coefficients): above `limits::MAX_COMPENSATOR_DEGREE` it is refused at
    // once (300 coefficients once ran analyze for minutes), whatever its coefficients.
    let num = flexarm::lti::Poly::new(b.coefficients(63));
    if num.is_zero() {
        return;
    }
    let degree = num.degree();
    let Ok(forward) = Tf::new(num.coeffs().to_vec(), vec![1.0]) else {
        return;
    };
    let built = Scenario::builder()
        .feedback(FeedbackScheme::Custom {
            forward,
            feedback: Tf::gain(1.0),
        })
        .build();
    if degree > flexarm::limits::MAX_COMPENSATOR_DEGREE {
        let e = built.expect_err("a compensator above the degree cap was accepted");
        assert!(e.to_string().contains("degree"), "{e}");
    }
});
