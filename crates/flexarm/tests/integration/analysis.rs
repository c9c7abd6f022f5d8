//! Issue 13: the robustness analysis (`freq::robustness`) against an independent tool.
//!
//! Reference data: `tests/data/analysis/reference.json`, made by
//! `tests/data/analysis/make_reference.py` (python-control 0.10.2, scipy 1.17.1, numpy 2.4.6),
//! which builds the loops from the physical parameters itself: the paper's three tip-feedback
//! loops and two generated ones. Our numbers are polynomial roots polished to adjacent floats;
//! theirs are python-control's margins (also from polynomial roots) and, for the peaks and the
//! bandwidth, a dense grid refined by an optimiser. Each tolerance below says why it is what it is.
//!
//! Where python-control is wrong or blind (the P-D² loop, whose zeros at ±5j put L(jω) through
//! the origin): see [`python_control_on_the_pd2_loop`].

use flexarm::feedback::{FeedbackScheme, TipFeedback};
use flexarm::freq::{self, Analysis, LoopFactor, OpenLoop};
use flexarm::lti::Tf;
use flexarm::paper;
use serde_json::Value;

/// The open-loop coefficients: both sides multiply the same few factors in double precision,
/// in a different order; a few ulps per product.
const COEFF_REL: f64 = 1e-12;
/// Crossover frequencies, phase margins and the delay margins derived from them:
/// python-control's `stability_margins` also takes roots of the crossover polynomials (numpy's
/// companion matrix, unpolished), so both are root-accurate; 1e-9 allows for its unpolished roots.
const MARGIN_REL: f64 = 1e-9;
/// Peak values Ms, Mt: the reference is a bounded Brent search (xatol 1e-12 in ln ω) around a
/// dense grid's best; at a maximum the value is flat, so a location error δ changes it by
/// O(δ²) — both values agree to rounding, 1e-9 leaves room for the optimiser's stopping rule.
const PEAK_REL: f64 = 1e-9;
/// Peak locations: at a flat maximum the objective cannot tell apart points closer than
/// ~√ε ≈ 1.5e-8 relative, so the optimiser places it no better than that (observed: ≤ 9e-10
/// on these loops); 1e-7.
const PEAK_OMEGA_REL: f64 = 1e-7;
/// Bandwidth: `control.bandwidth` finds the −3 dB point (exactly −3 dB, as we do) with scipy's
/// root finder on the frequency response, where the slope is steep, so it is root-accurate
/// (observed ≤ 2.2e-13); ours is a polynomial root polished by bisection. 1e-9.
const BANDWIDTH_REL: f64 = 1e-9;

