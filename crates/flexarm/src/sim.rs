//! Exact simulation of the apparatus under a scenario.
//!
//! ## Servo-position feedback (Eq. 11)
//! The state `[x, ẋ, y, ẏ]` (servo position and velocity, arm-tip position and velocity, rad)
//! obeys `ẋ = A x + B u` ([`Apparatus::servo_loop_matrices`]) with `u = y_cor`, the corrected
//! command ([`CorrectedCommand`]). Over each interval `[t_k, t_{k+1}]` the corrected command is
//! `y_cor = P(t) + T(t_k⁺) e^{−p(t − t_k)}`: a polynomial part P and, for the full correction,
//! the lead filter's transient (see [`crate::feedforward`]). The interval map is
//! ```text
//!   x[k+1] = Φ x[k] + Γ_b P(t_k⁺) + Γ_e P(t_{k+1}⁻) + Γ_p T(t_k⁺)
//!   Φ = e^{Ah},  Γ_b, Γ_e: first-order hold (exact for P linear over the interval),
//!   Γ_p = ∫₀ʰ e^{A(h−σ)} B e^{−pσ} dσ   (exact for the exponential transient)
//! ```
//! all from matrix exponentials computed once (Van Loan's augmented matrices). The only
//! approximation is the linear interpolation of P between samples, an error of `O(h² P̈)` in the
//! input; the dynamics, however stiff, and the transient are exact. Each interval takes the
//! command's limits from inside it (`P(t_k⁺)`, `P(t_{k+1}⁻)`), so a jump at a sample instant is
//! exact; an interval with a breakpoint strictly inside is split there (its sub-interval maps are
//! precomputed), so jumps between samples are exact too. Sample instants within `10⁻⁶ h` of a
//! breakpoint are snapped onto it.
//!
//! The step loop uses fixed-size 4×4 matrices, writes into preallocated outputs and does not
//! allocate ([`ServoLoopSimulator::run_into`]).
//!
//! ## Arm-tip feedback
//! Is [`crate::feedback::TipLoopSimulator`]; which of the two runs a scenario is decided by
//! [`crate::run`].

use crate::feedforward::{CommandPieces, CorrectedCommand, Side};
use crate::plant::Apparatus;
use crate::Error;
use nalgebra::{Matrix4, SMatrix, Vector4};

pub use crate::response::{Columns, SimResult};

/// The exact maps of one interval (or sub-interval) of length δ.
#[derive(Clone, Copy, Debug, PartialEq)]
struct IntervalMaps {
    phi: Matrix4<f64>,
    gamma_begin: Vector4<f64>,
    gamma_end: Vector4<f64>,
    gamma_transient: Vector4<f64>,
}

impl IntervalMaps {
    /// Fixed-size forms (for speed: built once per simulation) of
    /// [`StateSpace::discretize_foh`](crate::lti::StateSpace) and
    /// [`StateSpace::exponential_input_weight`](crate::lti::StateSpace::exponential_input_weight);
    /// a unit test checks they agree.
    /// Van Loan: `exp([[Aδ, Bδ, 0], [0, 0, 1], [0, 0, 0]]) = [[Φ, Γ₀, Γ₁/δ], …]`, so
    /// `Γ_b = Γ₀ − Γ₁/δ`, `Γ_e = Γ₁/δ`; and `exp([[Aδ, Bδ], [0, −pδ]])` has `Γ_p` top right.
    ///
    /// # Errors
    /// [`Error::NonFinite`] when an exponential overflows (a plant rate times `dt` beyond f64).
    fn new(
        a: &Matrix4<f64>,
        b: &Vector4<f64>,
        rate_rad_s: Option<f64>,
        dt: f64,
    ) -> Result<Self, Error> {
        let overflow = || Error::NonFinite {
            what: format!("the servo loop's exact interval map over {dt:e} s"),
            reason: "the plant's rates (1/τ_d, G, ω_a, ζ_a·ω_a) or the correction's transient \
                     rate times the step overflow f64; they are far outside the physical range"
                .into(),
        };
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * dt));
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(b * dt));
        m[(4, 5)] = 1.0;
        let e = crate::lti::expm(&m).ok_or_else(overflow)?;
        let phi: Matrix4<f64> = e.fixed_view::<4, 4>(0, 0).into_owned();
        let g0: Vector4<f64> = e.fixed_view::<4, 1>(0, 4).into_owned();
        let g1h: Vector4<f64> = e.fixed_view::<4, 1>(0, 5).into_owned();
        let gamma_transient = match rate_rad_s {
            Some(p) => {
                let mut m5 = SMatrix::<f64, 5, 5>::zeros();
                m5.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * dt));
                m5.fixed_view_mut::<4, 1>(0, 4).copy_from(&(b * dt));
                m5[(4, 4)] = -p * dt;
                crate::lti::expm(&m5)
                    .ok_or_else(overflow)?
                    .fixed_view::<4, 1>(0, 4)
                    .into_owned()
            }
            None => Vector4::zeros(),
        };
        Ok(Self {
            phi,
            gamma_begin: g0 - g1h,
            gamma_end: g1h,
            gamma_transient,
        })
    }
}

