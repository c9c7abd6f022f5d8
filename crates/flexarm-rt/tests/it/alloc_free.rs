//! The tick loop never allocates, for every scheme with every command conditioning, with and
//! without an input shaper.

use flexarm_rt::discrete::StateSpace;
use flexarm_rt::saturation::AntiWindup;
use flexarm_rt::{Config, Controller, Correction, Inputs, Profile, RawInputs, Scheme, Shaper};

fn run<const N: usize>(scheme: Scheme<N>) {
    let deg = core::f64::consts::PI / 180.0;
    let profiles = [
        Profile::step(10.0 * deg).unwrap(),
        Profile::ramp(45.0 * deg, 1.5).unwrap(),
        Profile::quadratic_spline(45.0 * deg, 1.75, 120.0 * deg).unwrap(),
        Profile::quintic(45.0 * deg, 1.75).unwrap(),
        Profile::septic(45.0 * deg, 1.75).unwrap(),
    ];
    for profile in profiles {
        let zvd = Shaper::try_new(&[0.0, 0.4237, 0.8474], &[0.25, 0.5, 0.25], false).unwrap();
        for (correction, shaper) in [
            (Correction::None, Shaper::NONE),
            (Correction::Simple, Shaper::NONE),
            (Correction::Full, Shaper::NONE),
            (Correction::None, zvd),
            (Correction::Simple, zvd),
            (Correction::Full, zvd),
        ] {
            let mut cfg = Config::paper(scheme, profile, correction);
            cfg.shaper = shaper;
            let mut c = Controller::try_new(cfg).unwrap();
            let mut sum = 0.0;
            let info = allocation_counter::measure(|| {
                for k in 0..2500u32 {
                    let t = k as f64 * 1e-3;
                    let out = c.step(&Inputs {
                        hub_rad: 0.3 * t.sin(),
                        deflection_rad: 0.01 * (7.0 * t).sin(),
                        accel_rad_s2: -0.49 * (7.0 * t).sin(),
                        sequence: k,
                    });
                    sum += out.drive;
                }
                // A fault and the controlled stop, then the raw-count path.
                for k in 0..400u32 {
                    let out = c.step(&Inputs {
                        hub_rad: f64::NAN,
                        sequence: k,
                        ..Inputs::default()
                    });
                    sum += out.drive;
                }
                c.reset();
                for k in 0..100u32 {
                    let out = c.step_counts(&RawInputs {
                        hub_counts: 2048,
                        strain_counts: 2048,
                        accel_counts: 2048,
                        sequence: k,
                    });
                    sum += out.drive;
                }
            });
            assert!(sum.is_finite());
            assert_eq!(
                info.count_total,
                0,
                "{} / {:?} / {:?} / {} impulses allocated",
                scheme.name(),
                profile.kind(),
                correction,
                shaper.len()
            );
        }
    }
}

#[test]
fn no_scheme_allocates_per_tick() {
    run::<2>(Scheme::ServoPosition);
    run::<2>(Scheme::TipNone);
    run::<2>(Scheme::PAPER_DOUBLE_LEAD);
    run::<2>(Scheme::PAPER_PD_FORWARD);
    // A PI-like forward compensator: x⁺ = x + T e, C = [1/τ_i] plus D = 1.
    let ss = StateSpace::<1, 1>::try_new([[1.0]], [[1e-3]], [2.0], [1.0]).unwrap();
    run::<1>(Scheme::Custom {
        forward: ss,
        feedback: [1.0, 0.4, 0.04],
        anti_windup: AntiWindup::Clamp,
    });
}

#[test]
fn the_counter_counts() {
    // The allocator is live in this binary: a Box is seen.
    let info = allocation_counter::measure(|| {
        let b = std::hint::black_box(Box::new(1.0_f64));
        drop(b);
    });
    assert_eq!(info.count_total, 1);
}
