//! The C functions called as C calls them (through raw pointers): refusals of bad pointers and
//! storage, every bad field named, the tick equal to flexarm-rt's own, faults and reset.
#![allow(unsafe_code)]
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call passes valid pointers unless the test says otherwise

use core::ffi::CStr;
use flexarm_rt::{Correction, Inputs, Profile, Scheme};
use flexarm_rt_ffi::*;

pub(crate) fn paper(scheme: Scheme<FLEXARM_RT_FORWARD_ORDER>, profile: Profile) -> FlexarmRtConfig {
    FlexarmRtConfig::from_config(&RtConfig::paper(scheme, profile, Correction::Full)).unwrap()
}

pub(crate) fn ramp() -> Profile {
    Profile::ramp(0.5, 1.0).unwrap()
}

pub(crate) fn zeroed() -> Box<FlexarmRtController> {
    Box::new(FlexarmRtController {
        words: [0; FLEXARM_RT_CONTROLLER_WORDS],
    })
}

pub(crate) fn init(
    ctrl: &mut FlexarmRtController,
    cfg: &FlexarmRtConfig,
) -> Result<(), (i32, String, u32, u32)> {
    let mut e = FlexarmRtError {
        code: -1,
        field: core::ptr::null(),
        row: 0,
        col: 0,
        value: 0.0,
    };
    let rc = unsafe { c_init(ctrl, cfg, &mut e) };
    if rc == FLEXARM_RT_OK {
        return Ok(());
    }
    assert_eq!(rc, e.code);
    let field = unsafe { CStr::from_ptr(e.field) }
        .to_str()
        .unwrap()
        .to_string();
    Err((rc, field, e.row, e.col))
}

/// `FLEXARM_RT_INIT(ctrl, cfg, error)` as the header's macro expands it.
pub(crate) unsafe fn c_init(
    ctrl: *mut FlexarmRtController,
    cfg: *const FlexarmRtConfig,
    error: *mut FlexarmRtError,
) -> i32 {
    unsafe {
        flexarm_rt_init(
            FLEXARM_RT_ABI_VERSION,
            ctrl,
            size_of::<FlexarmRtController>(),
            cfg,
            size_of::<FlexarmRtConfig>(),
            error,
        )
    }
}

pub(crate) fn c_str(p: *const core::ffi::c_char) -> String {
    unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_string()
}

#[test]
fn bad_pointers_and_storage_are_refused() {
    let cfg = paper(Scheme::PAPER_DOUBLE_LEAD, ramp());
    let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
    let mut c = zeroed();
    unsafe {
        assert_eq!(
            flexarm_rt_step(c.as_mut(), 0.0, 0.0, 0.0, 0, out.as_mut_ptr()),
            FLEXARM_RT_ERROR_NOT_INITIALISED
        );
        assert_eq!(
            flexarm_rt_step(core::ptr::null_mut(), 0.0, 0.0, 0.0, 0, out.as_mut_ptr()),
            FLEXARM_RT_ERROR_NULL_POINTER
        );
        assert_eq!(
            flexarm_rt_step(c.as_mut(), 0.0, 0.0, 0.0, 0, core::ptr::null_mut()),
            FLEXARM_RT_ERROR_NULL_POINTER
        );
        assert_eq!(
            flexarm_rt_reset(core::ptr::null_mut()),
            FLEXARM_RT_ERROR_NULL_POINTER
        );
        assert_eq!(
            c_init(core::ptr::null_mut(), &cfg, core::ptr::null_mut()),
            FLEXARM_RT_ERROR_NULL_POINTER
        );
        assert_eq!(
            c_init(c.as_mut(), core::ptr::null(), core::ptr::null_mut()),
            FLEXARM_RT_ERROR_NULL_POINTER
        );
        // Storage 4 bytes off its alignment.
        let misaligned = (c.as_mut() as *mut FlexarmRtController)
            .cast::<u8>()
            .add(4)
            .cast::<FlexarmRtController>();
        assert_eq!(flexarm_rt_reset(misaligned), FLEXARM_RT_ERROR_MISALIGNED);
    }
    // A failed init leaves the storage unusable, even after a successful one.
    init(&mut c, &cfg).unwrap();
    let mut bad = cfg;
    bad.sample_s = -1.0;
    assert!(init(&mut c, &bad).is_err());
    unsafe {
        assert_eq!(
            flexarm_rt_step(c.as_mut(), 0.0, 0.0, 0.0, 0, out.as_mut_ptr()),
            FLEXARM_RT_ERROR_NOT_INITIALISED
        );
    }
    assert!(flexarm_rt_controller_size() <= 8 * FLEXARM_RT_CONTROLLER_WORDS);
}

