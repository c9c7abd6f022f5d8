//! The corrections: the simple one in closed form, the full one against the independent
//! reference (tests/data/feedforward/full_correction.csv: Eqs. 15–16 integrated by scipy's
//! solve_ivp, rtol 1e-12, atol 1e-14) on a 0.1 ms grid around the jumps and a 10 ms grid, the
//! refusals, and the profiles' derivatives against finite differences of the position.

use flexarm::command::{Profile, ProfileKind};
use flexarm::feedforward::{CorrectedCommand, Correction};
use flexarm::plant::{Apparatus, Arm};
use flexarm::scenario::Scenario;
use flexarm::{paper, RAD_PER_DEG};

const DEG: f64 = RAD_PER_DEG;
/// See `full_matches_the_independent_reference_fine_and_coarse`.
const REFERENCE_TOLERANCE_DEG: f64 = 1e-6;

fn quintic() -> Profile {
    Profile::quintic(45.0 * DEG, 1.75).unwrap()
}

#[test]
fn simple_is_command_plus_acceleration_over_omega_a_squared() {
    let app = paper::apparatus();
    let wa2 = app.arm.omega_a_rad_s().powi(2);
    for p in [
        quintic(),
        Profile::septic(-0.4, 2.0).unwrap(),
        Profile::quadratic_spline(45.0 * DEG, 1.75, 120.0 * DEG).unwrap(),
    ] {
        let c = CorrectedCommand::new(p, Correction::Simple, &app).unwrap();
        for i in 0..=400 {
            let t = -0.1 + i as f64 * 0.005;
            let (r, l) = (p.eval(t), p.eval_left(t));
            assert!((c.eval(t) - (r.position + r.acceleration / wa2)).abs() < 1e-14);
            assert!((c.eval_left(t) - (l.position + l.acceleration / wa2)).abs() < 1e-14);
        }
    }
}

#[test]
fn full_matches_the_independent_reference_fine_and_coarse() {
    let app = paper::apparatus();
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/feedforward/full_correction.csv");
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(path)
        .unwrap();
    let mut counts = std::collections::BTreeMap::new();
    let mut worst = 0.0f64;
    for rec in r.records() {
        let rec = rec.unwrap();
        let p = match &rec[0] {
            "fig08_quintic_full" => quintic(),
            "septic_full" => Profile::septic(45.0 * DEG, 1.75).unwrap(),
            other => panic!("{other}"),
        };
        let t: f64 = rec[2].parse().unwrap();
        let expected: f64 = rec[3].parse().unwrap();
        let c = CorrectedCommand::new(p, Correction::Full, &app).unwrap();
        let ours = c.eval(c.snap(t, 1e-12)) / DEG;
        // The reference's own error dominates: Eq. 16 needs ẍ_f, which Eq. 15 gives by dividing
        // by c twice, so x_f's global integration error (~1e-11 rad at rtol 1e-12) is amplified
        // by p²/ω_d² ≈ 200: about 1e-7 deg.
        let e = (ours - expected).abs();
        worst = worst.max(e);
        assert!(
            e < REFERENCE_TOLERANCE_DEG,
            "{} t={t}: {ours} vs {expected}",
            &rec[0]
        );
        *counts
            .entry(format!("{}/{}", &rec[0], &rec[1]))
            .or_insert(0) += 1;
    }
    assert_eq!(counts.len(), 4, "{counts:?}");
    eprintln!("full correction vs reference: worst {worst:e} deg");
}

/// The corrected command "raises" the command (Fig. 8): it leads the desired motion.
#[test]
fn full_correction_leads_the_command() {
    let app = paper::apparatus();
    let c = CorrectedCommand::new(quintic(), Correction::Full, &app).unwrap();
    let lead = (1..175)
        .map(|i| c.eval(i as f64 * 0.01) - quintic().eval(i as f64 * 0.01).position)
        .fold(f64::NEG_INFINITY, f64::max);
    // The velocity-lag term alone at peak speed: 1.875·45/1.75 deg/s / G ≈ 14.2 deg.
    assert!(lead / DEG > 10.0, "{}", lead / DEG);
}

