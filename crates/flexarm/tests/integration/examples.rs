//! The runnable examples of `crates/flexarm/examples/` are run here: each file is a module
//! (`#[path]`), its computation is called and its numbers checked, and its `main` is run
//! (`cargo test` builds the examples as programs too, so they cannot rot).

#[path = "../../examples/fig08.rs"]
mod fig08;
mod fig08_checks {
    use super::fig08::*;

    /// Fig. 8: with the full correction (design model = plant) the arm follows the quintic;
    /// what is left after the motion is the exact simulation's discretisation error.
    #[test]
    fn fig08_has_no_residual_vibration() {
        let m = fig08().unwrap();
        assert!(m.residual_vibration_deg < 1e-3, "{m:?}");
        assert!(m.max_tracking_error_deg < 1e-3, "{m:?}");
        assert!(m.overshoot_deg < 1e-3, "{m:?}");
        main().unwrap();
    }
}

#[path = "../../examples/tip_feedback_design.rs"]
mod tip_feedback_design;
mod tip_feedback_design_checks {
    use super::tip_feedback_design::*;

    /// The designed double lead is stable (poles and Nyquist agree), meets the phase-margin
    /// target with the smallest lead of the scan, and the simulated ramp settles.
    #[test]
    fn the_designed_loop_is_stable() {
        let d = design().unwrap();
        assert!(d.analysis.stable && d.analysis.verdicts_agree);
        assert!(d.analysis.closed_loop_poles.iter().all(|p| p.re < 0.0));
        assert!(d.phase_margin_deg > 0.0, "{}", d.phase_margin_deg);
        assert!(d.phase_margin_deg >= TARGET_PHASE_MARGIN_DEG);
        // The smallest such lead of the scan: 0.25 s for this arm (0.20 s gives 50.7 deg).
        assert!((d.lead_s - 0.25).abs() < 1e-9, "{}", d.lead_s);
        assert!(d.metrics.residual_vibration_deg < 0.05, "{:?}", d.metrics);
        main().unwrap();
    }
}

#[path = "../../examples/payload_sweep.rs"]
mod payload_sweep;
mod payload_sweep_checks {
    use super::payload_sweep::*;

    /// The full correction cancels the residual vibration at the design mass (0.6 kg); for
    /// heavier payloads it grows with the payload error, for the simple and the full
    /// correction alike.
    #[test]
    fn residual_grows_with_the_payload_error() {
        let r = sweep().unwrap();
        assert_eq!(r.len(), CORRECTIONS.len());
        let full = &r[2];
        let design = MASSES_KG.iter().position(|m| *m == 0.6).unwrap();
        assert!(full[design] < 1e-3, "{full:?}");
        assert!(full.iter().all(|r| *r >= full[design]), "{full:?}");
        for row in &r[1..] {
            for i in design + 1..MASSES_KG.len() {
                assert!(row[i] > row[i - 1], "{row:?}");
            }
        }
        main().unwrap();
    }
}