/// An interval `[t_k, t_{k+1}]` with breakpoints strictly inside, split at them.
#[derive(Clone, Debug, PartialEq)]
struct SplitInterval {
    k: usize,
    /// `t_k`, the breakpoints inside, `t_{k+1}`.
    points: [f64; 6],
    n_points: usize,
    maps: [IntervalMaps; 5],
}

/// The servo-position-feedback loop (Eq. 11) of a plant driving a [`CorrectedCommand`],
/// discretised exactly for one step size. Build once, run many times.
///
/// ```
/// use flexarm::command::Profile;
/// use flexarm::feedforward::{CorrectedCommand, Correction};
/// use flexarm::sim::{ServoLoopSimulator, SimResult};
/// let deg = std::f64::consts::PI / 180.0;
/// let app = flexarm::paper::apparatus();
/// let cmd = CorrectedCommand::new(Profile::quintic(45.0 * deg, 1.75).unwrap(), Correction::Full, &app).unwrap();
/// let sim = ServoLoopSimulator::new(&app, cmd, 0.001).unwrap();
/// let mut out = SimResult::default();
/// sim.run_into(3000, &mut out);
/// // With the full correction the arm follows the quintic (the design model is the plant).
/// let worst = out.arm_rad().iter().zip(out.command_rad()).map(|(y, c)| (y - c).abs()).fold(0.0, f64::max);
/// assert!(worst / deg < 1e-3);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ServoLoopSimulator {
    command: CorrectedCommand,
    step_s: f64,
    maps: IntervalMaps,
    splits: Vec<SplitInterval>,
    snap_tolerance_s: f64,
    pieces: CommandPieces,
}

impl ServoLoopSimulator {
    /// Discretises `plant`'s servo loop for `step_s` (s) and the command's transient rate.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `step_s`,
    /// [`Error::NonFinite`] when an interval map overflows.
    pub fn new(plant: &Apparatus, command: CorrectedCommand, step_s: f64) -> Result<Self, Error> {
        crate::error::require_positive("step_s", step_s)?;
        let (a, b) = plant.servo_loop_matrices();
        let rate = command.transient_rate_rad_s();
        let maps = IntervalMaps::new(&a, &b, rate, step_s)?;
        let snap_tolerance_s = 1e-6 * step_s;
        let (bps, n_bps) = command.breakpoints();
        let mut splits: Vec<SplitInterval> = Vec::new();
        for &tb in &bps[..n_bps] {
            if tb <= 0.0 {
                continue;
            }
            // A breakpoint beyond any run of this step (a step so small that its index does
            // not fit, found by fuzzing with `step_s = 1e-300`) is never reached.
            let kf = (tb / step_s).floor();
            if kf >= (usize::MAX / 2) as f64 {
                continue;
            }
            let k = kf as usize;
            let (t0, t1) = (k as f64 * step_s, (k + 1) as f64 * step_s);
            if tb - t0 <= snap_tolerance_s || t1 - tb <= snap_tolerance_s {
                continue; // at a sample instant: handled by snapping
            }
            match splits.iter_mut().find(|s| s.k == k) {
                Some(s) => {
                    // Another breakpoint in the same interval: insert before the end point.
                    let last = s.points[s.n_points - 1];
                    s.points[s.n_points - 1] = tb;
                    s.points[s.n_points] = last;
                    s.n_points += 1;
                }
                None => {
                    let mut points = [0.0; 6];
                    points[..3].copy_from_slice(&[t0, tb, t1]);
                    splits.push(SplitInterval {
                        k,
                        points,
                        n_points: 3,
                        maps: [maps; 5],
                    });
                }
            }
        }
        for s in &mut splits {
            for j in 0..s.n_points - 1 {
                s.maps[j] = IntervalMaps::new(&a, &b, rate, s.points[j + 1] - s.points[j])?;
            }
        }
        splits.sort_by_key(|s| s.k);
        Ok(Self {
            pieces: command.pieces(),
            command,
            step_s,
            maps,
            splits,
            snap_tolerance_s,
        })
    }

