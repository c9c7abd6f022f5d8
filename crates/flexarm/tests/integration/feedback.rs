//! Arm-tip feedback (issue 4): frequency analysis against python-control, the closed-loop
//! realisation, the simulation against scipy, and properties on random loops.
//!
//! Reference data: `tests/data/feedback/loops.json` and `time_response.csv`, made by
//! `tests/data/feedback/make_reference.py` (python-control 0.10.2, numpy 2.4.6, scipy 1.17.1;
//! the versions are in the files).

fn simulate_loop(
    s: &flexarm::scenario::Scenario,
) -> Result<flexarm::response::SimResult, flexarm::Error> {
    flexarm::run::simulate(s).map(flexarm::run::Simulation::into_response)
}

use flexarm::feedback::{FeedbackScheme, TipFeedback};
use flexarm::freq::{self, analyze, LoopFactor, OpenLoop, Rooted, Verdict};
use flexarm::lti::{Complex, Tf};
use flexarm::scenario::Scenario;
use flexarm::{paper, Error};
use proptest::prelude::*;
use serde_json::Value;

/// Relative agreement with python-control where it is exact (both sides evaluate the same
/// polynomials in double precision; crossovers and poles are roots found to ~1e-13).
const REL: f64 = 1e-9;

fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/feedback")
}

