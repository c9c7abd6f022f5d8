//! The controller in closed loop with the reference plant (tests/it/plant.rs).

use crate::plant::{step_velocity, tip_acceleration, State};
use flexarm_rt::discrete::StateSpace;
use flexarm_rt::saturation::AntiWindup;
use flexarm_rt::{Config, Controller, Correction, Inputs, Profile, Scheme, ServoArm, Status};

/// Runs `cfg` against the velocity-servo plant for `seconds`; the sensors read the plant
/// exactly (hub = x, deflection = y − x, accelerometer = ÿ). Returns the outputs' (t, r, y)
/// at every tick through `f`.
fn closed_loop<const N: usize>(
    cfg: Config<N>,
    seconds: f64,
    mut f: impl FnMut(f64, f64, f64, f64),
) {
    let plant = cfg.plant;
    let h = cfg.sample_s;
    let mut c = Controller::try_new(cfg).unwrap();
    let mut s: State = [0.0; 4];
    let n = (seconds / h).round() as u32;
    for k in 0..n {
        let out = c.step(&Inputs {
            hub_rad: s[0],
            deflection_rad: s[2] - s[0],
            accel_rad_s2: tip_acceleration(&plant, &s),
            sequence: k,
        });
        assert_eq!(out.status, Status::Running);
        f(out.t_s, out.reference_rad, s[2], out.drive);
        step_velocity(&plant, &mut s, out.drive, h);
    }
}

#[test]
fn double_lead_ramp_lag_is_v_times_2a_plus_1_over_g() {
    // Steady ramp of speed V: ẋ = u = V and ÿ = 0, ẏ = V, so r − y − 2aV = V/G:
    // lag = V (2a + 1/G) = 0.25 (0.4 + 1/3.4) = 0.1735 rad. The closed loop's transients have
    // decayed by t = 9 s (checked: the lag is constant to 1e-6 over the last second); the
    // velocity estimate's FOH error is O(T²): tolerance 1e-4 rad.
    let cfg: Config = Config::paper(
        Scheme::PAPER_DOUBLE_LEAD,
        Profile::ramp(2.5, 10.0).unwrap(),
        Correction::None,
    );
    let mut lag = 0.0;
    closed_loop(cfg, 9.0, |_, r, y, _| lag = r - y);
    let expect = 0.25 * (0.4 + 1.0 / 3.4);
    assert!((lag - expect).abs() < 1e-4, "{lag} vs {expect}");
}

#[test]
fn pd_forward_ramp_lag_is_v_over_g() {
    // With P-D forward and P-D² feedback, the steady ramp gives G (ERP + a1·0) = V with ÿ = 0:
    // lag = V/G = 0.0735 rad — the velocity term of the double lead is gone (Fig. 13's claim
    // "velocity lag significantly reduced").
    let cfg: Config = Config::paper(
        Scheme::PAPER_PD_FORWARD,
        Profile::ramp(2.5, 10.0).unwrap(),
        Correction::None,
    );
    // The loop keeps a lightly damped vibration (the paper's "some continuing vibration", about
    // ±2e-4 rad at 8 s), so the lag is averaged over t ∈ [5, 9] s: tolerance 1e-4 rad.
    let (mut sum, mut n) = (0.0, 0.0);
    closed_loop(cfg, 9.0, |t, r, y, _| {
        if t >= 5.0 {
            sum += r - y;
            n += 1.0;
        }
    });
    let lag = sum / n;
    let expect = 0.25 / 3.4;
    assert!((lag - expect).abs() < 1e-4, "{lag} vs {expect}");
}

#[test]
fn double_lead_reaches_the_paper_ramp_target() {
    // Fig. 11: ramp to 45 deg in 1.5 s with G = 3.4 is stable; the arm is near the target after
    // 4 s and settles (no growth): within 1 deg at 6 s.
    let deg = core::f64::consts::PI / 180.0;
    let cfg: Config = Config::paper(
        Scheme::PAPER_DOUBLE_LEAD,
        Profile::ramp(45.0 * deg, 1.5).unwrap(),
        Correction::None,
    );
    let mut last = 0.0;
    closed_loop(cfg, 6.0, |_, _, y, _| last = y);
    assert!((last - 45.0 * deg).abs() < 1.0 * deg, "{}", last / deg);
}

