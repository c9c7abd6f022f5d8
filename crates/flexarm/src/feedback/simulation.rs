//! The arm-tip loop's simulation: [`TipLoopSimulator`], the realised closed loop
//! ([`TipFeedback::realize`]) run by the exact [`crate::engine`].

use super::{describe_stable_gains, TipFeedback};
use crate::engine::Engine;
use crate::feedforward::CorrectedCommand;
use crate::freq;
use crate::response::SimResult;
use crate::Error;

/// An arm-tip feedback loop driven by a (corrected) command, discretised exactly for one step
/// size: the closed loop of [`TipFeedback::realize`], sampled at `t_k = k·step_s`. Build once
/// (every interval map is computed here), run many times. `servo_rad` is the hub x, `arm_rad`
/// the tip y.
///
/// Exact: the matrix exponential over each interval with the command's polynomial part linear
/// between samples (first-order hold: exact for a ramp) and the full correction's exponential
/// transient integrated in closed form; intervals containing a breakpoint of the profile are
/// split there.
///
/// ```
/// use flexarm::command::Profile;
/// use flexarm::feedback::{FeedbackScheme, TipFeedback, TipLoopSimulator};
/// use flexarm::feedforward::{CorrectedCommand, Correction};
/// let app = flexarm::paper::apparatus();
/// let lp = TipFeedback::new(app, FeedbackScheme::PAPER_DOUBLE_LEAD).unwrap(); // Fig. 11
/// let ramp = Profile::ramp(45f64.to_radians(), 1.5).unwrap();
/// let command = CorrectedCommand::new(ramp, Correction::None, &app).unwrap();
/// let r = TipLoopSimulator::new(&lp, command, 0.001).unwrap().run(5000);
/// assert_eq!(r.len(), 5001);
/// // The double lead's velocity lag: when the ramp ends (t = 1.5 s) the tip trails it by
/// // 18.8 deg, on its way to V/G + 2aV = 8.8 + 12.0 = 20.8 deg.
/// let lag_deg = (r.command_rad()[1500] - r.arm_rad()[1500]).to_degrees();
/// assert!((lag_deg - 18.84).abs() < 0.01, "{lag_deg}");
/// ```
pub struct TipLoopSimulator {
    engine: Engine,
}

impl TipLoopSimulator {
    /// Realises `tip`'s loop, refuses what cannot be simulated, and computes the maps for
    /// `step_s` (s).
    ///
    /// # Errors
    /// - [`Error::UnstableLoop`] when the closed loop has poles in the right half-plane (the
    ///   message names them and the critical gain), [`Error::MarginalLoop`] when it has poles
    ///   on the imaginary axis — the decision of [`freq::stability::verdict`], the same as
    ///   [`TipFeedback::stability`] and `analyze`; nothing is simulated.
    /// - [`Error::InvalidParameter`] for a non-positive `step_s`; [`Error::Unsupported`] for
    ///   compensators the realisation cannot take, or a forward compensator whose outputs would
    ///   need derivatives of a corrected command; [`Error::NonFinite`] when a map overflows.
    pub fn new(tip: &TipFeedback, command: CorrectedCommand, step_s: f64) -> Result<Self, Error> {
        let cl = tip.realize()?;
        // The one stability decision (`freq::stability::verdict`), on the same poles as
        // `TipFeedback::stability` and `analyze`: the roots of the characteristic polynomial.
        let poles = tip.finite_closed_loop_poles()?;
        let verdict = freq::stability::verdict(&poles);
        if verdict != freq::Verdict::Stable {
            let ol = tip.open_loop();
            let gs = freq::gain_stability(&ol.per_unit_gain()?, ol.gain_per_s);
            let listed = |v: Vec<crate::lti::Complex>| {
                let mut v: Vec<[f64; 2]> = v.iter().map(|p| [p.re, p.im]).collect();
                v.sort_by(|a, b| b[1].total_cmp(&a[1]));
                v
            };
            return Err(if verdict == freq::Verdict::Unstable {
                Error::UnstableLoop {
                    scheme: tip.scheme().name().into(),
                    gain_per_s: tip.gain_per_s(),
                    unstable_poles: listed(freq::stability::rhp(&poles)),
                    critical_gain_per_s: gs.critical_gain_per_s,
                    stable_gains: describe_stable_gains(&gs),
                }
            } else {
                Error::MarginalLoop {
                    scheme: tip.scheme().name().into(),
                    gain_per_s: tip.gain_per_s(),
                    axis_poles: listed(freq::stability::on_axis(&poles)),
                    critical_gain_per_s: gs.critical_gain_per_s,
                    stable_gains: describe_stable_gains(&gs),
                }
            });
        }
        let engine = Engine::new(&cl.a, &cl.b, &cl.shifts, &command, step_s)?;
        Ok(Self { engine })
    }

