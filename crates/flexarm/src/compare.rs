//! A scenario's simulation against a measured log (`flexarm simulate --compare`, issue 17):
//! every channel the log has, simulated, evaluated at the log's times, with the error.
//!
//! | log channel | simulated equivalent |
//! |---|---|
//! | `servo_deg` | the hub angle x |
//! | `arm_deg` | the tip angle y |
//! | `deflection_deg` | y − x |
//! | `accel_deg_s2` | ÿ from the model's state, never by differentiating a signal: for the servo loop the exact engine run in the coordinates `[x, ẋ, ÿ, ẏ]` (below); for a `[hardware]` run the accelerometer the board reads (the model's ÿ after the scenario's accelerometer bias, noise and A/D); for arm-tip feedback not available (the channel is skipped, with a note) |
//!
//! **Times.** Where every log time is a sample of the simulation (within 10⁻⁹ of a step), the
//! simulation is read there exactly. Otherwise the *simulation* is interpolated linearly
//! between its two exact samples around each log time ([`Comparison::interpolated`] says so):
//! an error of at most `h²/8 · max|f̈|` for a step `h` — log at the simulation's step for an
//! exact comparison. A log time outside the simulated span is an error located at its row.
//!
//! The scenario's command drives the simulation; the log's command column is not used (a
//! measured command as the profile, `[command] profile = "table"`, is a later issue).
//!
//! **The acceleration exactly.** With `ÿ = c·z`, `c = [ω_a², 2ζ_aω_a, −ω_a², −2ζ_aω_a]`,
//! the change of coordinates `z' = T z`, `T` the identity with its third row replaced by `c`
//! (invertible: `T₂₂ = −ω_a² ≠ 0`), turns `ż = A z + b u` into `ż' = T A T⁻¹ z' + T b u`,
//! whose third state is ÿ. The engine (the same exact interval maps and breakpoint rules as
//! the servo-loop simulation) then writes ÿ where it writes the tip angle.

use crate::engine::Engine;
use crate::feedforward::CorrectedCommand;
use crate::identify::{Channel, Log};
use crate::response::SimResult;
use crate::run::{self, Simulation};
use crate::scenario::Scenario;
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// How close (relative to the step) a log time must be to a simulation sample to be read
/// there exactly: well above f64 rounding of `k·h`, far below any logged time resolution.
pub const SAMPLE_MATCH_REL: f64 = 1e-9;

/// One channel of a [`Comparison`], at the log's times (rad, or rad/s² for
/// [`Channel::Accel`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelComparison {
    /// The channel.
    pub channel: Channel,
    /// The log's values.
    pub measured: Vec<f64>,
    /// The simulation's values.
    pub simulated: Vec<f64>,
    /// measured − simulated.
    pub error: Vec<f64>,
    /// RMS of the error.
    pub rms_error: f64,
    /// Largest |error|.
    pub max_error: f64,
}

/// The result of [`compare`].
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The simulation that was compared.
    pub simulation: Simulation,
    /// The log's times (s).
    pub t_s: Vec<f64>,
    /// Every channel compared, in [`Channel::ALL`] order.
    pub channels: Vec<ChannelComparison>,
    /// Whether some log time fell between the simulation's samples (and the simulation was
    /// interpolated linearly there).
    pub interpolated: bool,
    /// Remarks for the user.
    pub notes: Vec<String>,
}