#[test]
fn uncompensated_tip_feedback_is_unstable_above_the_critical_gain() {
    // Eq. 17: G_L ≈ 0.15. G = 3.4 with u = G (r − y) oscillates with growing amplitude until
    // the velocity limit holds it in a limit cycle; G = 0.1 converges (slowly: the slow pole is
    // near −G and the arm mode barely damped), so its error must shrink from [10, 20] s to
    // [50, 60] s.
    let run = |g: f64| {
        let mut cfg: Config = Config::paper(
            Scheme::TipNone,
            Profile::step(0.1).unwrap(),
            Correction::None,
        );
        cfg.plant = ServoArm {
            gain_per_s: g,
            ..ServoArm::PAPER
        };
        // Let the unstable loop run into its limit cycle without tripping the watchdog.
        cfg.limits.hub_min_rad = -100.0;
        cfg.limits.hub_max_rad = 100.0;
        cfg.limits.deflection_max_rad = 100.0;
        cfg.limits.acceleration_max_rad_s2 = 1e6;
        let (mut early, mut late): (f64, f64) = (0.0, 0.0);
        closed_loop(cfg, 60.0, |t, r, y, _| {
            if (10.0..20.0).contains(&t) {
                early = early.max((r - y).abs());
            }
            if t > 50.0 {
                late = late.max((r - y).abs());
            }
        });
        (early, late)
    };
    let (e, l) = run(3.4);
    assert!(l > 0.1 && l >= 0.5 * e, "G = 3.4: {e} {l}");
    let (e, l) = run(0.1);
    assert!(l < 0.5 * e, "G = 0.1: {e} {l}");
}

#[test]
fn custom_with_double_lead_feedback_equals_double_lead() {
    // C(z) = 1 (no state, D = 1) and feedback [1, 2a, a²] is the double lead; same drive to
    // rounding.
    let p = Profile::quintic(0.8, 1.75).unwrap();
    let unit = StateSpace::<0, 1>::try_new([], [], [], [1.0]).unwrap();
    let custom: Config<0> = Config::paper(
        Scheme::Custom {
            forward: unit,
            feedback: [1.0, 0.4, 0.04],
            anti_windup: AntiWindup::Clamp,
        },
        p,
        Correction::None,
    );
    let dl: Config<0> = Config::paper(Scheme::DoubleLead { lead_s: 0.2 }, p, Correction::None);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    closed_loop(custom, 3.0, |_, _, _, u| a.push(u));
    closed_loop(dl, 3.0, |_, _, _, u| b.push(u));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-9);
    }
}

#[test]
fn anti_windup_limits_the_overshoot_of_an_integrating_compensator() {
    // A PI forward compensator C(z) = 1 + (T/τ_i)/(z − 1), τ_i = 0.5 s, on the double-lead
    // feedback, with a low velocity limit so that the step saturates. Conditional integration
    // must give less overshoot than no anti-windup.
    let t = 1e-3;
    let pi = StateSpace::<1, 1>::try_new([[1.0]], [[t]], [1.0 / 0.5], [1.0]).unwrap();
    let overshoot = |aw: AntiWindup| {
        let mut cfg: Config<1> = Config::paper(
            Scheme::Custom {
                forward: pi,
                feedback: [1.0, 0.4, 0.04],
                anti_windup: aw,
            },
            Profile::step(1.0).unwrap(),
            Correction::None,
        );
        cfg.velocity_limit_rad_s = 0.3;
        let mut peak: f64 = 0.0;
        closed_loop(cfg, 15.0, |_, _, y, _| peak = peak.max(y));
        peak - 1.0
    };
    let (with, without) = (overshoot(AntiWindup::Clamp), overshoot(AntiWindup::None));
    assert!(with < without, "{with} vs {without}");
}
