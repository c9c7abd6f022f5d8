//! Issue 13: `analyze` on a servo-position scenario (`freq::servo_position`) against
//! python-control and scipy.
//!
//! Reference data: `tests/data/analysis/servo_reference.json`, made by
//! `tests/data/analysis/make_servo_reference.py` (python-control 0.10.2, scipy 1.17.1,
//! numpy 2.4.6) from the physical parameters. The position loop's margins and bandwidth are
//! root-accurate on both sides; peaks are a dense grid refined by Brent on theirs.

use flexarm::feedforward::Correction;
use flexarm::freq::servo_position::analyze;
use flexarm::paper;
use flexarm::shaper::Impulses;
use serde_json::Value;

/// Crossovers, margins, delay margins, bandwidth: roots on both sides (theirs unpolished).
const MARGIN_REL: f64 = 1e-9;
/// Interior peaks (Ms of the position loop, the resonant peak of P): a flat maximum refined by
/// Brent on theirs, exact on ours; values agree to O(δ²).
const PEAK_REL: f64 = 1e-9;
/// Peaks at ω = 0 (the static gain 1): theirs is the grid's first point, 10⁻³ rad/s, where
/// `|P C Sh|` is `1 − O(10⁻⁷)` below the limit; ours is the limit. 10⁻⁶.
const PEAK_AT_ZERO_ABS: f64 = 1e-6;
/// The shaped peak: ours is grid-guarded (step π/(16 t₂)) and bisected on the analytic
/// derivative, theirs a 4× finer uniform grid refined by Brent; both near-flat maxima, 1e-9.
const SHAPED_PEAK_REL: f64 = 1e-9;

fn reference() -> Value {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/analysis/servo_reference.json");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    assert_eq!(v["tools"]["control"], "0.10.2");
    v
}

fn close(ours: f64, theirs: f64, rel: f64, what: &str) {
    assert!(
        (ours - theirs).abs() <= rel * theirs.abs().max(1e-300),
        "{what}: ours {ours}, reference {theirs} (rel {:e})",
        ((ours - theirs) / theirs).abs()
    );
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn position_loop_against_python_control() {
    let r = &reference()["position_loop"];
    let app = paper::apparatus();
    let a = analyze(&app, &app, Correction::None, &Impulses::identity()).unwrap();
    let l = &a.position_loop;
    assert_eq!(l.margins.gain_crossovers.len(), 1);
    assert!(l.margins.phase_crossovers.is_empty());
    let c = &l.margins.gain_crossovers[0];
    close(
        c.omega_rad_s,
        f(&r["gain_crossovers_rad_s"][0]),
        MARGIN_REL,
        "ω_gc",
    );
    close(
        c.phase_margin_deg,
        f(&r["phase_margins_deg"][0]),
        MARGIN_REL,
        "PM",
    );
    let rb = &l.robustness;
    close(
        rb.delay_margins_s[0],
        f(&r["delay_margins_s"][0]),
        MARGIN_REL,
        "delay margin",
    );
    close(
        rb.bandwidth_rad_s.unwrap(),
        f(&r["bandwidth_rad_s"]),
        MARGIN_REL,
        "bandwidth",
    );
    // Ms of a type-1 loop with PM ≈ 89°: reached as ω → ∞ is 1 — check where theirs says.
    let (ms, wms) = (f(&r["sensitivity_peak"]), f(&r["sensitivity_peak_rad_s"]));
    if rb.sensitivity_peak.omega_rad_s.is_finite() {
        close(rb.sensitivity_peak.value, ms, PEAK_REL, "Ms");
        close(rb.sensitivity_peak.omega_rad_s, wms, 1e-6, "Ms ω");
    } else {
        assert!(
            (rb.sensitivity_peak.value - ms).abs() < PEAK_AT_ZERO_ABS,
            "Ms at ∞"
        );
    }
    let mt = f(&r["complementary_sensitivity_peak"]);
    assert!(
        (rb.complementary_sensitivity_peak.value - mt).abs() < PEAK_AT_ZERO_ABS,
        "Mt"
    );
    let poles = r["closed_loop_poles"].as_array().unwrap();
    for (p, q) in l.closed_loop_poles.iter().zip(poles) {
        close(p.re, f(&q[0]), 1e-12, "pole");
    }
}

#[test]
fn command_to_tip_against_scipy() {
    let r = reference();
    let app = paper::apparatus();
    let zv = Impulses::new(
        &[
            f(&r["zv_shaper"]["times_s"][0]),
            f(&r["zv_shaper"]["times_s"][1]),
        ],
        &[
            f(&r["zv_shaper"]["amplitudes"][0]),
            f(&r["zv_shaper"]["amplitudes"][1]),
        ],
        false,
    )
    .unwrap();
    for (name, c) in [
        ("none", Correction::None),
        ("simple", Correction::Simple),
        ("full", Correction::Full),
    ] {
        let q = &r["command_to_tip"][name];
        let a = analyze(&app, &app, c, &Impulses::identity())
            .unwrap()
            .command_to_tip;
        let s = analyze(&app, &app, c, &zv).unwrap().command_to_tip;
        let at = f(&q["magnitude_at_omega_a"]);
        // The simple correction's zeros at ±jω_a: exactly 0 on theirs, rounding on ours.
        let abs = 1e-12;
        assert!(
            (a.magnitude_at_omega_a - at).abs() <= abs + 1e-12 * at,
            "{name} |·(jω_a)|"
        );
        let zat = f(&q["zv_magnitude_at_omega_a"]);
        assert!(
            (s.magnitude_at_omega_a - zat).abs() <= abs + 1e-12 * zat,
            "{name} ZV |·(jω_a)|"
        );
        for (ours, peak, w, what) in [
            (&a.peak, f(&q["peak"]), f(&q["peak_rad_s"]), "peak"),
            (&s.peak, f(&q["zv_peak"]), f(&q["zv_peak_rad_s"]), "ZV peak"),
        ] {
            if w <= 1.0001e-3 {
                // Theirs at the grid's first point: the static gain.
                assert!(
                    ours.value >= peak && ours.value - peak < PEAK_AT_ZERO_ABS,
                    "{name} {what}: {} vs {peak}",
                    ours.value
                );
            } else {
                let tol = if what == "peak" {
                    PEAK_REL
                } else {
                    SHAPED_PEAK_REL
                };
                close(ours.value, peak, tol, &format!("{name} {what}"));
            }
        }
        assert!(a.peak_is_exact && !s.peak_is_exact);
    }
}