/// Sets the field `name` to a bad value: NaN for a number (entry [1][2] of `forward_a`, [1] of a
/// vector), 99 for an enumeration.
fn spoil(c: &mut FlexarmRtConfig, name: &str) {
    macro_rules! numbers {
        ($($f:ident),*) => {
            match name {
                $(stringify!($f) => c.$f = f64::NAN,)*
                "forward_a" => c.forward_a[1][2] = f64::NAN,
                "forward_b" => c.forward_b[1] = f64::NAN,
                "forward_c" => c.forward_c[1] = f64::NAN,
                "feedback" => c.feedback[1] = f64::NAN,
                "scheme" => c.scheme = 99,
                "sample_rate_hz" => c.sample_rate_hz = 0,
                "correction" => c.correction = 99,
                "profile" => c.profile = 99,
                "anti_windup" => c.anti_windup = 99,
                "velocity_estimate" => c.velocity_estimate = 99,
                "shaper_impulses" => c.shaper_impulses = 99,
                "shaper_times_s" => c.shaper_times_s[1] = f64::NAN,
                "shaper_amplitudes" => c.shaper_amplitudes[1] = f64::NAN,
                other => panic!("no bad value for `{other}`"),
            }
        };
    }
    numbers!(
        sample_s,
        time_constant_s,
        gain_per_s,
        mass_kg,
        stiffness_n_per_m,
        damping_ratio,
        distance_rad,
        duration_s,
        acceleration_rad_s2,
        start_rad,
        lead_s,
        pd_s,
        pd2_s2,
        derivative_filter_rad_s,
        forward_d,
        velocity_limit_rad_s,
        dac_min,
        dac_max,
        velocity_corner_rad_s,
        hub_min_rad,
        hub_max_rad,
        deflection_max_rad,
        acceleration_max_rad_s2,
        stop_rate_rad_s2,
        hub_units_per_count,
        hub_zero_counts,
        strain_units_per_count,
        strain_zero_counts,
        accel_units_per_count,
        accel_zero_counts
    );
}

#[test]
fn every_bad_field_is_named() {
    let custom = Scheme::Custom {
        forward: flexarm_rt::discrete::StateSpace::try_new(
            [
                [0.5, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0],
                [0.0; 4],
                [0.0; 4],
            ],
            [[1.0], [0.0], [0.0], [0.0]],
            [1.0, 0.0, 0.0, 0.0],
            [0.0],
        )
        .unwrap(),
        feedback: [1.0, 0.4, 0.04],
        anti_windup: flexarm_rt::saturation::AntiWindup::Clamp,
    };
    let spline = Profile::quadratic_spline(0.5, 1.75, 2.0).unwrap();
    let mut checked = 0;
    for (name, _) in paper(Scheme::TipNone, ramp()).fields() {
        if name == "max_stale_ticks" {
            continue; // every u32 is a valid limit
        }
        // A configuration whose scheme and profile use the field.
        let mut c = match name {
            "lead_s" => paper(Scheme::PAPER_DOUBLE_LEAD, ramp()),
            "pd_s" | "pd2_s2" | "derivative_filter_rad_s" => {
                paper(Scheme::PAPER_PD_FORWARD, ramp())
            }
            "forward_a" | "forward_b" | "forward_c" | "forward_d" | "feedback" | "anti_windup" => {
                paper(custom, ramp())
            }
            "acceleration_rad_s2" => paper(Scheme::TipNone, spline),
            "shaper_impulses" | "shaper_times_s" | "shaper_amplitudes" => {
                let mut c = paper(Scheme::TipNone, ramp());
                c.shaper_impulses = 2;
                c.shaper_times_s[1] = 0.4;
                c.shaper_amplitudes[..2].copy_from_slice(&[0.5, 0.5]);
                c
            }
            _ => paper(Scheme::TipNone, ramp()),
        };
        let mut ctrl = zeroed();
        init(&mut ctrl, &c).unwrap_or_else(|e| panic!("the valid base for `{name}`: {e:?}"));
        spoil(&mut c, name);
        let (code, field, row, col) = init(&mut ctrl, &c).expect_err(name);
        assert_eq!(field, name, "{}", c_str(flexarm_rt_error_name(code)));
        match name {
            "forward_a" => assert_eq!((code, row, col), (FLEXARM_RT_ERROR_NON_FINITE_ENTRY, 1, 2)),
            "forward_d" => assert_eq!((code, row, col), (FLEXARM_RT_ERROR_NON_FINITE_ENTRY, 0, 0)),
            "forward_b" | "forward_c" | "feedback" | "shaper_times_s" | "shaper_amplitudes" => {
                assert_eq!((code, row, col), (FLEXARM_RT_ERROR_NON_FINITE_ENTRY, 0, 1))
            }
            "scheme" | "correction" | "profile" | "anti_windup" | "velocity_estimate" => {
                assert_eq!(code, FLEXARM_RT_ERROR_UNKNOWN_VALUE)
            }
            "shaper_impulses" => assert_eq!(code, FLEXARM_RT_ERROR_OUT_OF_RANGE),
            "sample_rate_hz" => assert_eq!(code, FLEXARM_RT_ERROR_NOT_POSITIVE),
            _ => assert_eq!(code, FLEXARM_RT_ERROR_NON_FINITE, "{name}"),
        }
        checked += 1;
    }
    assert_eq!(checked, 43);
    // A value that is finite but out of range, with the value reported.
    let mut c = paper(Scheme::PAPER_DOUBLE_LEAD, ramp());
    c.lead_s = -0.2;
    let mut ctrl = zeroed();
    assert_eq!(
        init(&mut ctrl, &c).unwrap_err(),
        (FLEXARM_RT_ERROR_NOT_POSITIVE, "lead_s".into(), 0, 0)
    );
    c.lead_s = 0.2;
    c.dac_max = c.dac_min;
    assert_eq!(init(&mut ctrl, &c).unwrap_err().1, "dac_max");
}

