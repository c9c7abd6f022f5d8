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
    assert_eq!(dac.resolution(), 6.0 / 4096.0);
}

#[test]
fn quantisation_error_is_at_most_half_a_code() {
    let dac = Dac::try_new(-1.0, 2.0).unwrap();
    let top = 2.0 - 0.5 * dac.resolution(); // from here on the code is 4095, clamped
    for i in 0..10_000 {
        let v = -1.0 + (top + 1.0) * i as f64 / 10_000.0;
        let (c, sat) = dac.quantise(v);
        assert!(!sat, "{v}");
        assert!((dac.to_physical(c) - v).abs() <= 0.5 * dac.resolution() * (1.0 + 1e-12));
    }
    assert_eq!(dac.quantise(2.0), (4095, true));
    assert_eq!(dac.quantise(-1.5), (0, true));
}

/// The simulation's 12-bit D/A (`flexarm::sampled::Quantiser`, written out here as its closed
/// form): `clamp(round(v/q), −2048, 2047)·q` with `q = r/2048` over `±r`. The controller's code
/// must output exactly that, so that the code firmware writes is the one the simulation used.
fn simulation_dac(v: f64, r: f64) -> (f64, bool) {
    let q = r / 2048.0;
    let c = (v / q).round();
    if c > 2047.0 {
        (2047.0 * q, true)
    } else if c < -2048.0 {
        (-2048.0 * q, true)
    } else {
        (c * q, false)
    }
}

#[test]
fn dac_is_the_simulations_quantiser() {
    // Ranges of the shipped boards (±π rad, ±180°/s, ±3 rad/s) and others.
    for r in [core::f64::consts::PI, 0.125, 3.0, 0.7, 1e-6, 123.456] {
        let dac = Dac::try_new(-r, r).unwrap();
        assert_eq!(dac.to_physical(2048), 0.0, "an exact zero");
        assert_eq!(dac.quantise(0.0), (2048, false));
        assert_eq!(dac.quantise(-0.0), (2048, false));
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in 0..20_000 {
            // Values across and beyond the range, and the rounding boundaries exactly.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let v = if i % 2 == 0 {
                (2.4 * u - 1.2) * r
            } else {
                (((x % 4200) as f64) - 2100.0 + 0.5) * (r / 2048.0)
            };
            let (code, clamped) = dac.quantise(v);
            let (expect, expect_clamped) = simulation_dac(v, r);
            assert_eq!(
                dac.to_physical(code).to_bits(),
                expect.to_bits(),
                "r {r}, v {v}"
            );
            assert_eq!(clamped, expect_clamped, "r {r}, v {v}");
        }
    }
}

#[test]
fn dac_refuses_an_empty_or_overflowing_span() {
    for (lo, hi) in [(1.0, 1.0), (2.0, 1.0), (-f64::MAX, f64::MAX), (0.0, 1e-310)] {
        assert!(Dac::try_new(lo, hi).is_err(), "[{lo}, {hi}]");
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
