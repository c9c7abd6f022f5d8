//! Signal conditioning: scaling, quantisation, velocity estimation.

use flexarm_rt::signal::{AdcChannel, Dac, LeakyIntegrator, MAX_COUNTS};
use flexarm_rt::Error;

#[test]
fn every_dac_code_round_trips() {
    // quantise(to_physical(c)) = c for all 4096 codes (exact integers).
    let dac = Dac::try_new(-3.0, 3.0).unwrap();
    for c in 0..=MAX_COUNTS {
        assert_eq!(dac.quantise(dac.to_physical(c)), (c, false));
    }
    assert!((dac.resolution() - 6.0 / 4095.0).abs() < 1e-18);
}

#[test]
fn quantisation_error_is_at_most_half_a_code() {
    let dac = Dac::try_new(-1.0, 2.0).unwrap();
    for i in 0..10_000 {
        let v = -1.0 + 3.0 * i as f64 / 9_999.0;
        let (c, sat) = dac.quantise(v);
        assert!(!sat);
        assert!((dac.to_physical(c) - v).abs() <= 0.5 * dac.resolution() * (1.0 + 1e-12));
    }
}

#[test]
fn adc_scaling_and_errors() {
    let a = AdcChannel::try_new(-0.01, 100.0).unwrap(); // inverted sensor
    assert!((a.to_physical(0) - 1.0).abs() < 1e-15);
    assert_eq!(
        AdcChannel::try_new(0.0, 0.0),
        Err(Error::OutOfRange {
            name: "units_per_count",
            expected: "non-zero"
        })
    );
    assert!(matches!(
        AdcChannel::try_new(1.0, 5000.0),
        Err(Error::OutOfRange {
            name: "zero_counts",
            ..
        })
    ));
}

#[test]
fn leaky_integrator_step_response_is_the_closed_form() {
    // w = 1 from rest (w[−1] = 0 counts as a ramp from 0 over the first interval, the FOH's
    // reading of the samples): thereafter v(t) follows (1 − e^{−ω t})/ω shifted by the ramp;
    // after many corners the output is 1/ω to rounding.
    let f = LeakyIntegrator::try_new(2.0, 1e-3).unwrap();
    let mut s = f.state();
    let mut v = 0.0;
    for _ in 0..20_000 {
        v = f.process(&mut s, 1.0);
    }
    assert!((v - 0.5).abs() < 1e-12);
}