    /// The step size (s).
    pub fn step_s(&self) -> f64 {
        self.engine.step_s()
    }

    /// Simulates `n_intervals` steps from rest, writing the samples `t_0 … t_N` into `out`
    /// (resized to `N + 1`, reusing its allocation): [`Engine::run_into`], then a check that
    /// the response is finite.
    ///
    /// A step costs one `n × n` matrix–vector product, in fixed-size matrices on the stack
    /// for `n ≤ 8` (nalgebra's dynamic ones above, in place), and one Horner evaluation of the
    /// command at its end, which is also the start of the next step; the transient decays by
    /// the exact factor `e^{−p h}` per whole step and restarts from its exact value at a
    /// breakpoint. The step loop does not allocate.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the response is not finite (values far outside the physical
    /// range); `out` has been written then.
    pub fn run_into(&self, n_intervals: usize, out: &mut SimResult) -> Result<(), Error> {
        self.engine.run_into(n_intervals, out);
        // Without an early exit, so that the test runs on whole vectors.
        let all_finite = |v: &[f64]| v.iter().fold(true, |ok, x| ok & x.is_finite());
        if !(all_finite(out.servo_rad()) && all_finite(out.arm_rad())) {
            return Err(Error::Degenerate {
                what: "arm-tip feedback simulation".into(),
                reason: "the response is not finite".into(),
            });
        }
        Ok(())
    }

