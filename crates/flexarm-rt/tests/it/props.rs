//! Property tests of the invariants.

use flexarm_rt::discrete::Biquad;
use flexarm_rt::signal::LeakyIntegrator;
use flexarm_rt::watchdog::ControlledStop;
use flexarm_rt::{Config, Controller, Correction, Inputs, Profile, Scheme, Status};
use proptest::prelude::*;

fn tip_scheme(i: u8) -> Scheme {
    match i % 3 {
        0 => Scheme::TipNone,
        1 => Scheme::PAPER_DOUBLE_LEAD,
        _ => Scheme::PAPER_PD_FORWARD,
    }
}

proptest! {
    #[test]
    fn leaky_integrator_is_bounded_under_bounded_bias(
        corner in 0.05f64..50.0,
        t in 1e-4f64..1e-2,
        bias in -5.0f64..5.0,
        noise in proptest::collection::vec(-1.0f64..1.0, 1..3000),
    ) {
        // |w| ≤ B ⇒ |v| ≤ B/ω_c from rest (β₀, β₁ ≥ 0, β₀ + β₁ = (1 − φ)/ω_c).
        let f = LeakyIntegrator::try_new(corner, t).unwrap();
        let mut s = f.state();
        let b = bias.abs() + 1.0;
        for n in noise {
            let v = f.process(&mut s, bias + n);
            prop_assert!(v.abs() <= b / corner * (1.0 + 1e-12));
        }
    }

    #[test]
    fn saturation_is_never_exceeded(
        scheme in 0u8..3,
        limit in 0.01f64..5.0,
        readings in proptest::collection::vec((-3.0f64..3.0, -0.19f64..0.19, -49.0f64..49.0), 1..400),
    ) {
        let mut cfg: Config = Config::paper(tip_scheme(scheme), Profile::quintic(1.0, 1.0).unwrap(), Correction::Full);
        cfg.velocity_limit_rad_s = limit;
        let mut c = Controller::try_new(cfg).unwrap();
        for (k, (h, d, a)) in readings.into_iter().enumerate() {
            let out = c.step(&Inputs { hub_rad: h, deflection_rad: d, accel_rad_s2: a, sequence: k as u32 });
            prop_assert!(out.drive.abs() <= limit);
        }
    }

    #[test]
    fn watchdog_always_ends_at_zero_velocity(
        scheme in 0u8..3,
        rate in 0.5f64..50.0,
        good in 0usize..800,
        readings in proptest::collection::vec((-3.0f64..3.0, -0.19f64..0.19, -49.0f64..49.0), 800),
    ) {
        let mut cfg: Config = Config::paper(tip_scheme(scheme), Profile::septic(1.0, 1.0).unwrap(), Correction::Simple);
        cfg.stop_rate_rad_s2 = rate;
        let mut c = Controller::try_new(cfg).unwrap();
        let mut v = 0.0;
        for (k, (h, d, a)) in readings.iter().take(good).enumerate() {
            v = c.step(&Inputs { hub_rad: *h, deflection_rad: *d, accel_rad_s2: *a, sequence: k as u32 }).drive;
        }
        let ticks = ControlledStop::try_new(rate, cfg.sample_s).unwrap().ticks_to_stop(v) + 2;
        let mut out = c.step(&Inputs { hub_rad: f64::NAN, ..Inputs::default() });
        for _ in 0..ticks {
            out = c.step(&Inputs { hub_rad: 100.0, ..Inputs::default() });
        }
        prop_assert_eq!(out.drive, 0.0);
        prop_assert!(matches!(out.status, Status::Stopped(_)));
    }

    #[test]
    fn stable_biquads_stay_bounded(
        r in 0.0f64..0.98,
        theta in 0.0f64..core::f64::consts::PI,
        b in proptest::array::uniform3(-2.0f64..2.0),
        input in proptest::collection::vec(-1.0f64..1.0, 1..2000),
    ) {
        // Poles r e^{±jθ}: the impulse response of 1/(1 + a1 z⁻¹ + a2 z⁻²) is bounded by
        // (k+1) rᵏ, whose sum is 1/(1 − r)²; so |y| ≤ (|b0| + |b1| + |b2|)/(1 − r)² for |x| ≤ 1.
        let f = Biquad::try_new(b, [1.0, -2.0 * r * theta.cos(), r * r]).unwrap();
        let bound = (b[0].abs() + b[1].abs() + b[2].abs()) / ((1.0 - r) * (1.0 - r));
        let mut s = [0.0; 2];
        for x in input {
            let y = f.process(&mut s, x);
            prop_assert!(y.abs() <= bound * (1.0 + 1e-9) + 1e-12);
        }
    }
}