#[test]
fn the_c_tick_is_flexarm_rts_tick() {
    for scheme in [
        Scheme::ServoPosition,
        Scheme::TipNone,
        Scheme::PAPER_DOUBLE_LEAD,
        Scheme::PAPER_PD_FORWARD,
    ] {
        let rt_cfg = RtConfig::paper(
            scheme,
            Profile::quintic(0.5, 1.5).unwrap(),
            Correction::Full,
        );
        let c = FlexarmRtConfig::from_config(&rt_cfg).unwrap();
        assert_eq!(
            c.to_config().unwrap().0,
            rt_cfg,
            "{scheme:?}: the C form round-trips"
        );
        let mut ctrl = zeroed();
        init(&mut ctrl, &c).unwrap();
        let mut rt = RtController::try_new(rt_cfg).unwrap();
        for k in 0..2000u32 {
            // A plausible tip motion lagging the command.
            let t = f64::from(k) * 1e-3;
            let (hub, defl, acc) = (
                0.3 * (t / 1.5).min(1.0),
                0.01 * (5.0 * t).sin(),
                -0.25 * (5.0 * t).sin(),
            );
            let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
            let rc = unsafe { flexarm_rt_step(ctrl.as_mut(), hub, defl, acc, k, out.as_mut_ptr()) };
            assert_eq!(rc, FLEXARM_RT_OK);
            let want = rt.step(&Inputs {
                hub_rad: hub,
                deflection_rad: defl,
                accel_rad_s2: acc,
                sequence: k,
            });
            assert_eq!(
                unsafe { out.assume_init() },
                FlexarmRtOutput::from(want),
                "{scheme:?} tick {k}"
            );
        }
    }
}

#[test]
fn faults_are_reported_and_reset_clears_them() {
    let mut ctrl = zeroed();
    init(&mut ctrl, &paper(Scheme::TipNone, ramp())).unwrap();
    let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
    let mut status = FlexarmRtStatus {
        state: 99,
        fault: 99,
        stale_ticks: 99,
    };
    unsafe {
        for k in 0..10 {
            flexarm_rt_step(ctrl.as_mut(), 0.0, 0.0, 0.0, k, out.as_mut_ptr());
        }
        // Three repeats of frame 9 (max_stale_ticks = 2).
        for _ in 0..3 {
            flexarm_rt_step(ctrl.as_mut(), 0.0, 0.0, 0.0, 9, out.as_mut_ptr());
        }
        let o = out.assume_init();
        assert_eq!(
            (o.state, o.fault),
            (FLEXARM_RT_STATE_STOPPING, FLEXARM_RT_FAULT_STALE)
        );
        assert_eq!(flexarm_rt_status(ctrl.as_mut(), &mut status), FLEXARM_RT_OK);
        assert_eq!(
            status,
            FlexarmRtStatus {
                state: FLEXARM_RT_STATE_STOPPING,
                fault: FLEXARM_RT_FAULT_STALE,
                stale_ticks: 3
            }
        );
        // A NaN reading after reset: the non-finite hub fault.
        assert_eq!(flexarm_rt_reset(ctrl.as_mut()), FLEXARM_RT_OK);
        flexarm_rt_status(ctrl.as_mut(), &mut status);
        assert_eq!(status.state, FLEXARM_RT_STATE_RUNNING);
        flexarm_rt_step(ctrl.as_mut(), f64::NAN, 0.0, 0.0, 1, out.as_mut_ptr());
        assert_eq!(out.assume_init().fault, FLEXARM_RT_FAULT_NON_FINITE_HUB);
        // An A/D code above 4095.
        flexarm_rt_reset(ctrl.as_mut());
        flexarm_rt_step_counts(ctrl.as_mut(), 2048, 2048, 5000, 1, out.as_mut_ptr());
        assert_eq!(
            out.assume_init().fault,
            FLEXARM_RT_FAULT_OUT_OF_RANGE_ACCELERATION
        );
    }
    assert_eq!(
        c_str(flexarm_rt_fault_name(
            FLEXARM_RT_FAULT_OUT_OF_RANGE_ACCELERATION
        )),
        "out_of_range_acceleration"
    );
    assert_eq!(
        c_str(flexarm_rt_error_name(FLEXARM_RT_ERROR_SPLINE_TOO_SLOW)),
        "spline_too_slow"
    );
    assert_eq!(c_str(flexarm_rt_error_name(12345)), "unknown");
    assert_eq!(c_str(flexarm_rt_version()), env!("CARGO_PKG_VERSION"));
}