    /// As [`TipLoopSimulator::run_into`], into a new [`SimResult`]; a non-finite response is
    /// returned as it is (check it with [`SimResult::check_finite`]).
    pub fn run(&self, n_intervals: usize) -> SimResult {
        let mut out = SimResult::default();
        let _ = self.run_into(n_intervals, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feedback::FeedbackScheme;
    use crate::feedforward::Correction;
    use crate::lti::Tf;
    use crate::scenario::Scenario;

    fn simulate_loop(s: &Scenario) -> Result<SimResult, Error> {
        crate::run::simulate(s).map(crate::run::Simulation::into_response)
    }

    fn simulator(s: &Scenario) -> TipLoopSimulator {
        let tip = TipFeedback::new(s.plant, s.feedback.clone().unwrap()).unwrap();
        let command = CorrectedCommand::new(s.command, s.correction, &s.design_model).unwrap();
        TipLoopSimulator::new(&tip, command, s.simulation.step_s).unwrap()
    }

    /// A step split at a breakpoint is exact: for a ramp (linear between its breakpoints, so
    /// the first-order hold is exact) a step of 0.7 ms, which puts the ramp's end at 1.5 s
    /// inside an interval, agrees with 0.1 ms, on whose grid it is a sample, to rounding.
    #[test]
    fn a_step_split_at_a_breakpoint_is_exact() {
        let mut s = Scenario::paper_default();
        s.command = crate::command::Profile::ramp(45f64.to_radians(), 1.5).unwrap();
        s.feedback = Some(FeedbackScheme::PAPER_PD_FORWARD);
        s.simulation.duration_s = 2.8; // 4000 steps of 0.7 ms, 28000 of 0.1 ms
        s.simulation.step_s = 0.0007;
        let coarse = simulate_loop(&s).unwrap();
        s.simulation.step_s = 0.0001;
        let fine = simulate_loop(&s).unwrap();
        assert_eq!((coarse.len(), fine.len()), (4001, 28001));
        let mut worst = 0.0f64;
        for k in 0..coarse.len() {
            for (a, b) in [
                (coarse.servo_rad()[k], fine.servo_rad()[7 * k]),
                (coarse.arm_rad()[k], fine.arm_rad()[7 * k]),
            ] {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 1e-11, "{worst}");
    }

    /// Compensators that give closed loops of 5 to 9 states (with the plant's 4), stable at
    /// the paper's G = 3.4 1/s.
    fn compensated(states: usize) -> FeedbackScheme {
        let tf = |num: &[f64], den: &[f64]| Tf::new(num.to_vec(), den.to_vec()).unwrap();
        let double_lead = [1.0, 0.4, 0.04];
        let (forward, feedback) = match states {
            5 => (tf(&[1.0], &[1.0]), tf(&double_lead, &[1.0, 0.01])),
            6 => (tf(&[1.0], &[1.0]), tf(&double_lead, &[1.0, 0.02, 1e-4])),
            7 => (
                tf(&[1.0], &[1.0, 0.005]),
                tf(&double_lead, &[1.0, 0.02, 1e-4]),
            ),
            8 => (
                tf(&[1.0, 0.06, 8e-4], &[1.0, 0.015, 5e-5]),
                tf(&double_lead, &[1.0, 0.02, 1e-4]),
            ),
            // C = (1 + 0.04 s)²/(1 + 0.05 s)², H = (1 + 0.2 s)²(1 + 0.03 s)³/(1 + 0.04 s)³.
            9 => (
                tf(&[1.0, 0.08, 0.0016], &[1.0, 0.1, 0.0025]),
                tf(
                    &[1.0, 0.49, 0.0787, 0.004707, 0.0001188, 1.08e-6],
                    &[1.0, 0.12, 0.0048, 6.4e-5],
                ),
            ),
            _ => unreachable!("no compensator for {states} states"),
        };
        FeedbackScheme::Custom { forward, feedback }
    }

    fn scenario(scheme: FeedbackScheme, correction: Correction, step_s: f64) -> Scenario {
        let mut s = Scenario::paper_default();
        s.command = match correction {
            // 1.755 s at 0.7 ms: both ends of the motion inside steps.
            Correction::Full => crate::command::Profile::quintic(45f64.to_radians(), 1.755),
            _ => crate::command::Profile::ramp(45f64.to_radians(), 1.5),
        }
        .unwrap();
        s.correction = correction;
        s.feedback = Some(scheme);
        s.simulation.duration_s = 3.0;
        s.simulation.step_s = step_s;
        s
    }

    /// Above 8 states the dynamic path runs, exactly: the ramp is linear between its
    /// breakpoints, so 0.7 ms (its end inside a step) agrees with 0.1 ms to rounding — here
    /// 3·10⁻¹⁰ rad, not 10⁻¹⁴: the compensator's states are realised in observable canonical
    /// form from its monic denominator, whose entries reach 1.4·10⁷, and the matrix
    /// exponential of that loses digits (as it would with any stepping).
    #[test]
    fn a_loop_of_more_than_eight_states_is_exact() {
        let mut coarse = scenario(compensated(9), Correction::None, 0.0007);
        coarse.simulation.duration_s = 2.8; // 4000 steps of 0.7 ms, 28000 of 0.1 ms
        assert_eq!(simulator(&coarse).engine.n_states(), 9);
        let mut fine = coarse.clone();
        fine.simulation.step_s = 0.0001;
        let (a, b) = (
            simulate_loop(&coarse).unwrap(),
            simulate_loop(&fine).unwrap(),
        );
        let mut worst = 0.0f64;
        for k in 0..a.len() {
            worst = worst
                .max((a.servo_rad()[k] - b.servo_rad()[7 * k]).abs())
                .max((a.arm_rad()[k] - b.arm_rad()[7 * k]).abs());
        }
        assert!(worst < 1e-9, "{worst}");
    }
}
