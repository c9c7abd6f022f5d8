//! What the tip accelerometer adds to the identification at 1 % noise (docs/identification.md,
//! "With the tip accelerometer"): `cargo run --release -p flexarm --example
//! identify_accelerometer -- TRIALS [accel]` fits TRIALS seeded logs (seeds 1000…) of three
//! plants and moves — the paper's Fig. 6, the soft plant of the accuracy tests, the paper's
//! plant under a ramp — with the angle channels only, or with `accel` also the accelerometer,
//! and prints τ_d's error distribution and interval coverage, and the worst errors of the rest.

use flexarm::command::Profile;
use flexarm::feedforward::Correction;
use flexarm::identify::{identify, with_synthetic_acceleration, Hold, Log, Options};
use flexarm::plant::{Apparatus, Arm, Servo};
use flexarm::scenario::Scenario;
use flexarm::RAD_PER_DEG;

fn main() {
    let trials: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let accel = std::env::args().nth(2).as_deref() == Some("accel");
    let paper = Scenario::builder()
        .name("paper, Fig. 6")
        .correction(Correction::Simple)
        .build()
        .unwrap();
    let soft = Scenario::builder()
        .name("soft")
        .plant(Apparatus {
            servo: Servo::new(0.01, 1.5).unwrap(),
            arm: Arm::new(
                2.0,
                2.0 * (2.0 * std::f64::consts::PI * 0.5f64).powi(2),
                0.005,
            )
            .unwrap(),
        })
        .command(Profile::quadratic_spline(60.0 * RAD_PER_DEG, 3.0, 48.0 * RAD_PER_DEG).unwrap())
        .duration_s(8.0)
        .build()
        .unwrap();
    let ramp = Scenario::builder()
        .name("paper, ramp")
        .command(Profile::ramp(45.0 * RAD_PER_DEG, 1.5).unwrap())
        .duration_s(5.0)
        .build()
        .unwrap();
    println!(
        "{} trials, 1 % noise, {}",
        trials,
        if accel {
            "angles + accelerometer"
        } else {
            "angles only"
        }
    );
    for s in [paper, soft, ramp] {
        let r = flexarm::run::simulate(&s).unwrap().into_response();
        let p = s.plant();
        let truth = [
            p.servo.time_constant_s(),
            p.servo.gain_per_s(),
            p.arm.omega_a_rad_s(),
            p.arm.damping_ratio(),
        ];
        let mut err: [Vec<f64>; 4] = Default::default();
        let mut covered = 0;
        for seed in 1000..1000 + trials {
            let mut log = Log::synthetic(&r, 0.01, seed).unwrap();
            if accel {
                log = with_synthetic_acceleration(&log, &p, Hold::Auto, 0.01, seed).unwrap();
            }
            let id = identify(&log, Options::default()).unwrap();
            let got = [
                id.time_constant_s.value,
                id.gain_per_s.value,
                id.omega_a_rad_s.unwrap().value,
                id.damping_ratio.unwrap().value,
            ];
            for i in 0..4 {
                err[i].push((got[i] / truth[i] - 1.0).abs());
            }
            let ci = id.time_constant_s.ci95.unwrap();
            covered += usize::from(ci[0] <= truth[0] && truth[0] <= ci[1]);
        }
        for e in err.iter_mut() {
            e.sort_by(f64::total_cmp);
        }
        let q = |e: &[f64], f: f64| 100.0 * e[((e.len() - 1) as f64 * f).round() as usize];
        println!(
            "{}: tau_d median {:.2} %, p90 {:.2} %, max {:.2} %, within 2 % {}/{trials}, \
             interval covers {covered}/{trials}; worst G {:.3} %, omega_a {:.4} %, zeta_a {:.2} %",
            s.name(),
            q(&err[0], 0.5),
            q(&err[0], 0.9),
            q(&err[0], 1.0),
            err[0].iter().filter(|e| **e < 0.02).count(),
            q(&err[1], 1.0),
            q(&err[2], 1.0),
            q(&err[3], 1.0),
        );
    }
}
