//! The watchdog: every fault kind, from the controller's point of view.

use flexarm_rt::{
    Channel, Config, Controller, Correction, Fault, Inputs, Profile, RawInputs, Scheme, Status,
};

fn controller(scheme: Scheme) -> Controller {
    Controller::try_new(Config::paper(
        scheme,
        Profile::quintic(0.8, 1.75).unwrap(),
        Correction::Full,
    ))
    .unwrap()
}

fn ok(k: u32) -> Inputs {
    Inputs {
        sequence: k,
        ..Inputs::default()
    }
}

#[test]
fn each_channel_reports_non_finite_and_out_of_range() {
    let cases = [
        (
            Inputs {
                hub_rad: f64::NAN,
                ..ok(9)
            },
            Fault::NonFinite {
                channel: Channel::Hub,
            },
        ),
        (
            Inputs {
                deflection_rad: f64::INFINITY,
                ..ok(9)
            },
            Fault::NonFinite {
                channel: Channel::Deflection,
            },
        ),
        (
            Inputs {
                accel_rad_s2: f64::NEG_INFINITY,
                ..ok(9)
            },
            Fault::NonFinite {
                channel: Channel::Acceleration,
            },
        ),
        (
            Inputs {
                hub_rad: 3.5,
                ..ok(9)
            },
            Fault::OutOfRange {
                channel: Channel::Hub,
            },
        ),
        (
            Inputs {
                deflection_rad: -0.2,
                ..ok(9)
            },
            Fault::OutOfRange {
                channel: Channel::Deflection,
            },
        ),
        (
            Inputs {
                accel_rad_s2: 60.0,
                ..ok(9)
            },
            Fault::OutOfRange {
                channel: Channel::Acceleration,
            },
        ),
    ];
    for (bad, fault) in cases {
        let mut c = controller(Scheme::TipNone);
        for k in 0..5 {
            c.step(&ok(k));
        }
        assert_eq!(c.step(&bad).status.fault(), Some(fault));
        // Latched: good readings afterwards do not clear it.
        assert_eq!(c.step(&ok(10)).status.fault(), Some(fault));
        c.reset();
        assert_eq!(c.step(&ok(0)).status, Status::Running);
    }
}

#[test]
fn a_code_above_4095_is_out_of_range() {
    let mut c = controller(Scheme::PAPER_DOUBLE_LEAD);
    let raw = RawInputs {
        hub_counts: 2048,
        strain_counts: 4096,
        accel_counts: 2048,
        sequence: 1,
    };
    // At rest the stop is immediate: Stopped on the same tick.
    assert_eq!(
        c.step_counts(&raw).status,
        Status::Stopped(Fault::OutOfRange {
            channel: Channel::Deflection
        })
    );
}

#[test]
fn velocity_stop_ramps_at_the_configured_rate() {
    // Tip held at 0 while the quintic runs: the command is G·(r − …) > 0 at t = 0.5 s. After the
    // fault it falls by rate·T = 10·1e-3 per tick and ends at exactly 0.
    let mut c = controller(Scheme::TipNone);
    let mut last = c.step(&ok(0));
    for k in 1..500 {
        last = c.step(&ok(k));
    }
    let v0 = last.drive;
    assert!(v0 > 0.05);
    let mut prev = v0;
    let mut ticks = 0;
    loop {
        let out = c.step(&Inputs {
            hub_rad: f64::NAN,
            ..ok(0)
        });
        ticks += 1;
        assert!(prev - out.drive <= 0.01 + 1e-15 && out.drive >= 0.0);
        prev = out.drive;
        if let Status::Stopped(_) = out.status {
            break;
        }
        assert!(ticks < 100_000);
    }
    assert_eq!(prev, 0.0);
    assert!((ticks as f64 - (v0 / 0.01).ceil()).abs() <= 1.0);
}

#[test]
fn position_mode_stops_with_zero_rate_and_a_held_position() {
    let mut c = controller(Scheme::ServoPosition);
    let mut last = c.step(&ok(0));
    for k in 1..700 {
        last = c.step(&ok(k));
    }
    let x0 = last.drive;
    let mut out = last;
    for _ in 0..5_000 {
        out = c.step(&ok(0)); // frame 0 repeated: stale after 2 repeats
    }
    assert!(matches!(out.status, Status::Stopped(Fault::Stale { .. })));
    let held = out.drive;
    assert!(held > x0); // it coasted forward while decelerating
    assert_eq!(c.step(&ok(0)).drive, held);
}
