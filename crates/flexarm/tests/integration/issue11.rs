//! Issue 11 (hardening), the numerics: no hang on a compensator far outside the scale f64
//! resolves, and one stability decision shared by the analysis and the simulation.

use flexarm::feedback::TipFeedback;
use flexarm::freq::{self, LoopFactor, OpenLoop, Verdict};
use flexarm::lti::Tf;
use flexarm::scenario::Scenario;
use flexarm::Error;
use std::sync::mpsc;
use std::time::Duration;

/// A hang detector, not a speed test: each of these takes milliseconds; "never returns" was the
/// bug.
const HANG: Duration = Duration::from_secs(60);

/// Runs `f` on its own thread and fails if it has not returned within [`HANG`].
fn within_hang_guard<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(HANG)
        .unwrap_or_else(|_| panic!("{what}: no result within {HANG:?} (a hang)"))
}

const RAMP: &str = "[command]\nprofile = \"ramp\"\ndistance_deg = 45.0\nduration_s = 1.5\n";

fn custom(key_values: &str) -> String {
    format!("{RAMP}[feedback]\nscheme = \"custom\"\n{key_values}\n[simulation]\nduration_s = 2.0\n")
}

/// The issue's inputs: `analyze`, `bode` and `nyquist` ran for minutes on them. Each is now a
/// located parse error naming its key, before any numerics runs.
#[test]
fn issue11_extreme_compensators_are_refused_at_parse_promptly() {
    for (kv, key, words) in [
        (
            "forward_den = [1e-300, 1]",
            "feedback.forward_den",
            "negligible",
        ),
        (
            "forward_den = [1e-250, 1]",
            "feedback.forward_den",
            "negligible",
        ),
        (
            "forward_den = [1e-20, 1]",
            "feedback.forward_den",
            "negligible",
        ),
        (
            "forward_den = [1, 1e-300]",
            "feedback.forward_den",
            "leading coefficient",
        ),
        (
            "forward_num = [1e300, 1e300]",
            "feedback.forward_num",
            "gain",
        ),
        (
            "feedback_den = [1, 1e300]",
            "feedback.feedback_den",
            "negligible",
        ),
    ] {
        let text = custom(kv);
        let r = within_hang_guard(kv, move || {
            let r = Scenario::from_toml_str(&text, "s.toml");
            // Were it accepted, what the CLI would run must return too.
            r.map(|s| flexarm::run::analyze(&s).map(|_| ()))
        });
        match r {
            Err(Error::Scenario(e)) => {
                let column = kv.find('[').unwrap() + 1;
                assert_eq!(
                    (e.key(), e.line(), e.column()),
                    (key, 7, column),
                    "{}",
                    e.rendered()
                );
                // The raw coefficient range refuses most of these first; the scale check
                // behind it words its own message (the in-range `[1e-20, 1]` reaches it).
                assert!(
                    e.message().contains(words)
                        || e.message().contains("must be 0 or of magnitude"),
                    "{kv}: {}",
                    e.rendered()
                );
            }
            other => panic!("{kv}: expected a located error, got {other:?}"),
        }
    }
    // The same check holds the named schemes: `lead_s = 1e308` squares to ∞.
    let e = Scenario::from_toml_str(
        &format!("{RAMP}[feedback]\nscheme = \"double_lead\"\nlead_s = 1e308\n"),
        "s.toml",
    )
    .unwrap_err();
    let Error::Scenario(e) = e else { panic!("{e}") };
    assert_eq!(e.key(), "feedback.lead_s", "{}", e.rendered());
}

/// Ordinary and still-practical compensators pass the scale check: the paper's, a fourth-order
/// filter at 1000 rad/s, a gain of 10⁶, the P-D² term of the marginal example below.
#[test]
fn issue11_practical_compensators_pass_the_scale_check() {
    for kv in [
        "forward_num = [1, 0.2]\nforward_den = [1, 0.02]",
        "forward_den = [1, 4e-3, 6e-6, 4e-9, 1e-12]",
        "forward_num = [1e6]",
        "forward_den = [0, 1]",
        "feedback_num = [1, 0, 1e6]",
    ] {
        Scenario::from_toml_str(&custom(kv), "s.toml").unwrap_or_else(|e| panic!("{kv}: {e}"));
    }
}

/// Past the scale check (a loop built in code), every iterative part of the analysis — root
/// finding, eigenvalues and their balancing, the adaptive and guard grids, the crossover
/// bisections, the Nyquist contour — has an iteration bound: the analysis returns, with finite
/// numbers or an error.
#[test]
fn issue11_numerics_are_bounded_past_the_scale_check() {
    for (num, den) in [
        (vec![1.0], vec![1e-300, 1.0]),
        (vec![1.0], vec![1e-250, 1.0]),
        (vec![1e300, 1e300], vec![1.0]),
        (vec![1.0], vec![1.0, 1e-300]),
        (vec![1.0], vec![0.0, 1e-300]),
        (vec![1e300], vec![1.0]),
    ] {
        let what = format!("C = {num:?}/{den:?}");
        let r = within_hang_guard(&what, move || {
            let mut ol = OpenLoop::eq17(&flexarm::paper::apparatus());
            ol.factors.push(LoopFactor {
                label: "C".into(),
                tf: Tf::new(num, den).unwrap(),
            });
            freq::analyze_with_responses(&ol)
        });
        if let Ok((a, resp)) = r {
            assert!(
                a.closed_loop_poles.iter().all(|p| p.re.is_finite()),
                "{what}"
            );
            assert!(
                resp.total.magnitude.len() <= freq::response::MAX_POINTS,
                "{what}"
            );
        }
    }
}

