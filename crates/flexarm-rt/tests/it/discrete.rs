//! Discrete compensators: checked through two representations.

use flexarm_rt::discrete::{Biquad, Method, Sos, StateSpace};

/// The biquad as a state space in controllable canonical form (the same H(z)):
/// `x⁺ = [[−a1, −a2], [1, 0]] x + [1, 0]ᵀ u`, `y = [b1 − b0 a1, b2 − b0 a2] x + b0 u`.
fn as_state_space(f: &Biquad) -> StateSpace<2, 1> {
    let b = f.numerator();
    let a = f.denominator();
    StateSpace::try_new(
        [[-a[1], -a[2]], [1.0, 0.0]],
        [[1.0], [0.0]],
        [b[1] - b[0] * a[1], b[2] - b[0] * a[2]],
        [b[0]],
    )
    .unwrap()
}

#[test]
fn biquad_and_state_space_agree() {
    // A lightly damped resonance at ω_a by Tustin with prewarping; identical H(z) → identical
    // responses up to rounding (1e-12 over 2000 samples of a bounded input).
    let (wa, z, t) = (7.42, 0.01, 1e-3);
    let f = Biquad::discretize(
        [wa * wa, 0.0, 0.0],
        [wa * wa, 2.0 * z * wa, 1.0],
        t,
        Method::Tustin {
            prewarp_rad_s: Some(wa),
        },
    )
    .unwrap();
    let ss = as_state_space(&f);
    let (mut s1, mut s2) = ([0.0; 2], [0.0; 2]);
    for k in 0..2000 {
        let u = ((k * 37) % 11) as f64 - 5.0;
        let (y1, y2) = (f.process(&mut s1, u), ss.process(&mut s2, &[u]));
        assert!((y1 - y2).abs() < 1e-12 * (1.0 + y1.abs()), "k = {k}");
    }
}

#[test]
fn tustin_preserves_the_dc_gain() {
    // s = 0 ↔ z = 1 under the bilinear map, with or without prewarping: H_d(1) = H(0) = n0/d0.
    let num = [2.0, 0.3, 0.01];
    let den = [4.0, 0.5, 0.02];
    for pw in [None, Some(3.0), Some(100.0)] {
        let f = Biquad::discretize(num, den, 2e-3, Method::Tustin { prewarp_rad_s: pw }).unwrap();
        assert!((f.dc_gain() - 0.5).abs() < 1e-12, "{pw:?}");
    }
}

#[test]
fn matched_first_order_lag_is_the_exact_zoh_pole() {
    // 1/(1 + s/p) matched: the pole e^{−pT} and, with the zero at infinity mapped to z = −1,
    // H(z) = K (1 + z⁻¹)/(1 − e^{−pT} z⁻¹) with K = (1 − e^{−pT})/2 for unit DC gain.
    let (p, t) = (371.0_f64, 1e-3);
    let f = Biquad::discretize(
        [1.0, 0.0, 0.0],
        [1.0, 1.0 / p, 0.0],
        t,
        Method::MatchedPoleZero { match_rad_s: 0.0 },
    )
    .unwrap();
    let phi = (-p * t).exp();
    let b = f.numerator();
    assert!((b[0] - (1.0 - phi) / 2.0).abs() < 1e-15 && (b[1] - b[0]).abs() < 1e-15);
    assert!((f.denominator()[1] + phi).abs() < 1e-15);
}

#[test]
fn sos_of_two_sections_is_their_product() {
    // Two identical first-order lags in cascade, checked against feeding the first section's
    // output into the second by hand.
    let f = Biquad::try_new([0.2, 0.0, 0.0], [1.0, -0.8, 0.0]).unwrap();
    let sos = Sos::try_new([f, f], 1.0).unwrap();
    let mut s = [[0.0; 2]; 2];
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    for _ in 0..100 {
        let y = sos.process(&mut s, 1.0);
        let h = f.process(&mut b, f.process(&mut a, 1.0));
        assert_eq!(y, h); // the same operations in the same order: bit-identical
    }
}