    /// The step size (s).
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// The command being simulated.
    pub fn command(&self) -> &CorrectedCommand {
        &self.command
    }

    #[inline]
    fn advance(
        &self,
        m: &IntervalMaps,
        x: &Vector4<f64>,
        t_begin: f64,
        t_end: f64,
    ) -> Vector4<f64> {
        let b = self.command.parts(t_begin, Side::Right);
        let e = self.command.parts(t_end, Side::Left);
        m.phi * x
            + m.gamma_begin * b.polynomial_rad
            + m.gamma_end * e.polynomial_rad
            + m.gamma_transient * b.transient_rad
    }

    /// Simulates `n_intervals` steps from rest, writing the samples `t_0 … t_N` into `out`
    /// (resized to `N + 1`, reusing its allocations). The step loop does not allocate.
    ///
    /// The command comes from its polynomial pieces ([`CommandPieces`]), evaluated once per
    /// sample (Horner, independent of the state, so it overlaps the state recurrence): the
    /// limit from the left at the end of an interval is the limit from the right at the start of
    /// the next, except at a breakpoint, where the next piece starts. The transient decays by
    /// the exact factor `e^{−p h}` per step and restarts from its exact value at a breakpoint.
    pub fn run_into(&self, n_intervals: usize, out: &mut SimResult) {
        out.resize(n_intervals + 1);
        let h = self.step_s;
        let tol = self.snap_tolerance_s;
        let pc = &self.pieces;
        let decay = (-pc.transient_rate_rad_s * h).exp();
        // (polynomial part, desired position, transient) on piece i, from the right at t.
        let right_at = |i: usize, t: f64| {
            let (p, y) = pc.eval(i, t);
            let tr = pc.transient_gain
                * pc.epsilon_after[i]
                * (-pc.transient_rate_rad_s * (t - pc.starts[i])).exp();
            (p, y, tr)
        };
        let m = &self.maps;
        let mut x = Vector4::<f64>::zeros();
        let mut next_split = 0;
        // Every profile's first breakpoint is t = 0: piece 0 starts with the motion.
        let mut cur = 0;
        let (mut begin, mut position, mut transient) = right_at(0, 0.0);
        let out = out.columns_mut();
        for k in 0..=n_intervals {
            out.t_s[k] = k as f64 * h;
            out.command_rad[k] = position;
            out.corrected_command_rad[k] = begin + transient;
            out.servo_rad[k] = x[0];
            out.arm_rad[k] = x[2];
            if k == n_intervals {
                break;
            }
            let mut te = (k + 1) as f64 * h;
            let next = cur + 1;
            let boundary = next < pc.count && (te - pc.starts[next]).abs() <= tol;
            if boundary {
                te = pc.starts[next]; // snapped onto the breakpoint
            }
            if next_split < self.splits.len() && self.splits[next_split].k == k {
                let s = &self.splits[next_split];
                for j in 0..s.n_points - 1 {
                    let (a, b) = (s.points[j], s.points[j + 1]);
                    x = self.advance(&s.maps[j], &x, self.command.snap(a, tol), b);
                }
                next_split += 1;
                cur = pc.piece(te, Side::Right).unwrap_or(0);
                (begin, position, transient) = right_at(cur, te);
            } else {
                // No breakpoint strictly inside: the interval ends on the current piece.
                let (end, end_position) = pc.eval(cur, te);
                x = m.phi * x
                    + m.gamma_begin * begin
                    + m.gamma_end * end
                    + m.gamma_transient * transient;
                if boundary {
                    cur = next;
                    (begin, position, transient) = right_at(cur, te);
                } else {
                    (begin, position) = (end, end_position);
                    transient *= decay;
                }
            }
        }
    }