/// Simulates `s` and compares it with `log` (module docs).
///
/// ```
/// use flexarm::identify::{Channel, Log};
/// let s = flexarm::scenario::Scenario::paper_default();
/// let r = flexarm::run::simulate(&s).unwrap().into_response();
/// let log = Log::new(r.t_s().to_vec(), r.corrected_command_rad().to_vec(),
///     vec![(Channel::Arm, r.arm_rad().to_vec())]).unwrap();
/// let c = flexarm::compare::compare(&s, &log).unwrap();
/// assert!(!c.interpolated);
/// assert_eq!(c.channels[0].max_error, 0.0);
/// ```
///
/// # Errors
/// [`Error::Log`] at the first log time outside the simulated span; the simulation's errors
/// ([`run::simulate`]).
pub fn compare(s: &Scenario, log: &Log) -> Result<Comparison, Error> {
    let sim = run::simulate(s)?;
    let r = sim.response();
    let t_sim = r.t_s();
    let (t0, t_end) = (t_sim[0], t_sim[t_sim.len() - 1]);
    let h = s.simulation.step_s;
    let step = match &sim {
        Simulation::Sampled(_) => s.hardware.as_ref().map_or(h, |hw| hw.sample_s()),
        Simulation::Continuous(_) => h,
    };
    let tol = SAMPLE_MATCH_REL * step;
    // Where each log time falls: (index of the sample at or before it, weight of the next).
    let mut at = Vec::with_capacity(log.len());
    let mut interpolated = false;
    for (k, &t) in log.t_s().iter().enumerate() {
        if t < t0 - tol || t > t_end + tol {
            return Err(Error::Log {
                row: log.row(k).unwrap_or(k + 2),
                column: 1,
                column_name: Some("t_s".into()),
                reason: format!(
                    "{t} s is outside the simulated span {t0} … {t_end} s (set [simulation] \
                     duration_s to cover the log)"
                ),
            });
        }
        let j = t_sim.partition_point(|&x| x <= t + tol).saturating_sub(1);
        if (t - t_sim[j]).abs() <= tol || j + 1 == t_sim.len() {
            at.push((j, 0.0));
        } else {
            interpolated = true;
            at.push((j, (t - t_sim[j]) / (t_sim[j + 1] - t_sim[j])));
        }
    }
    let mut notes = vec![format!(
        "the scenario's command drives the simulation; the log's `{}` is not used",
        log.command_column()
    )];
    if interpolated {
        notes.push(
            "the log's times are not all samples of the simulation: the simulation is \
             interpolated linearly between its exact samples there"
                .into(),
        );
    }
    let mut accel: Option<Vec<f64>> = None;
    let mut channels = Vec::new();
    for (ch, measured) in log.channels() {
        let sampled: Vec<f64> = match ch {
            Channel::Servo => r.servo_rad().to_vec(),
            Channel::Arm => r.arm_rad().to_vec(),
            Channel::Deflection => r
                .arm_rad()
                .iter()
                .zip(r.servo_rad())
                .map(|(y, x)| y - x)
                .collect(),
            Channel::Accel => {
                if accel.is_none() {
                    accel = tip_acceleration(s, &sim)?;
                }
                match &accel {
                    Some(a) => a.clone(),
                    None => {
                        notes.push(
                            "accel_deg_s2 not compared: the tip acceleration of an arm-tip \
                             feedback loop is not available"
                                .into(),
                        );
                        continue;
                    }
                }
            }
        };
        let simulated: Vec<f64> = at
            .iter()
            .map(|&(j, w)| {
                if w == 0.0 {
                    sampled[j]
                } else {
                    sampled[j] + w * (sampled[j + 1] - sampled[j])
                }
            })
            .collect();
        let error: Vec<f64> = measured
            .iter()
            .zip(&simulated)
            .map(|(m, s)| m - s)
            .collect();
        let n = error.len() as f64;
        let rms_error = (error.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
        let max_error = error.iter().fold(0.0f64, |a, e| a.max(e.abs()));
        channels.push(ChannelComparison {
            channel: *ch,
            measured: measured.clone(),
            simulated,
            error,
            rms_error,
            max_error,
        });
    }
    Ok(Comparison {
        simulation: sim,
        t_s: log.t_s().to_vec(),
        channels,
        interpolated,
        notes,
    })
}

/// The tip acceleration ÿ at the simulation's samples (module docs); `None` for arm-tip
/// feedback and for the beam's modal model (`[arm.beam] modes`, not derived yet: the lumped
/// arm's would not be the simulated one's).
fn tip_acceleration(s: &Scenario, sim: &Simulation) -> Result<Option<Vec<f64>>, Error> {
    if let Simulation::Sampled(x) = sim {
        return Ok(Some(x.accel_measured_rad_s2.clone()));
    }
    if s.feedback.is_some() || s.modal_beam().is_some() {
        return Ok(None);
    }
    let (a, b) = s.plant.servo_loop_matrices();
    let a = DMatrix::from_column_slice(4, 4, a.as_slice());
    let b = DVector::from_column_slice(b.as_slice());
    let mut t = DMatrix::<f64>::identity(4, 4);
    for (j, c) in s.plant.arm_acceleration_row().iter().enumerate() {
        t[(2, j)] = *c;
    }
    // Internal invariant: T₂₂ = −ω_a² < 0 for every valid arm.
    let t_inv = t
        .clone()
        .try_inverse()
        .expect("the acceleration coordinates are invertible");
    let a2 = &t * a * &t_inv;
    let b2 = &t * b;
    let command = CorrectedCommand::shaped_motion(
        s.motion(),
        s.correction,
        &s.design_model,
        crate::shaper::Impulses::identity(),
    )?;
    let mut out = SimResult::default();
    Engine::new(&a2, &b2, &[], &command, s.simulation.step_s)?.run_into(s.n_intervals(), &mut out);
    out.check_finite()?;
    Ok(Some(out.arm_rad().to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact ÿ agrees with the arm's equation on the positions and with a central
    /// difference of the tip angle (only as a check here: the product never differentiates).
    #[test]
    fn tip_acceleration_matches_the_second_difference_of_the_tip() {
        let s = Scenario::builder()
            .command(crate::command::Profile::quintic(0.5, 1.0).unwrap())
            .duration_s(2.0)
            .build()
            .unwrap();
        let sim = run::simulate(&s).unwrap();
        let a = tip_acceleration(&s, &sim).unwrap().unwrap();
        let r = sim.response();
        let (y, h) = (r.arm_rad(), s.simulation.step_s);
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in (1..y.len() - 1).step_by(50) {
            let d2 = (y[k + 1] - 2.0 * y[k] + y[k - 1]) / (h * h);
            assert!((d2 - a[k]).abs() < 1e-3 * peak, "k = {k}: {d2} vs {}", a[k]);
        }
    }

    #[test]
    fn off_grid_log_is_interpolated_and_past_the_end_is_located() {
        let s = Scenario::paper_default();
        let r = run::simulate(&s).unwrap().into_response();
        let t: Vec<f64> = (0..100).map(|k| 0.0005 + k as f64 * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|_| 0.0).collect();
        let u = t.clone();
        let log = Log::new(t.clone(), u.clone(), vec![(Channel::Servo, x.clone())]).unwrap();
        let c = compare(&s, &log).unwrap();
        assert!(c.interpolated);
        // Between samples the simulation is the mean of its neighbours.
        let j = 5 * 10; // t = 0.5005 s lies between samples 500 and 501 (step 1 ms)
        let expect = 0.5 * (r.servo_rad()[500] + r.servo_rad()[501]);
        assert!((c.channels[0].simulated[j] - expect).abs() < 1e-12);
        let mut late = t;
        late.push(100.0);
        let mut u2 = u;
        u2.push(1.0);
        let mut x2 = x;
        x2.push(0.0);
        let log = Log::new(late, u2, vec![(Channel::Servo, x2)]).unwrap();
        let e = compare(&s, &log).unwrap_err().to_string();
        assert!(e.contains("row 102, column 1"), "{e}");
    }
}