fn reference() -> Value {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/analysis/reference.json");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    assert_eq!(v["tools"]["control"], "0.10.2");
    v
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(ours: f64, theirs: f64, rel: f64, what: &str) {
    assert!(
        (ours - theirs).abs() <= rel * theirs.abs().max(1e-300),
        "{what}: ours {ours}, python-control {theirs} (rel {:e})",
        ((ours - theirs) / theirs).abs()
    );
}

/// Our analysis of the reference's loop `name`: the paper's loops through `TipFeedback` (and
/// their coefficients checked against the script's), the generated ones from its coefficients.
fn ours(name: &str, r: &Value) -> Analysis {
    let scheme = match name {
        "uncompensated" => Some(FeedbackScheme::None),
        "double_lead" => Some(FeedbackScheme::PAPER_DOUBLE_LEAD),
        "pd_forward" => Some(FeedbackScheme::PAPER_PD_FORWARD),
        _ => None,
    };
    let (num, den) = (
        floats(&r["open_loop"]["num"]),
        floats(&r["open_loop"]["den"]),
    );
    match scheme {
        Some(s) => {
            let a = TipFeedback::new(paper::apparatus(), s)
                .unwrap()
                .analyze()
                .unwrap();
            // Normalise both to a monic denominator before comparing.
            let ol = &a.robustness.open_loop;
            let (lo, lt) = (*ol.den.last().unwrap(), *den.last().unwrap());
            assert_eq!(ol.num.len(), num.len(), "{name}: numerator degree");
            assert_eq!(ol.den.len(), den.len(), "{name}: denominator degree");
            for (o, t) in ol.num.iter().zip(&num) {
                if *t != 0.0 {
                    close(o / lo, t / lt, COEFF_REL, &format!("{name}: num"));
                }
            }
            for (o, t) in ol.den.iter().zip(&den) {
                if *t != 0.0 {
                    close(o / lo, t / lt, COEFF_REL, &format!("{name}: den"));
                }
            }
            a
        }
        None => freq::analyze(&OpenLoop {
            factors: vec![LoopFactor {
                label: name.into(),
                tf: Tf::new(num, den).unwrap(),
            }],
            gain_per_s: 1.0,
        })
        .unwrap(),
    }
}

/// Every loop of the reference: gain crossovers, phase margins, delay margins, Ms, Mt, the
/// bandwidth, and the disk margins' consistency with python-control's stability margin 1/Ms.
#[test]
fn robustness_matches_python_control() {
    let v = reference();
    for (name, r) in v["loops"].as_object().unwrap() {
        let a = ours(name, r);
        let rb = &a.robustness;
        let wgc = floats(&r["all_margins"]["wgc_rad_s"]);
        let pm = floats(&r["all_margins"]["pm_deg"]);
        let gc = &a.margins.gain_crossovers;
        assert_eq!(
            gc.len(),
            wgc.len(),
            "{name}: gain crossovers {gc:?} vs {wgc:?}"
        );
        for (i, c) in gc.iter().enumerate() {
            close(
                c.omega_rad_s,
                wgc[i],
                MARGIN_REL,
                &format!("{name}: ω_gc[{i}]"),
            );
            close(
                c.phase_margin_deg,
                pm[i],
                MARGIN_REL,
                &format!("{name}: PM[{i}]"),
            );
        }
        let dm = floats(&r["delay_margins_s"]);
        assert_eq!(rb.delay_margins_s.len(), dm.len());
        for (i, (o, t)) in rb.delay_margins_s.iter().zip(&dm).enumerate() {
            close(*o, *t, MARGIN_REL, &format!("{name}: delay margin[{i}]"));
        }
        let ms = r["sensitivity_peak"].as_f64().unwrap();
        close(
            rb.sensitivity_peak.value,
            ms,
            PEAK_REL,
            &format!("{name}: Ms"),
        );
        if r["sensitivity_peak_at_grid_end"].as_bool().unwrap() {
            // The supremum is the limit ω → ∞ (S → 1 for a strictly proper L); the grid only
            // approaches it.
            assert_eq!(rb.sensitivity_peak.omega_rad_s, f64::INFINITY, "{name}");
        } else {
            close(
                rb.sensitivity_peak.omega_rad_s,
                r["sensitivity_peak_rad_s"].as_f64().unwrap(),
                PEAK_OMEGA_REL,
                &format!("{name}: ω(Ms)"),
            );
        }
        // python-control's stability margin sm = min |1 + L| = 1/Ms (its own grid).
        let sm = r["stability_margins"]["sm"].as_f64().unwrap();
        if !r["sensitivity_peak_at_grid_end"].as_bool().unwrap() {
            close(
                1.0 / rb.sensitivity_peak.value,
                sm,
                1e-6,
                &format!("{name}: 1/Ms vs sm"),
            );
        }
        let mt = r["complementary_sensitivity_peak"].as_f64().unwrap();
        close(
            rb.complementary_sensitivity_peak.value,
            mt,
            PEAK_REL,
            &format!("{name}: Mt"),
        );
        close(
            rb.complementary_sensitivity_peak.omega_rad_s,
            r["complementary_sensitivity_peak_rad_s"].as_f64().unwrap(),
            PEAK_OMEGA_REL,
            &format!("{name}: ω(Mt)"),
        );
        close(
            rb.resonant_peak_db,
            20.0 * mt.log10(),
            PEAK_REL,
            &format!("{name}: resonant peak"),
        );
        close(
            rb.bandwidth_rad_s.unwrap(),
            r["bandwidth_rad_s"].as_f64().unwrap(),
            BANDWIDTH_REL,
            &format!("{name}: bandwidth"),
        );
        let m = rb.sensitivity_peak.value;
        if m > 1.0 {
            close(rb.disk_gain_margin.hi.unwrap(), m / (m - 1.0), 1e-15, name);
        }
    }
}

/// What python-control gets wrong on the P-D² loop (Fig. 13), whose zeros at ±5j put `L(j5)`
/// through the origin:
/// 1. with `a₂` one rounding below 0.04 (0.039999999999999994) its `stability_margins` reports
///    a **phase crossover at 5 rad/s with a gain margin of 6.1e14** — `L` passes through 0
///    there, not through −1 — because the root of its real-crossing polynomial is kept or
///    dropped on the sign of the rounding error in `Re L(j5)`. We exclude axis zeros by
///    construction: no phase crossover for either value of `a₂`;
/// 2. its summary margins pick the crossover with the least |PM|, −43.5° at 5.93 rad/s, for a
///    loop that is stable; `pm/wgc` from that summary (0.93 s with PM taken mod 360°) is not the
///    delay margin: the 377 rad/s crossover with PM 162.7° has only 7.53 ms. Our
///    `min_delay_margin_s` is that one.
#[test]
fn python_control_on_the_pd2_loop() {
    let v = reference();
    let nudged = &v["pd_forward_a2_nudged"];
    let a2 = nudged["a2_s2"].as_f64().unwrap();
    assert!(a2 != paper::PD2_S2 && (a2 - paper::PD2_S2).abs() < 1e-17);
    assert_eq!(
        floats(&nudged["wpc_rad_s"]).len(),
        1,
        "python-control's spurious crossover"
    );
    assert!(nudged["gm"][0].as_f64().unwrap() > 1e14);
    for pd2_s2 in [paper::PD2_S2, a2] {
        let scheme = FeedbackScheme::PdForward {
            pd_s: paper::PD_S,
            pd2_s2,
        };
        let a = TipFeedback::new(paper::apparatus(), scheme)
            .unwrap()
            .analyze()
            .unwrap();
        assert!(a.margins.phase_crossovers.is_empty(), "a2 = {pd2_s2}");
        assert_eq!(a.margins.axis_zeros_rad_s.len(), 1);
        assert!(a.stable);
        let gc = &a.margins.gain_crossovers;
        assert_eq!(gc.len(), 3);
        let rb = &a.robustness;
        let min = rb.min_delay_margin_s.unwrap();
        assert_eq!(min, rb.delay_margins_s[2]);
        assert!((min - 7.5289e-3).abs() < 1e-6, "{min}");
        // The negative-PM crossover's delay margin is a full turn less the overshoot.
        let c = &gc[1];
        let expect = (c.phase_margin_deg + 360.0).to_radians() / c.omega_rad_s;
        assert!((rb.delay_margins_s[1] - expect).abs() < 1e-15);
    }
    let summary = &v["loops"]["pd_forward"]["stability_margins"];
    assert!(summary["pm_deg"].as_f64().unwrap() < 0.0);
}

/// The closed forms through the whole analysis (`freq::analyze`): an integrator loop `K/s`
/// has the delay margin π/(2K) at its one crossover ω = K; `K/(s + a)` has Ms = 1 (at ∞) and
/// Mt = K/(K + a) (at 0).
#[test]
fn closed_forms_through_analyze() {
    let one = |num: Vec<f64>, den: Vec<f64>| {
        freq::analyze(&OpenLoop {
            factors: vec![LoopFactor {
                label: "L".into(),
                tf: Tf::new(num, den).unwrap(),
            }],
            gain_per_s: 1.0,
        })
        .unwrap()
    };
    for k in [0.5, 3.4, 40.0] {
        let a = one(vec![k], vec![0.0, 1.0]);
        let dm = a.robustness.min_delay_margin_s.unwrap();
        let exact = std::f64::consts::PI / (2.0 * k);
        assert!((dm - exact).abs() <= 1e-14 * exact, "{dm} vs {exact}");
        assert_eq!(a.robustness.delay_margins_s.len(), 1);
    }
    let (k, a) = (2.0, 3.0);
    let r = one(vec![k], vec![a, 1.0]).robustness;
    assert_eq!(r.sensitivity_peak.value, 1.0);
    assert_eq!(r.sensitivity_peak.omega_rad_s, f64::INFINITY);
    assert!((r.complementary_sensitivity_peak.value - k / (k + a)).abs() < 1e-15);
    assert_eq!(r.complementary_sensitivity_peak.omega_rad_s, 0.0);
    assert_eq!(
        r.min_delay_margin_s, None,
        "|L| < 1 everywhere: no crossover"
    );
}