fn uncompensated_at(gain_per_s: f64) -> Scenario {
    Scenario::from_toml_str(
        &format!("[servo]\ngain_per_s = {gain_per_s:?}\n{RAMP}[feedback]\nscheme = \"none\"\n[simulation]\nduration_s = 2.0\n"),
        "s.toml",
    )
    .unwrap()
}

/// Every judge of one scenario's loop says the same: `analyze`'s verdict, `run::stability`,
/// `TipFeedback::stability`, and whether `simulate` runs it (a marginal loop is refused as
/// `MarginalLoop`, an unstable one as `UnstableLoop`).
fn assert_one_decision(s: &Scenario) -> Verdict {
    let a = flexarm::run::analyze(s).unwrap();
    let st = flexarm::run::stability(s).unwrap();
    let tip = TipFeedback::new(s.plant(), s.feedback().unwrap().clone()).unwrap();
    let sim = flexarm::run::simulate(s);
    assert_eq!(a.stable, a.verdict == Verdict::Stable);
    assert_eq!(st.stable, a.stable, "{:?}", a.verdict);
    assert_eq!(tip.stability().unwrap().stable, a.stable);
    match a.verdict {
        Verdict::Stable => assert!(sim.is_ok(), "{:?}", sim.err()),
        Verdict::Marginal => assert!(
            matches!(sim, Err(Error::MarginalLoop { .. })),
            "{:?}",
            sim.err()
        ),
        Verdict::Unstable => assert!(
            matches!(sim, Err(Error::UnstableLoop { .. })),
            "{:?}",
            sim.err()
        ),
    }
    a.verdict
}

/// At the critical gain `analyze` reported, `analyze` said "not stable" and `simulate` ran.
#[test]
fn issue11_the_critical_gain_is_judged_once() {
    let gc = flexarm::run::analyze(&uncompensated_at(3.4))
        .unwrap()
        .gain_stability
        .critical_gain_per_s
        .unwrap();
    assert_eq!(
        assert_one_decision(&uncompensated_at(gc)),
        Verdict::Marginal
    );
    assert_eq!(
        assert_one_decision(&uncompensated_at(gc * 0.99)),
        Verdict::Stable
    );
    assert_eq!(
        assert_one_decision(&uncompensated_at(gc * 1.01)),
        Verdict::Unstable
    );
}

/// With `pd_s = pd2_s2 = 1e6`, `analyze` said marginal and `simulate` reported poles
/// "0.0000 ± 0.0010j in the right half-plane" (it judged the realised matrix's eigenvalues).
/// Since the input ranges of issue 11 such a loop is refused at its key before either runs
/// (`pd_s` ≤ 1e3 s); the one stability decision itself is checked at the exact critical gain
/// by `issue11_the_critical_gain_is_judged_once`.
#[test]
fn issue11_a_huge_pd_forward_is_marginal_everywhere() {
    let e = Scenario::from_toml_str(
        &format!("{RAMP}[feedback]\nscheme = \"pd_forward\"\npd_s = 1e6\npd2_s2 = 1e6\n[simulation]\nduration_s = 2.0\n"),
        "s.toml",
    )
    .unwrap_err();
    let Error::Scenario(e) = e else {
        panic!("expected a located error, got {e}")
    };
    assert_eq!(e.key(), "feedback.pd_s", "{}", e.rendered());
}

/// The tolerance's rounding term scales with the largest pole, its other term with each pole's
/// own modulus: a fast compensator pole (here 8.3·10⁷ rad/s) does not make the lightly damped arm
/// mode (Re p ≈ −0.024 1/s at G = 0.1 1/s) "marginal", as a tolerance of 10⁻⁹ times the largest modulus would.
#[test]
fn issue11_a_fast_compensator_pole_leaves_the_arm_mode_stable() {
    let s = Scenario::from_toml_str(
        &format!("[servo]\ngain_per_s = 0.1\n{RAMP}[feedback]\nscheme = \"custom\"\nforward_den = [1, 1.2e-8]\n[simulation]\nduration_s = 2.0\n"),
        "s.toml",
    )
    .unwrap();
    assert_eq!(assert_one_decision(&s), Verdict::Stable);
    let a = flexarm::run::analyze(&s).unwrap();
    let slow = a
        .closed_loop_poles
        .iter()
        .map(|p| p.re.abs())
        .fold(f64::INFINITY, f64::min);
    let fast = a
        .closed_loop_poles
        .iter()
        .map(|p| p.natural_frequency_rad_s)
        .fold(0.0, f64::max);
    assert!(
        slow < 1e-9 * fast,
        "the case the test is about: {slow} vs {fast}"
    );
}
