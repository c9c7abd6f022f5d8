//! Command generation: the corrections against the plant they invert.

use crate::plant::{step_position, State};
use flexarm_rt::{CommandGenerator, Correction, Profile, ServoArm};

const DEG: f64 = core::f64::consts::PI / 180.0;

/// Drives the servo-position plant with the generated command (RK4, step h, the command
/// sampled at h/2 for the midpoints) and returns the largest `|y − y_c|` over `[0, t_end]`.
///
/// The generator gives right-hand limits, so the RK4 step that ends at a jump of `y_cor` (for
/// the quintic: at t = T, where the jerk jumps) sees `y_cor(T⁺)` instead of `y_cor(T⁻)` in its
/// last stage: an O(h) artefact of this reference simulation after T.
fn tracking_error(profile: Profile, correction: Correction, h: f64, t_end: f64) -> f64 {
    let plant = ServoArm::PAPER;
    let mut g = CommandGenerator::try_new(profile, 0.0, correction, &plant, h / 2.0).unwrap();
    let mut s: State = [0.0; 4];
    let mut c0 = g.next();
    let mut worst: f64 = 0.0;
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        let c1 = g.next();
        let c2 = g.next();
        step_position(
            &plant,
            &mut s,
            [c0.conditioned_rad, c1.conditioned_rad, c2.conditioned_rad],
            h,
        );
        worst = worst.max((s[2] - c2.reference.position).abs());
        c0 = c2;
    }
    worst
}

#[test]
fn full_correction_makes_the_arm_follow_the_quintic() {
    // The full correction is the exact inverse of servo and arm (Eq. 11), so y = y_c from rest
    // for a profile continuous in acceleration. Residual: RK4 with h = 1e-4 s (h·196.5 = 0.02
    // for the fast servo pole: global error ~1e-9) plus the one-sample treatment of the jump of
    // y_cor at t = T; 1e-6 rad bounds both.
    let q = Profile::quintic(45.0 * DEG, 1.75).unwrap();
    // Up to the last step before T no jump is crossed except at 0 (handled exactly):
    // y = y_c to the RK4 error (h·196.5 = 0.02 for the fast servo pole: ~1e-9 globally).
    let before_end = tracking_error(q, Correction::Full, 1e-4, 1.7499);
    assert!(before_end < 1e-8, "before T: {before_end}");
    // After T only the O(h) end-point artefact remains: it halves with h (→ 0: exact inverse).
    let (e1, e2) = (
        tracking_error(q, Correction::Full, 1e-4, 3.0),
        tracking_error(q, Correction::Full, 5e-5, 3.0),
    );
    assert!(e1 < 1e-5 && (e2 / e1 - 0.5).abs() < 0.05, "{e1} {e2}");
    let s = Profile::septic(45.0 * DEG, 1.75).unwrap();
    // The septic's y_cor is continuous (jerk continuous): no artefact at all.
    let es = tracking_error(s, Correction::Full, 1e-4, 3.0);
    assert!(es < 1e-8, "septic: {es}");
    // Without the correction the same plant lags by degrees (velocity lag ≈ v/G).
    let none = tracking_error(q, Correction::None, 1e-4, 3.0);
    assert!(none > 2.0 * DEG, "none: {}", none / DEG);
}

#[test]
fn servo_velocity_lag_is_v_over_g() {
    // X/X_c = G/(τ_d s² + s + G) is type 1: a ramp of speed V is followed with the steady lag
    // V/G (the paper's E_ss = 30/G = 8.8 deg). Ramp of 0.2 rad/s; after 4 s the slow servo
    // pole (−3.46 rad/s) has decayed by e^{−13.8}: tolerance 1e-6 relative.
    let plant = ServoArm::PAPER;
    let h = 1e-3;
    let mut g = CommandGenerator::try_new(
        Profile::ramp(1.0, 5.0).unwrap(),
        0.0,
        Correction::None,
        &plant,
        h / 2.0,
    )
    .unwrap();
    let mut s: State = [0.0; 4];
    let mut c0 = g.next();
    for _ in 0..4000 {
        let c1 = g.next();
        let c2 = g.next();
        step_position(
            &plant,
            &mut s,
            [c0.conditioned_rad, c1.conditioned_rad, c2.conditioned_rad],
            h,
        );
        c0 = c2;
    }
    let lag = c0.reference.position - s[0];
    let expect = 0.2 / plant.gain_per_s;
    assert!(
        (lag - expect).abs() < 1e-6 * expect.max(1.0),
        "{lag} vs {expect}"
    );
    // In degrees at 30 deg/s: 30/3.4 = 8.82.
    assert!((30.0 / plant.gain_per_s - 8.8235).abs() < 1e-4);
}

