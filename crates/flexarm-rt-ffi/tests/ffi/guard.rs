//! The C interface's guards: the ABI version and struct sizes `init` is called with, the sample
//! rate, errors that name a field with its value, the A/D rails, and the interrupt protocol the
//! header documents (an "interrupt" thread that alone touches the controller).
#![allow(unsafe_code)]
#![allow(clippy::undocumented_unsafe_blocks)] // test code: valid pointers unless said otherwise

use super::abi::{c_init, init, paper, ramp, zeroed};
use core::ffi::CStr;
use flexarm_rt::{Correction, Profile, Scheme};
use flexarm_rt_ffi::*;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

fn blank_error() -> FlexarmRtError {
    FlexarmRtError {
        code: -1,
        field: core::ptr::null(),
        row: 0,
        col: 0,
        value: 0.0,
    }
}

fn field_of(e: &FlexarmRtError) -> String {
    unsafe { CStr::from_ptr(e.field) }
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn another_headers_abi_version_or_sizes_are_refused() {
    let cfg = paper(Scheme::PAPER_DOUBLE_LEAD, ramp());
    let mut ctrl = zeroed();
    let (cs, fs) = (
        size_of::<FlexarmRtController>(),
        size_of::<FlexarmRtConfig>(),
    );
    assert_eq!(flexarm_rt_abi_version(), FLEXARM_RT_ABI_VERSION);
    let cases = [
        (FLEXARM_RT_ABI_VERSION + 1, cs, fs, "abi_version", 3.0),
        (
            FLEXARM_RT_ABI_VERSION,
            cs - 512,
            fs,
            "ctrl_size",
            (cs - 512) as f64,
        ),
        (
            FLEXARM_RT_ABI_VERSION,
            cs,
            fs - 8,
            "config_size",
            (fs - 8) as f64,
        ),
    ];
    for (version, csize, fsize, field, value) in cases {
        let mut e = blank_error();
        let rc = unsafe { flexarm_rt_init(version, ctrl.as_mut(), csize, &cfg, fsize, &mut e) };
        assert_eq!((rc, e.code), (FLEXARM_RT_ERROR_ABI_MISMATCH, rc), "{field}");
        assert_eq!((field_of(&e).as_str(), e.value), (field, value));
        // Nothing initialised: a step is refused.
        let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
        let rc = unsafe { flexarm_rt_step(ctrl.as_mut(), 0.0, 0.0, 0.0, 0, out.as_mut_ptr()) };
        assert_eq!(rc, FLEXARM_RT_ERROR_NOT_INITIALISED);
    }
    // The sizes examples/firmware/README.md states.
    assert_eq!((cs, fs), (1792, 640));
    assert_eq!(cs, 8 * FLEXARM_RT_CONTROLLER_WORDS);
    assert!(flexarm_rt_controller_size() <= cs);
    let mut ok = blank_error();
    assert_eq!(
        unsafe { c_init(ctrl.as_mut(), &cfg, &mut ok) },
        FLEXARM_RT_OK
    );
}

#[test]
fn a_sample_period_other_than_the_designs_is_refused() {
    let mut cfg = paper(Scheme::PAPER_DOUBLE_LEAD, ramp());
    assert_eq!((cfg.sample_rate_hz, cfg.sample_s), (1000, 1e-3));
    let mut ctrl = zeroed();
    // The timer runs at 500 Hz but the config still says 1 kHz (or the reverse).
    cfg.sample_s = 2e-3;
    let mut e = blank_error();
    let rc = unsafe { c_init(ctrl.as_mut(), &cfg, &mut e) };
    assert_eq!(
        (rc, field_of(&e).as_str(), e.value),
        (FLEXARM_RT_ERROR_OUT_OF_RANGE, "sample_s", 2e-3)
    );
    // One ulp off is refused too: the period is exactly 1.0 / sample_rate_hz.
    cfg.sample_s = f64::from_bits(1e-3_f64.to_bits() + 1);
    assert_eq!(init(&mut ctrl, &cfg).unwrap_err().1, "sample_s");
    cfg.sample_s = 1e-3;
    cfg.sample_rate_hz = 0;
    assert_eq!(
        init(&mut ctrl, &cfg).unwrap_err(),
        (FLEXARM_RT_ERROR_NOT_POSITIVE, "sample_rate_hz".into(), 0, 0)
    );
    // 300 Hz (a period that is no whole number of µs) has a C form; 333.3 Hz has none.
    let mut rt = RtConfig::paper(Scheme::TipNone, ramp(), Correction::None);
    rt.sample_s = 1.0 / 300.0;
    assert_eq!(
        FlexarmRtConfig::from_config(&rt).unwrap().sample_rate_hz,
        300
    );
    rt.sample_s = 1.0 / 333.3;
    assert!(FlexarmRtConfig::from_config(&rt)
        .unwrap_err()
        .contains("whole number of Hz"));
}

/// Every numeric field set to finite values a design might get wrong (0, negative, huge, tiny):
/// whenever `init` refuses, `error.field` is one of the struct's fields (never a parameter name
/// of flexarm-rt, never "config") and `error.value` is finite.
#[test]
fn every_refusal_names_a_config_field_with_a_finite_value() {
    let names: Vec<&str> = paper(Scheme::TipNone, ramp())
        .fields()
        .iter()
        .map(|(n, _)| *n)
        .collect();
    let bases = [
        paper(Scheme::PAPER_DOUBLE_LEAD, ramp()),
        paper(
            Scheme::PAPER_PD_FORWARD,
            Profile::quintic(0.5, 1.5).unwrap(),
        ),
        paper(
            Scheme::ServoPosition,
            Profile::quadratic_spline(0.5, 1.75, 2.0).unwrap(),
        ),
    ];
    let mut refused = 0;
    for base in bases {
        for (name, _) in base.fields() {
            for bad in [0.0, -1.0, -1e300, 1e300, 1e-300, 7.5] {
                let mut c = base;
                if !set_scalar(&mut c, name, bad) {
                    continue;
                }
                let mut ctrl = zeroed();
                let mut e = blank_error();
                if unsafe { c_init(ctrl.as_mut(), &c, &mut e) } == FLEXARM_RT_OK {
                    continue;
                }
                refused += 1;
                let f = field_of(&e);
                assert!(names.contains(&f.as_str()), "{name} = {bad}: field `{f}`");
                assert!(
                    e.value.is_finite(),
                    "{name} = {bad}: `{f}` value {}",
                    e.value
                );
            }
        }
    }
    assert!(
        refused > 60,
        "only {refused} refusals: the test spoils too little"
    );
    // The D/A range collapsed to a point: `dac_max`, with its value.
    let mut c = paper(Scheme::PAPER_DOUBLE_LEAD, ramp());
    c.dac_max = c.dac_min;
    let mut ctrl = zeroed();
    let mut e = blank_error();
    unsafe { c_init(ctrl.as_mut(), &c, &mut e) };
    assert_eq!(
        (e.code, field_of(&e).as_str(), e.value),
        (FLEXARM_RT_ERROR_OUT_OF_RANGE, "dac_max", -3.0)
    );
}

/// Sets a scalar field by name (`false` for a vector, a matrix or an enumeration).
fn set_scalar(c: &mut FlexarmRtConfig, name: &str, v: f64) -> bool {
    macro_rules! set {
        ($($f:ident),*) => {
            match name {
                $(stringify!($f) => c.$f = v,)*
                "sample_rate_hz" => c.sample_rate_hz = v.abs().min(1e9) as u32,
                "max_stale_ticks" => c.max_stale_ticks = v.abs().min(1e9) as u32,
                "shaper_impulses" => c.shaper_impulses = v.abs().min(1e9) as u32,
                _ => return false,
            }
        };
    }
    set!(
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
    true
}

/// The rails with the ranges `flexarm export` writes (flexarm::digital::controller_config: the
/// range checks 1.5 LSB inside each channel's full scale `±r`, the A/D `r/2048` per code, zero at
/// 2048): codes 0, 1 and 4095 of every channel latch its out-of-range fault; 2 and 4094 do not.
#[test]
fn rail_codes_fault_with_the_exported_ranges() {
    let mut c = paper(Scheme::TipNone, Profile::step(0.0).unwrap());
    let inside = |r: f64| r - 1.5 * 2.0 * r / 4096.0;
    for (scale, r) in [
        (&mut c.hub_units_per_count, 3.0),
        (&mut c.strain_units_per_count, 0.2),
        (&mut c.accel_units_per_count, 50.0),
    ] {
        *scale = 2.0 * r / 4096.0;
    }
    (c.hub_min_rad, c.hub_max_rad) = (-inside(3.0), inside(3.0));
    c.deflection_max_rad = inside(0.2);
    c.acceleration_max_rad_s2 = inside(50.0);
    let faults = [
        FLEXARM_RT_FAULT_OUT_OF_RANGE_HUB,
        FLEXARM_RT_FAULT_OUT_OF_RANGE_DEFLECTION,
        FLEXARM_RT_FAULT_OUT_OF_RANGE_ACCELERATION,
    ];
    for channel in 0..3 {
        for (code, faults_expected) in [
            (0u16, true),
            (1, true),
            (2, false),
            (4094, false),
            (4095, true),
        ] {
            let mut ctrl = zeroed();
            init(&mut ctrl, &c).unwrap();
            let mut codes = [2048u16; 3];
            codes[channel] = code;
            let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
            let o = unsafe {
                flexarm_rt_step_counts(
                    ctrl.as_mut(),
                    codes[0],
                    codes[1],
                    codes[2],
                    0,
                    out.as_mut_ptr(),
                );
                out.assume_init()
            };
            let want = if faults_expected {
                faults[channel]
            } else {
                FLEXARM_RT_FAULT_NONE
            };
            assert_eq!(o.fault, want, "channel {channel}, code {code}");
        }
    }
}

/// The protocol the header gives for a controller stepped from a timer interrupt: only the
/// "interrupt" (a thread here) touches the controller; it publishes state and fault through
/// atomics and performs a reset the main loop requests through a flag, at its next tick. The
/// main loop sees the fault, asks for a reset, and sees RUNNING again with no data race.
#[test]
fn an_interrupt_that_steps_while_the_main_loop_reads_status_and_resets() {
    let state = Arc::new(AtomicU32::new(u32::MAX));
    let fault = Arc::new(AtomicU32::new(u32::MAX));
    let reset_request = Arc::new(AtomicBool::new(false));
    let resets_done = Arc::new(AtomicU32::new(0));
    let (st, fa, rq, rd) = (
        state.clone(),
        fault.clone(),
        reset_request.clone(),
        resets_done.clone(),
    );
    let isr = std::thread::spawn(move || {
        let mut ctrl = zeroed();
        init(&mut ctrl, &paper(Scheme::TipNone, ramp())).unwrap();
        let mut out = core::mem::MaybeUninit::<FlexarmRtOutput>::uninit();
        let mut since_reset = 0;
        for k in 0u32..u32::MAX {
            if rq.swap(false, Ordering::AcqRel) {
                assert_eq!(unsafe { flexarm_rt_reset(ctrl.as_mut()) }, FLEXARM_RT_OK);
                rd.fetch_add(1, Ordering::AcqRel);
            }
            if rd.load(Ordering::Acquire) > 0 {
                since_reset += 1;
            }
            // A frame that repeats from tick 100 on until a reset: a stale fault.
            let seq = if rd.load(Ordering::Acquire) == 0 {
                k.min(100)
            } else {
                k
            };
            let o = unsafe {
                flexarm_rt_step(ctrl.as_mut(), 0.0, 0.0, 0.0, seq, out.as_mut_ptr());
                out.assume_init()
            };
            fa.store(o.fault, Ordering::Release);
            st.store(o.state, Ordering::Release);
            if since_reset > 1000 {
                break;
            }
            std::thread::yield_now();
        }
    });
    // The main loop: wait for the fault, then ask for a reset.
    while fault.load(Ordering::Acquire) != FLEXARM_RT_FAULT_STALE {
        std::thread::yield_now();
    }
    assert_ne!(state.load(Ordering::Acquire), FLEXARM_RT_STATE_RUNNING);
    reset_request.store(true, Ordering::Release);
    isr.join().unwrap();
    assert_eq!(resets_done.load(Ordering::Acquire), 1);
    assert_eq!(
        (state.load(Ordering::Acquire), fault.load(Ordering::Acquire)),
        (FLEXARM_RT_STATE_RUNNING, FLEXARM_RT_FAULT_NONE)
    );
}