fn loops() -> Vec<Value> {
    let text = std::fs::read_to_string(data_dir().join("loops.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["tools"]["control"], "0.10.2");
    v["loops"].as_array().unwrap().clone()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn complexes(v: &Value) -> Vec<Complex> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| Complex::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

fn open_loop(l: &Value) -> OpenLoop {
    OpenLoop {
        factors: vec![LoopFactor {
            label: l["name"].as_str().unwrap().into(),
            tf: Tf::new(floats(&l["num"]), floats(&l["den"])).unwrap(),
        }],
        gain_per_s: l["gain_per_s"].as_f64().unwrap(),
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300) || (a - b).abs() <= 1e-13
}

#[test]
fn frequency_response_matches_python_control() {
    for l in loops() {
        let tf = open_loop(&l).total();
        let r = Rooted::new(&tf);
        for (w, z) in floats(&l["omega_rad_s"])
            .into_iter()
            .zip(complexes(&l["response"]))
        {
            let v = r.eval(w);
            // Where L(jω) = 0 exactly (an imaginary-axis zero on the grid) both values are
            // rounding noise of the numerator's terms: allow 1e-14 of Σ|n_k|ω^k/|D(jω)|.
            let terms: f64 = tf
                .num()
                .coeffs()
                .iter()
                .enumerate()
                .map(|(k, c)| c.abs() * w.powi(k as i32))
                .sum();
            let noise = 1e-14 * terms / tf.den().eval_complex(Complex::new(0.0, w)).norm();
            assert!(
                (v - z).norm() <= REL * z.norm() + noise,
                "{}: L(j{w}) = {v} vs {z}",
                l["name"]
            );
        }
    }
}

#[test]
fn margins_match_python_control() {
    for l in loops() {
        let name = l["name"].as_str().unwrap();
        let a = analyze(&open_loop(&l)).unwrap();
        let wgc = floats(&l["gain_crossovers_rad_s"]);
        let pm = floats(&l["phase_margins_deg"]);
        assert_eq!(a.margins.gain_crossovers.len(), wgc.len(), "{name}");
        for (c, (w, p)) in a.margins.gain_crossovers.iter().zip(wgc.iter().zip(&pm)) {
            assert!(
                close(c.omega_rad_s, *w, REL),
                "{name}: ω_gc {} vs {w}",
                c.omega_rad_s
            );
            assert!(
                close(c.phase_margin_deg, *p, REL),
                "{name}: PM {} vs {p}",
                c.phase_margin_deg
            );
        }
        let wpc = floats(&l["phase_crossovers_rad_s"]);
        let gm = floats(&l["gain_margins"]);
        assert_eq!(a.margins.phase_crossovers.len(), wpc.len(), "{name}");
        for (c, (w, g)) in a.margins.phase_crossovers.iter().zip(wpc.iter().zip(&gm)) {
            assert!(
                close(c.omega_rad_s, *w, REL),
                "{name}: ω_pc {} vs {w}",
                c.omega_rad_s
            );
            assert!(
                close(c.gain_margin, *g, REL),
                "{name}: GM {} vs {g}",
                c.gain_margin
            );
        }
    }
}

#[test]
fn closed_loop_poles_and_verdicts_match_python_control() {
    for l in loops() {
        let name = l["name"].as_str().unwrap();
        let a = analyze(&open_loop(&l)).unwrap();
        let reference = complexes(&l["closed_loop_poles"]);
        assert_eq!(a.closed_loop_poles.len(), reference.len(), "{name}");
        let scale = reference.iter().map(|p| p.norm()).fold(1.0, f64::max);
        for p in &reference {
            let nearest = a
                .closed_loop_poles
                .iter()
                .map(|q| (q.complex() - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= REL * scale,
                "{name}: pole {p} missing ({nearest})"
            );
        }
        assert_eq!(a.stable, l["stable"].as_bool().unwrap(), "{name}");
        // The Nyquist count, computed without the poles, agrees with them.
        assert!(
            a.verdicts_agree,
            "{name}: {:?} vs {:?}",
            a.nyquist, a.verdict
        );
        let rhp = a.closed_loop_poles.iter().filter(|p| p.re > 0.0).count() as i64;
        assert_eq!(a.nyquist.closed_loop_rhp_poles, Some(rhp), "{name}");
        assert!((a.nyquist.winding_unrounded - a.nyquist.winding_unrounded.round()).abs() < 1e-6);
    }
}

/// python-control has no critical-gain routine; its gain margin at the phase crossover where
/// the root locus crosses the axis, times the design gain, is the critical gain.
#[test]
fn critical_gains_match_python_control_gain_margins() {
    // (loop, index of the phase crossover that bounds the stable range)
    let cases = [
        ("paper_none", 0),
        ("paper_none_g0.1", 0),
        ("third_order_routh", 0),
        ("third_order_routh_k10", 0),
        ("custom_lead_lag", 0),
        ("nonminimum_phase", 0),
        ("pd_forward_a2_0.01", 0),
    ];
    let all = loops();
    for (name, i) in cases {
        let l = all.iter().find(|l| l["name"] == name).unwrap();
        let ol = open_loop(l);
        let gs = freq::gain_stability(&ol.per_unit_gain().unwrap(), ol.gain_per_s);
        let expected = ol.gain_per_s * floats(&l["gain_margins"])[i];
        let k = gs.critical_gain_per_s.unwrap();
        assert!(close(k, expected, REL), "{name}: {k} vs {expected}");
    }
    // Gain ranges bounded below: the conditionally stable loop 2(s + 1)²/s³ (Routh: K > 0.5)
    // and the loop with an open-loop RHP pole (K > 2.5 = 10·0.25).
    for (name, lo) in [("conditionally_stable", 0.5), ("rhp_pole_stabilised", 2.5)] {
        let l = all.iter().find(|l| l["name"] == name).unwrap();
        let ol = open_loop(l);
        let gs = freq::gain_stability(&ol.per_unit_gain().unwrap(), ol.gain_per_s);
        assert_eq!(gs.stable_intervals.len(), 1, "{name}");
        assert!(
            close(gs.stable_intervals[0].lo_per_s, lo, REL),
            "{name}: {:?}",
            gs
        );
        assert_eq!(gs.stable_intervals[0].hi_per_s, None);
        assert_eq!(
            gs.critical_gain_per_s, None,
            "{name}: stable for every larger gain"
        );
    }
}

/// Regression for issue 4: the pd_forward loop has a gain crossover with a negative phase
/// margin (−43.5°) and python-control's summary `margin()` reports that one — yet the closed
/// loop is stable. Its P-D² zeros at ±5j make L(j5) = 0; python-control's real-crossing
/// polynomial has a root there which it drops only because rounding makes Re L(j5) = +4.6e-16.
/// We exclude it by construction, and the verdict comes from the closed-loop poles, confirmed
/// by the Nyquist count with the contour indented around ±5j.
#[test]
fn issue4_pd_forward_negative_phase_margin_yet_stable() {
    let l = loops()
        .into_iter()
        .find(|l| l["name"] == "paper_pd_forward")
        .unwrap();
    assert!(l["imaginary_axis_zeros"].as_bool().unwrap());
    let summary = &l["margin_summary_gm_pm_wpc_wgc"];
    assert!(
        summary[1].as_f64().unwrap() < 0.0,
        "python-control's summary PM is negative"
    );
    let lp = TipFeedback::new(paper::apparatus(), FeedbackScheme::PAPER_PD_FORWARD).unwrap();
    let a = lp.analyze().unwrap();
    assert!(a.stable && a.verdicts_agree);
    assert!(a
        .margins
        .gain_crossovers
        .iter()
        .any(|c| c.phase_margin_deg < 0.0));
    assert!(a.margins.phase_crossovers.is_empty());
    assert_eq!(a.margins.axis_zeros_rad_s.len(), 1);
    assert!((a.margins.axis_zeros_rad_s[0] - 5.0).abs() < 1e-12);
    assert_eq!(a.nyquist.indented_zeros.len(), 2);
    // The phase jumps by +180° across 5 rad/s.
    let r = Rooted::new(&lp.open_loop().total());
    let jump = (r.phase_rad(5.0 * (1.0 + 1e-9)) - r.phase_rad(5.0 * (1.0 - 1e-9))).to_degrees();
    assert!((jump - 180.0).abs() < 1e-4, "{jump}");
}

#[test]
fn paper_numbers() {
    let app = paper::apparatus();
    let none = TipFeedback::new(app, FeedbackScheme::None)
        .unwrap()
        .analyze()
        .unwrap();
    // G_L from the characteristic polynomial: the root crosses at ω_L just below ω_a.
    let gs = &none.gain_stability;
    let gl = gs.critical_gain_per_s.unwrap();
    let wl = gs.critical_omega_rad_s.unwrap();
    assert!((gl - 0.1484).abs() < 1e-4);
    assert!(wl < app.arm.omega_a_rad_s() && wl > 0.999 * app.arm.omega_a_rad_s());
    // |M| = |L₁(jω_L)| = 1/G_L; the asymptotic estimate |b|·|c| = (1/ω_a)·(1/2ζ_a) = 6.74.
    let m = gs.magnitude_per_unit_gain_at_critical.unwrap();
    assert!((m * gl - 1.0).abs() < 1e-12);
    assert!((m - 1.0 / (app.arm.omega_a_rad_s() * 2.0 * 0.01)).abs() < 0.01);
    assert!(!none.stable);
    let dl = TipFeedback::new(app, FeedbackScheme::PAPER_DOUBLE_LEAD)
        .unwrap()
        .analyze()
        .unwrap();
    assert!(dl.stable && dl.margins.min_phase_is_stationary);
    assert!((dl.margins.min_phase_deg + 148.17).abs() < 0.01);
    assert!((dl.margins.min_phase_rad_s - 8.254).abs() < 0.001);
}

#[test]
fn simulated_ramp_responses_match_scipy() {
    let text = std::fs::read_to_string(data_dir().join("time_response.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (scheme, key) in [
        (FeedbackScheme::PAPER_DOUBLE_LEAD, "double_lead"),
        (FeedbackScheme::PAPER_PD_FORWARD, "pd_forward"),
    ] {
        let s = Scenario::builder()
            .command(flexarm::command::Profile::ramp(45f64.to_radians(), 1.5).unwrap())
            .feedback(scheme)
            .duration_s(5.0)
            .step_s(0.01)
            .build()
            .unwrap();
        let r = simulate_loop(&s).unwrap();
        assert_eq!(r.t_s().len(), rows.len());
        let (cs, ca) = (
            col(&format!("{key}_servo_deg")),
            col(&format!("{key}_arm_deg")),
        );
        for (k, row) in rows.iter().enumerate() {
            // Both sides are exact for the ramp (matrix exponential, linear input between
            // samples); 1e-9 deg is rounding over 500 steps.
            assert!(
                (r.servo_rad()[k].to_degrees() - row[cs]).abs() < 1e-9,
                "{key} servo t={}",
                row[0]
            );
            assert!(
                (r.arm_rad()[k].to_degrees() - row[ca]).abs() < 1e-9,
                "{key} arm t={}",
                row[0]
            );
        }
    }
}

#[test]
fn unstable_loop_is_refused_with_poles_and_critical_gain() {
    let s = Scenario::builder()
        .feedback(FeedbackScheme::None)
        .build()
        .unwrap();
    let e = simulate_loop(&s).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::UnstableLoop { .. }), "{msg}");
    assert!(msg.contains("1.4101 ± 7.8077j"), "{msg}");
    assert!(msg.contains("0.1484"), "{msg}");
    // Through the dispatcher too.
    assert!(matches!(
        flexarm::run::simulate(&s).map(flexarm::run::Simulation::into_response),
        Err(Error::UnstableLoop { .. })
    ));
}

#[test]
fn below_the_critical_gain_the_uncompensated_loop_is_stable_and_finite() {
    let paper = Scenario::paper_default();
    let s = paper
        .to_builder()
        .plant(flexarm::plant::Apparatus {
            servo: flexarm::plant::Servo::new(0.005, 0.12).unwrap(),
            ..paper.plant()
        })
        .design_model(paper.design_model())
        .feedback(FeedbackScheme::None)
        .step_s(0.01)
        .build()
        .unwrap();
    let r = simulate_loop(&s).unwrap();
    assert!(r.arm_rad().iter().all(|v| v.is_finite()));
}

fn random_scheme() -> impl Strategy<Value = FeedbackScheme> {
    prop_oneof![
        Just(FeedbackScheme::None),
        (0.0f64..1.0).prop_map(|a| FeedbackScheme::DoubleLead { lead_s: a }),
        (0.0f64..1.0, 0.0f64..0.2).prop_map(|(a1, a2)| FeedbackScheme::PdForward {
            pd_s: a1,
            pd2_s2: a2
        }),
        (0.01f64..1.0, 0.001f64..0.05, 0.01f64..1.0, 0.001f64..0.05).prop_map(
            |(z1, p1, z2, p2)| {
                FeedbackScheme::Custom {
                    forward: Tf::new(vec![1.0, z1], vec![1.0, p1]).unwrap(),
                    feedback: Tf::new(vec![1.0, z2], vec![1.0, p2]).unwrap(),
                }
            }
        ),
    ]
}

fn random_plant() -> impl Strategy<Value = flexarm::plant::Apparatus> {
    (
        0.001f64..0.05,
        0.05f64..20.0,
        0.1f64..2.0,
        5.0f64..200.0,
        0.001f64..0.3,
    )
        .prop_map(|(tau, g, m, k, z)| flexarm::plant::Apparatus {
            servo: flexarm::plant::Servo::new(tau, g).unwrap(),
            arm: flexarm::plant::Arm::new(m, k, z).unwrap(),
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The eigenvalues of the realised closed loop are the roots of the characteristic
    /// polynomial D_L + N_L (same count, each a root to rounding).
    #[test]
    fn realised_poles_are_characteristic_roots(plant in random_plant(), scheme in random_scheme()) {
        let lp = TipFeedback::new(plant, scheme).unwrap();
        let Ok(cl) = lp.realize() else { return Ok(()); };
        let chi = lp.characteristic_polynomial();
        let poles = cl.poles().unwrap();
        prop_assert_eq!(poles.len(), chi.degree());
        for p in poles {
            let scale: f64 = chi.coeffs().iter().enumerate()
                .map(|(k, c)| c.abs() * p.norm().powi(k as i32)).sum();
            prop_assert!(chi.eval_complex(p).norm() <= 1e-8 * scale);
        }
    }

    /// The Nyquist count (contour indented around the integrator and any axis zeros) gives
    /// the same verdict as the closed-loop poles.
    #[test]
    fn nyquist_verdict_equals_pole_verdict(plant in random_plant(), scheme in random_scheme()) {
        let lp = TipFeedback::new(plant, scheme).unwrap();
        let a = lp.analyze().unwrap();
        if a.verdict != Verdict::Marginal {
            prop_assert!(a.verdicts_agree, "{:?} vs {:?}", a.nyquist, a.verdict);
            // Not only the verdict: Z = N + P is the number of poles in the right half-plane.
            let rhp = a.closed_loop_poles.iter().filter(|p| p.re > 0.0).count() as i64;
            prop_assert_eq!(a.nyquist.closed_loop_rhp_poles, Some(rhp), "{:?}", a.nyquist);
        }
    }

    /// With C(0) = H(0) = 1 and the integrator in the loop, the closed loop's DC gain from
    /// y_c to both the tip and the hub is 1 (no steady-state error to a constant command).
    #[test]
    fn closed_loop_dc_gain_is_one(plant in random_plant(), scheme in random_scheme()) {
        let lp = TipFeedback::new(plant, scheme).unwrap();
        let cl = lp.realize().unwrap();
        if freq::stability::verdict(&cl.poles().unwrap()) != Verdict::Stable {
            return Ok(());
        }
        let dc = cl.system().dc_gain().unwrap();
        prop_assert!((dc[(0, 0)] - 1.0).abs() < 1e-9, "hub {}", dc[(0, 0)]);
        prop_assert!((dc[(1, 0)] - 1.0).abs() < 1e-9, "tip {}", dc[(1, 0)]);
    }
}