#[test]
fn simple_correction_is_eq_13_at_every_sample() {
    // y_cor = y_c + (m/k) ÿ_c, with ÿ_c the right-hand limit; m/k = 0.6/33 s².
    let p = Profile::quadratic_spline(45.0 * DEG, 1.75, 120.0 * DEG).unwrap();
    let mut g =
        CommandGenerator::try_new(p, 0.1, Correction::Simple, &ServoArm::PAPER, 1e-3).unwrap();
    for _ in 0..2000 {
        let c = g.next();
        let d = p.eval(c.t_s);
        let expect = 0.1 + d.position + 0.6 / 33.0 * d.acceleration;
        assert!((c.conditioned_rad - expect).abs() < 1e-15, "t = {}", c.t_s);
    }
}

#[test]
fn full_correction_does_not_depend_on_the_sample_period() {
    // The samples are the exact y_cor(t_k⁺): generators at T and T/7 agree at common instants
    // to rounding (breakpoints inside an interval are split exactly).
    let p = Profile::quadratic_spline(45.0 * DEG, 1.75, 120.0 * DEG).unwrap();
    let plant = ServoArm::PAPER;
    let mut a = CommandGenerator::try_new(p, 0.0, Correction::Full, &plant, 7e-3).unwrap();
    let mut b = CommandGenerator::try_new(p, 0.0, Correction::Full, &plant, 1e-3).unwrap();
    for _ in 0..400 {
        let ca = a.next();
        let cb = b.next();
        for _ in 0..6 {
            b.next();
        }
        assert!((ca.t_s - cb.t_s).abs() < 1e-12);
        assert!(
            (ca.conditioned_rad - cb.conditioned_rad).abs() < 1e-9,
            "t = {}: {} vs {}",
            ca.t_s,
            ca.conditioned_rad,
            cb.conditioned_rad
        );
    }
}

/// The shaper stage is the sum of delayed unshaped commands: with impulse times on the tick grid
/// (`t_i = m_i T`), sample k of the shaped generator is `Σ A_i` times sample `k − m_i` of the
/// unshaped one (0 before it starts), for every correction — including the full correction of
/// the spline, whose lag jumps at every breakpoint of every shifted profile. Also its rate.
#[test]
fn shaped_samples_are_delayed_unshaped_samples() {
    use flexarm_rt::Shaper;
    let deg = core::f64::consts::PI / 180.0;
    let t = 1e-3;
    let shaper = Shaper::try_new(&[0.0, 0.25, 0.6], &[0.3, 0.45, 0.25], false).unwrap();
    let delays = [0usize, 250, 600];
    for profile in [
        Profile::quadratic_spline(45.0 * deg, 1.75, 120.0 * deg).unwrap(),
        Profile::quintic(45.0 * deg, 1.75).unwrap(),
    ] {
        for correction in [Correction::None, Correction::Simple, Correction::Full] {
            let mut plain =
                CommandGenerator::try_new(profile, 0.1, correction, &ServoArm::PAPER, t).unwrap();
            let mut shaped = CommandGenerator::try_new_shaped(
                profile,
                0.1,
                correction,
                &ServoArm::PAPER,
                t,
                shaper,
            )
            .unwrap();
            let base: Vec<_> = (0..3000).map(|_| plain.next()).collect();
            let mut worst = 0.0f64;
            for k in 0..3000 {
                let c = shaped.next();
                let (mut y, mut r, mut pos) = (0.1, 0.0, 0.1);
                for (&a, &m) in shaper.amplitudes().iter().zip(&delays) {
                    if k >= m {
                        y += a * (base[k - m].conditioned_rad - 0.1);
                        r += a * base[k - m].conditioned_rate_rad_s;
                        pos += a * (base[k - m].reference.position - 0.1);
                    }
                }
                worst = worst
                    .max((c.conditioned_rad - y).abs())
                    .max((c.conditioned_rate_rad_s - r).abs() * 1e-2)
                    .max((c.reference.position - pos).abs());
            }
            assert!(
                worst < 1e-12,
                "{:?}/{correction:?}: {worst}",
                profile.kind()
            );
        }
    }
}