    /// As [`ServoLoopSimulator::run_into`], into a new [`SimResult`].
    pub fn run(&self, n_intervals: usize) -> SimResult {
        let mut out = SimResult::default();
        self.run_into(n_intervals, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::Profile;
    use crate::feedforward::Correction;
    use crate::paper;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// The interval maps agree with the lead's general FOH discretisation.
    #[test]
    fn maps_match_the_general_foh() {
        let app = paper::apparatus();
        let (a, b) = app.servo_loop_matrices();
        let m = IntervalMaps::new(&a, &b, Some(371.0), 0.001).unwrap();
        let ss = crate::lti::StateSpace::<crate::lti::Continuous>::new(
            nalgebra::DMatrix::from_column_slice(4, 4, a.as_slice()),
            nalgebra::DMatrix::from_column_slice(4, 1, b.as_slice()),
            nalgebra::DMatrix::identity(4, 4),
            nalgebra::DMatrix::zeros(4, 1),
        )
        .unwrap();
        let foh = ss.discretize_foh(0.001).unwrap();
        let gp = ss.exponential_input_weight(0.001, 371.0).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert!((m.phi[(i, j)] - foh.phi[(i, j)]).abs() < 1e-13);
            }
            assert!((m.gamma_begin[i] - foh.gamma_begin[(i, 0)]).abs() < 1e-13);
            assert!((m.gamma_end[i] - foh.gamma_end[(i, 0)]).abs() < 1e-13);
            assert!((m.gamma_transient[i] - gp[(i, 0)]).abs() < 1e-13);
        }
    }

    /// Γ_p for p → the response to e^{−pσ}: compare with a fine trapezoid quadrature of
    /// `∫ e^{A(h−σ)} B e^{−pσ} dσ` using the exact Φ of sub-steps.
    #[test]
    fn transient_map_is_the_convolution() {
        let app = paper::apparatus();
        let (a, b) = app.servo_loop_matrices();
        let (h, p) = (0.01, 371.0);
        let m = IntervalMaps::new(&a, &b, Some(p), h).unwrap();
        let n = 20000;
        let d = h / n as f64;
        let mut acc = Vector4::zeros();
        for i in 0..=n {
            let s = i as f64 * d;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            acc += ((a * (h - s)).exp() * b) * ((-p * s).exp() * w * d);
        }
        assert!(
            (m.gamma_transient - acc).norm() < 1e-8 * acc.norm(),
            "{m:?} {acc}"
        );
    }

    #[test]
    fn splitting_at_an_inside_breakpoint_is_exact() {
        // T = 1.755 s at h = 10 ms puts the end jump inside an interval; at h = 0.5 ms it is a
        // sample instant. Both must agree at common samples to FOH accuracy.
        let app = paper::apparatus();
        let p = Profile::quintic(45.0 * DEG, 1.755).unwrap();
        let c = CorrectedCommand::new(p, Correction::Full, &app).unwrap();
        let coarse = ServoLoopSimulator::new(&app, c, 0.01).unwrap().run(300);
        assert_eq!(
            ServoLoopSimulator::new(&app, c, 0.01).unwrap().splits.len(),
            1
        );
        let fine = ServoLoopSimulator::new(&app, c, 0.0005).unwrap().run(6000);
        for k in 0..=300 {
            let e = (coarse.arm_rad()[k] - fine.arm_rad()[20 * k]).abs() / DEG;
            assert!(e < 2e-3, "k={k}: {e}");
        }
    }
}
