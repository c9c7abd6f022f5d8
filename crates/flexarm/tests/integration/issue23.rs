//! Issue 23 §4: the beam's modal loop with many modes. `[arm.beam] modes = 8` with the double
//! lead (and 7 modes with `lead_s = 0.01`) failed analyze, rootlocus, nichols, report and
//! /api/analyze with "Nyquist winding number not finite": the contour's closing arc lies at
//! 10³ times the largest root, where the degree-20 loop's polynomials overflow in plain
//! Horner. Evaluated balanced (in 1/s beyond |s| = 1), the Nyquist count is checked against
//! two independent counts of the closed loop's right-half-plane poles: the roots of D + N and
//! the eigenvalues of the realised state space.

use flexarm::feedback::ModalTipFeedback;
use flexarm::scenario::Scenario;

fn beam(modes: usize, lead_s: f64) -> Scenario {
    let text = format!(
        "[arm]\ndamping_ratio = 0.01\n[arm.beam]\nmodes = {modes}\n\
         [feedback]\nscheme = \"double_lead\"\nlead_s = {lead_s}\n"
    );
    Scenario::from_toml_str(&text, "beam.toml").unwrap()
}

#[test]
fn many_beam_modes_are_analysed_and_the_nyquist_count_matches_the_poles() {
    for (modes, lead_s) in [
        (1, 0.2),
        (4, 0.2),
        (6, 0.2),
        (7, 0.2),
        (8, 0.2),
        (7, 0.01),
        (8, 0.01),
    ] {
        let s = beam(modes, lead_s);
        let a = flexarm::run::analyze(&s)
            .unwrap_or_else(|e| panic!("{modes} modes, lead {lead_s} s: {e}"));
        assert!(a.verdicts_agree, "{modes} modes, lead {lead_s} s");
        let rhp_roots = a.closed_loop_poles.iter().filter(|p| p.re > 0.0).count() as i64;
        let modal = ModalTipFeedback::new(
            s.plant().servo,
            s.modal_beam().unwrap().clone(),
            s.feedback().unwrap().clone(),
        )
        .unwrap();
        let eig = modal.closed_loop_poles().unwrap();
        let rhp_eig = eig.iter().filter(|p| p.re > 0.0).count() as i64;
        assert_eq!(
            a.nyquist.closed_loop_rhp_poles,
            Some(rhp_roots),
            "{modes} modes, lead {lead_s} s: Nyquist against the roots of D + N"
        );
        assert_eq!(
            rhp_eig, rhp_roots,
            "{modes} modes, lead {lead_s} s: the state space's eigenvalues against D + N"
        );
        assert!(a.nyquist.winding_unrounded.is_finite());
        assert!((a.nyquist.winding_unrounded - a.nyquist.winding_unrounded.round()).abs() < 1e-6);
    }
}

/// Issue 23 §4: a message about a value the user never wrote (a beam's derived stiffness or
/// mass) names what the user gave and what to change.
#[test]
fn a_beam_whose_derived_arm_is_out_of_range_says_which_keys_move_it() {
    for (text, says) in [
        (
            "[arm.beam]\nyoungs_modulus_pa = 1.0\n",
            "its stiffness k = 3EI/L³ = E·b·h³/(4L³) must be at least 1e-6",
        ),
        (
            "[arm.beam]\npayload_kg = 5000.0\ndensity_kg_per_m3 = 1e5\nlength_m = 10.0\nwidth_m = 1.0\nthickness_m = 1.0\n",
            "its mass m = m_r + payload must be at most 10000",
        ),
    ] {
        let e = match Scenario::from_toml_str(text, "beam.toml") {
            Err(flexarm::Error::Scenario(e)) => e,
            other => panic!("{text}: {other:?}"),
        };
        assert!(e.message().contains(says), "{}", e.message());
        assert!(e.message().contains("change") || e.message().contains("raises"), "{}", e.message());
        assert_eq!(e.key(), "arm.beam", "{}", e.rendered());
    }
}
