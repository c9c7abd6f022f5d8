//! One controller tick per scheme, with the command generated and conditioned online
//! (target ≤ 50 ns per tick). Run: `cargo bench -p flexarm-rt --bench tick`.

use criterion::{criterion_group, criterion_main, Criterion};
use flexarm_rt::discrete::StateSpace;
use flexarm_rt::saturation::AntiWindup;
use flexarm_rt::{Config, Controller, Correction, Inputs, Profile, Scheme};
use std::hint::black_box;
use std::time::Duration;

/// 1024 sensor frames of a plausible motion (hub sweep, arm vibration at ω_a).
fn frames() -> Vec<Inputs> {
    (0..1024u32)
        .map(|k| {
            let t = k as f64 * 1e-3;
            Inputs {
                hub_rad: 0.5 * t,
                deflection_rad: 0.01 * (7.42 * t).sin(),
                accel_rad_s2: -0.55 * (7.42 * t).sin(),
                sequence: k,
            }
        })
        .collect()
}

fn bench_scheme<const N: usize>(
    c: &mut Criterion,
    name: &str,
    scheme: Scheme<N>,
    correction: Correction,
) {
    let deg = core::f64::consts::PI / 180.0;
    let profile = Profile::quintic(45.0 * deg, 1.75).unwrap();
    let mut ctl = Controller::try_new(Config::paper(scheme, profile, correction)).unwrap();
    let inputs = frames();
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            // Restart every 1024 ticks (1.024 s, inside the motion) so the profile stays active.
            k += 1;
            if k == 1024 {
                k = 0;
                ctl.reset();
            }
            black_box(ctl.step(black_box(&inputs[k])))
        })
    });
}

fn ticks(c: &mut Criterion) {
    bench_scheme::<2>(
        c,
        "servo_position/none",
        Scheme::ServoPosition,
        Correction::None,
    );
    bench_scheme::<2>(
        c,
        "servo_position/simple",
        Scheme::ServoPosition,
        Correction::Simple,
    );
    bench_scheme::<2>(
        c,
        "servo_position/full",
        Scheme::ServoPosition,
        Correction::Full,
    );
    bench_scheme::<2>(c, "tip_none/full", Scheme::TipNone, Correction::Full);
    bench_scheme::<2>(
        c,
        "double_lead/full",
        Scheme::PAPER_DOUBLE_LEAD,
        Correction::Full,
    );
    bench_scheme::<2>(
        c,
        "pd_forward/full",
        Scheme::PAPER_PD_FORWARD,
        Correction::Full,
    );
    let pi =
        StateSpace::<2, 1>::try_new([[1.0, 0.0], [0.0, 0.9]], [[1e-3], [0.1]], [2.0, 0.5], [1.0])
            .unwrap();
    bench_scheme::<2>(
        c,
        "custom2/full",
        Scheme::Custom {
            forward: pi,
            feedback: [1.0, 0.4, 0.04],
            anti_windup: AntiWindup::Clamp,
        },
        Correction::Full,
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = ticks
}
criterion_main!(benches);