#[test]
fn impulse_needing_corrections_are_refused_from_a_scenario() {
    let text = "[command]\nprofile = \"quadratic_spline\"\ndistance_deg = 45.0\nduration_s = 1.75\nacceleration_deg_s2 = 120.0\n[feedforward]\ncorrection = \"full\"\n";
    // The scenario parser refuses it, pointing at the key.
    let msg = Scenario::from_toml_str(text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("acceleration jumps") && msg.contains("`quintic` or `septic`"),
        "{msg}"
    );
    // A scenario built in code is refused by the builder, with the parser's message and key.
    let s = Scenario::paper_default();
    let e = s
        .to_builder()
        .correction(Correction::Full)
        .build()
        .unwrap_err();
    let flexarm::Error::InvalidScenario { key, message, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(key, "feedforward.correction");
    assert!(msg.contains(message.as_str()), "{msg} / {message}");
    // And by the simulation's own check (run::simulate builds this command first).
    let e = flexarm::feedforward::CorrectedCommand::new(
        s.command(),
        Correction::Full,
        &s.design_model(),
    )
    .unwrap_err();
    assert!(matches!(e, flexarm::Error::CorrectionNeedsImpulses { .. }));
    let text = "[command]\nprofile = \"ramp\"\ndistance_deg = 45.0\nduration_s = 1.5\n[feedforward]\ncorrection = \"simple\"\n";
    let msg = Scenario::from_toml_str(text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("velocity jumps"), "{msg}");
}

/// ζ_a = 0 (p = ∞): the full correction is the derivative combination D_s(s)(1 + s²/ω_a²)y_c.
#[test]
fn undamped_design_arm_uses_derivatives_up_to_snap() {
    let app = Apparatus {
        servo: paper::servo(),
        arm: Arm::new(0.6, 33.0, 0.0).unwrap(),
    };
    let p = Profile::septic(45.0 * DEG, 1.75).unwrap();
    let c = CorrectedCommand::new(p, Correction::Full, &app).unwrap();
    assert!(c.transient_rate_rad_s().is_none());
    let (g, tau, wa2) = (3.4, 0.005, 55.0);
    for t in [0.1, 0.5, 0.875, 1.3] {
        let d = p.eval(t);
        // x = y + ÿ/ω_a², y_cor = x + ẋ/G + τ ẍ/G
        let x = d.position + d.acceleration / wa2;
        let xd = d.velocity + d.jerk / wa2;
        let xdd = d.acceleration + d.snap / wa2;
        let expected = x + xd / g + tau * xdd / g;
        assert!((c.eval(t) - expected).abs() < 1e-14);
    }
    // A damped arm with tiny damping approaches it.
    let nearly = Apparatus {
        servo: app.servo,
        arm: Arm::new(0.6, 33.0, 1e-7).unwrap(),
    };
    let cn = CorrectedCommand::new(p, Correction::Full, &nearly).unwrap();
    assert!((cn.eval(0.5) - c.eval(0.5)).abs() < 1e-6);
}

/// Profile derivatives against finite differences of the analytic *position* (tests only):
/// central differences of order 1–4 with step h, error O(h²·y⁽ⁿ⁺²⁾) + rounding ε|y|/hⁿ.
#[test]
fn profile_derivatives_match_finite_differences_of_position() {
    let profiles = [
        Profile::ramp(0.7, 1.5).unwrap(),
        Profile::quadratic_spline(45.0 * DEG, 1.75, 120.0 * DEG).unwrap(),
        quintic(),
        Profile::septic(45.0 * DEG, 1.75).unwrap(),
    ];
    for p in profiles {
        let (bps, n) = p.breakpoints();
        for i in 1..60 {
            let t = p.duration_s() * (i as f64 + 0.41) / 61.0;
            let h = 2e-3;
            if bps[..n].iter().any(|b| (t - b).abs() < 3.0 * h) {
                continue; // the stencil must stay on one smooth piece
            }
            let y = |k: f64| p.eval(t + k * h).position;
            let fd = [
                (y(1.0) - y(-1.0)) / (2.0 * h),
                (y(1.0) - 2.0 * y(0.0) + y(-1.0)) / (h * h),
                (y(2.0) - 2.0 * y(1.0) + 2.0 * y(-1.0) - y(-2.0)) / (2.0 * h.powi(3)),
                (y(2.0) - 4.0 * y(1.0) + 6.0 * y(0.0) - 4.0 * y(-1.0) + y(-2.0)) / h.powi(4),
            ];
            let d = p.eval(t);
            let exact = [d.velocity, d.acceleration, d.jerk, d.snap];
            let all = p.eval_all(t);
            // truncation: h²/6·y⁽ⁿ⁺²⁾ (n=1), h²/12 (n=2), h²/4 (n=3), h²/6 (n=4); rounding ε·|y|/hⁿ.
            for order in 0..4 {
                let trunc = h * h * all[(order + 3).min(7)].abs();
                let round = 1e-15 * 2f64.powi(order as i32 * 2) / h.powi(order as i32 + 1);
                let tol = 2.0 * trunc + 50.0 * round + 1e-12;
                assert!(
                    (fd[order] - exact[order]).abs() < tol,
                    "{:?} order {} at t={t}: fd {} vs {} (tol {tol})",
                    p.kind(),
                    order + 1,
                    fd[order],
                    exact[order]
                );
            }
            if p.kind() == ProfileKind::Quintic {
                assert!(all[5] != 0.0);
            }
        }
    }
}
