//! Arm-tip feedback (the paper's "Feedback Control"): the motor as a velocity servo,
//! `τ_d ẍ + ẋ = u`, `u = G·(compensated error)`, the arm its first mode, and position feedback
//! from the arm tip only.
//!
//! ```text
//!  y_c ──► C(s) ──►(+)──► G ──► u ──► 1/(s(1 + τ_d s)) ──► x ──► F(s) ──┬──► y
//!                   ▲ −                                                 │
//!                   └──────────────── C(s)·H(s) ◄───────────────────────┘
//!  u = G·C(s)·(y_c − H(s) y)
//! ```
//! | scheme | forward C(s) | feedback H(s) | `u` |
//! |---|---|---|---|
//! | `none` | 1 | 1 | `G (y_c − y)` |
//! | `double_lead` (Eq. 18) | 1 | `(1 + a s)²` | `G (y_c − y − 2a ẏ − a² ÿ)` |
//! | `pd_forward` (Eqs. 19–20) | `1 + a₁ s` | `1 + a₂ s²` | `G (1 + a₁ s)(y_c − y − a₂ ÿ)` |
//! | `custom` | `C(s)` | `H(s)` | `G C(s)(y_c − H(s) y)` |
//!
//! The open loop is `L(s) = G C(s) H(s) P(s)` with the plant `P = Y/U` the product of
//! Eq. 17's factors (a)–(d) divided by G; for `pd_forward` the forward P-D and the feedback
//! P-D² multiply in the loop: `L = (a)(b)(c)(d)·(1 + a₁ s)(1 + a₂ s²)`.
//!
//! ## Exact realisation (no numerical differentiation)
//! State `[x, ẋ, y, ẏ]` ([`Apparatus::velocity_plant_matrices`]), input `u`. The controller is
//! `u = K_r(s) y_c − K_y(s) y` with `K_r = G C`, `K_y = G C H` over the common denominator
//! `D_k = D_C D_H`. Dividing, `K = q(s) + (strictly proper remainder)`:
//! - the remainders are realised in observable canonical form with `deg D_k` states of their own
//!   (driven by `y_c` and `y`) — a custom compensator with dynamics adds states;
//! - `q_y(s) y = Σ q_{y,i} y^{(i)}` is taken from the plant's own states: `y`, `ẏ` are states,
//!   `ÿ = ω_a²(x − y) + 2ζ_aω_a(ẋ − ẏ)` is what the accelerometer measures (a state function),
//!   and `y⃛ = r_acc·(A s + B u)` involves `u` itself: the algebraic loop
//!   `u = … − q_{y,3}(r_acc A s + r_acc B u)` is solved exactly, `u = κ(…)`,
//!   `κ = 1/(1 + q_{y,3} r_acc B)`, with `r_acc B = 2ζ_aω_a/τ_d`. (`deg q_y ≤ 3`: the plant has
//!   relative degree 3; more would need `u̇`.)
//! - `q_r(s) y_c = Σ q_{r,i} y_c^{(i)}` (the forward P-D acting on the command, `a₁ ẏ_c`) is
//!   removed by a change of state: with `ṡ = A_cl s + Σ_{i=0}^{m} b_i y_c^{(i)}`, put
//!   `s = z + Σ_{i=1}^{m} β_i y_c^{(i−1)}`, `β_m = b_m`, `β_i = b_i + A_cl β_{i+1}`; then
//!   `ż = A_cl z + (b_0 + A_cl β_1) y_c`. This is the closed loop as a proper system of `y_c`
//!   alone; the outputs `x`, `y` pick up the feedthrough `C β_1 y_c` (zero here, since β_1 only
//!   drives ẋ) and, for `m ≥ 3`, analytic derivatives of the command.
//!
//! `z` is then simulated with the matrix exponential, the command linear between samples
//! (first-order hold: exact for a ramp) and, for the full feedforward correction, its
//! exponential transient exactly; intervals are split at the profile's breakpoints (sample
//! instants within `10⁻⁶ h` of one are snapped onto it). The maps of the whole step and of the
//! few steps next to a breakpoint are computed before the first step, and the command is
//! evaluated from its polynomial pieces ([`CommandPieces`]) once per sample, so the step loop
//! of [`simulate_loop_into`] costs one matrix–vector product (fixed-size matrices up to 8
//! states) and one Horner evaluation per step, and does not allocate.

use crate::feedforward::{CommandPieces, CorrectedCommand, Side};
use crate::freq::{self, Analysis, LoopFactor, OpenLoop};
use crate::lti::{Complex, Continuous, Poly, StateSpace, Tf};
use crate::plant::Apparatus;
use crate::response::SimResult;
use crate::Error;
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

/// The compensator arrangement (`[feedback] scheme = …`).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FeedbackScheme {
    /// Unity feedback of the tip position: `u = G (y_c − y)`.
    None,
    /// Eq. 18: `(1 + a s)²` in the feedback path: `u = G (y_c − y − 2a ẏ − a² ÿ)`.
    DoubleLead {
        /// a (s).
        lead_s: f64,
    },
    /// Eqs. 19–20: `ERP = y_c − (y + a₂ ÿ)`, `u = G (1 + a₁ s) ERP`.
    PdForward {
        /// a₁ (s), the P-D term on the position error.
        pd_s: f64,
        /// a₂ (s²), the P-D² term in the feedback path.
        pd2_s2: f64,
    },
    /// Any forward compensator C(s) (on the error, before the gain G) and feedback H(s)
    /// (on the tip position): `u = G C(s) (y_c − H(s) y)`.
    Custom {
        /// C(s).
        forward: Tf,
        /// H(s).
        feedback: Tf,
    },
}

impl FeedbackScheme {
    /// The paper's double lead, `a = 0.2 s` (Eq. 18, Fig. 11).
    pub const PAPER_DOUBLE_LEAD: FeedbackScheme = FeedbackScheme::DoubleLead {
        lead_s: crate::paper::LEAD_S,
    };
    /// The paper's P-D forward + P-D² feedback, `a₁ = 0.2 s`, `a₂ = 0.04 s²` (Eqs. 19–20, Fig. 13).
    pub const PAPER_PD_FORWARD: FeedbackScheme = FeedbackScheme::PdForward {
        pd_s: crate::paper::PD_S,
        pd2_s2: crate::paper::PD2_S2,
    };

    /// The scenario-file name: `none`, `double_lead`, `pd_forward`, `custom`.
    pub fn name(&self) -> &'static str {
        match self {
            FeedbackScheme::None => "none",
            FeedbackScheme::DoubleLead { .. } => "double_lead",
            FeedbackScheme::PdForward { .. } => "pd_forward",
            FeedbackScheme::Custom { .. } => "custom",
        }
    }

    /// Checks the coefficients.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a negative or non-finite `lead_s`, `pd_s`, `pd2_s2`, or
    /// a custom compensator with a zero numerator.
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::require_non_negative;
        match self {
            FeedbackScheme::None => {}
            FeedbackScheme::DoubleLead { lead_s } => {
                require_non_negative("lead_s", *lead_s)?;
            }
            FeedbackScheme::PdForward { pd_s, pd2_s2 } => {
                require_non_negative("pd_s", *pd_s)?;
                require_non_negative("pd2_s2", *pd2_s2)?;
            }
            FeedbackScheme::Custom { forward, feedback } => {
                if forward.num().is_zero() {
                    return Err(Error::invalid(
                        "forward_num",
                        "the forward compensator is zero: the loop would be open",
                    ));
                }
                if feedback.num().is_zero() {
                    return Err(Error::invalid(
                        "feedback_num",
                        "the feedback compensator is zero: there would be no feedback",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The forward compensator C(s) (acting on the error before G).
    pub fn forward_tf(&self) -> Tf {
        match self {
            FeedbackScheme::PdForward { pd_s, .. } => Tf::polynomial(Poly::new(vec![1.0, *pd_s])),
            FeedbackScheme::Custom { forward, .. } => forward.clone(),
            _ => Tf::gain(1.0),
        }
    }

    /// The feedback compensator H(s) (acting on the tip position y).
    pub fn feedback_tf(&self) -> Tf {
        match self {
            FeedbackScheme::DoubleLead { lead_s } => {
                Tf::polynomial(Poly::new(vec![1.0, *lead_s]).pow(2))
            }
            FeedbackScheme::PdForward { pd2_s2, .. } => {
                Tf::polynomial(Poly::new(vec![1.0, 0.0, *pd2_s2]))
            }
            FeedbackScheme::Custom { feedback, .. } => feedback.clone(),
            FeedbackScheme::None => Tf::gain(1.0),
        }
    }

    /// The compensator's factors of the open loop, labelled for plots (empty for `none`).
    pub fn loop_factors(&self) -> Vec<LoopFactor> {
        match self {
            FeedbackScheme::None => Vec::new(),
            FeedbackScheme::DoubleLead { lead_s } => vec![LoopFactor {
                label: format!("double lead (1 + {lead_s} s)²"),
                tf: self.feedback_tf(),
            }],
            FeedbackScheme::PdForward { pd_s, pd2_s2 } => vec![
                LoopFactor {
                    label: format!("P-D 1 + {pd_s} s (forward)"),
                    tf: self.forward_tf(),
                },
                LoopFactor {
                    label: format!("P-D² 1 + {pd2_s2} s² (feedback)"),
                    tf: self.feedback_tf(),
                },
            ],
            FeedbackScheme::Custom { forward, feedback } => vec![
                LoopFactor {
                    label: format!("C(s) = {forward} (forward)"),
                    tf: forward.clone(),
                },
                LoopFactor {
                    label: format!("H(s) = {feedback} (feedback)"),
                    tf: feedback.clone(),
                },
            ],
        }
    }
}

/// The arm-tip feedback loop: a plant and a compensator scheme. The loop gain is the plant's
/// servo gain G (`[servo] gain_per_s`).
///
/// ```
/// use flexarm::feedback::{FeedbackScheme, TipFeedback};
/// let lp = TipFeedback::new(flexarm::paper::apparatus(), FeedbackScheme::PAPER_DOUBLE_LEAD).unwrap();
/// // Stable at G = 3.4 1/s; the closed loop's DC gain is 1 (type-1 loop, H(0) = 1).
/// assert!(lp.closed_loop_poles().iter().all(|p| p.re < 0.0));
/// assert!((lp.closed_loop_tf().dc_gain() - 1.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TipFeedback {
    plant: Apparatus,
    scheme: FeedbackScheme,
}

/// The realised closed loop `ż = A z + b y_c`, state `s = z + Σ β_i y_c^{(i−1)}` where
/// `s = [x, ẋ, y, ẏ, w…]` (plant states, then the compensator's own states `w`).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoop {
    /// `A_cl` (n × n), n = 4 + compensator states.
    pub a: DMatrix<f64>,
    /// The input vector of the shifted state z (n).
    pub b: DVector<f64>,
    /// `β_1 … β_m`: `s = z + Σ_{i=1}^{m} β_i y_c^{(i−1)}`.
    pub shifts: Vec<DVector<f64>>,
}

/// State index of the hub position x in [`ClosedLoop`].
pub const STATE_X: usize = 0;
/// State index of the tip position y in [`ClosedLoop`].
pub const STATE_Y: usize = 2;

impl ClosedLoop {
    /// The closed-loop poles (eigenvalues of `A_cl`).
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the eigenvalue iteration does not converge.
    pub fn poles(&self) -> Result<Vec<Complex>, Error> {
        freq::jw::eigenvalues(&self.a).ok_or_else(|| Error::Degenerate {
            what: "closed-loop state matrix".into(),
            reason: "the eigenvalue iteration did not converge".into(),
        })
    }

    /// As a state-space system of `y_c` with outputs `[x, y]` (rad), in the shifted state z:
    /// `y_out = C z + C β_1 y_c` (the higher shifts, which need command derivatives, omitted).
    pub fn system(&self) -> StateSpace<Continuous> {
        let n = self.a.nrows();
        let mut c = DMatrix::zeros(2, n);
        c[(0, STATE_X)] = 1.0;
        c[(1, STATE_Y)] = 1.0;
        let mut d = DMatrix::zeros(2, 1);
        if let Some(b1) = self.shifts.first() {
            d[(0, 0)] = b1[STATE_X];
            d[(1, 0)] = b1[STATE_Y];
        }
        StateSpace::<Continuous>::new(
            self.a.clone(),
            DMatrix::from_column_slice(n, 1, self.b.as_slice()),
            c,
            d,
        )
        .expect("the closed-loop matrices have consistent shapes")
    }

    /// The highest command derivative the outputs x, y need (0: only y_c itself).
    pub fn output_derivative_order(&self) -> usize {
        let mut order = 0;
        for (i, beta) in self.shifts.iter().enumerate() {
            if beta[STATE_X] != 0.0 || beta[STATE_Y] != 0.0 {
                order = order.max(i);
            }
        }
        order
    }
}

impl TipFeedback {
    /// A loop of `plant` with `scheme`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] from [`FeedbackScheme::validate`].
    pub fn new(plant: Apparatus, scheme: FeedbackScheme) -> Result<Self, Error> {
        scheme.validate()?;
        Ok(Self { plant, scheme })
    }

    /// The plant.
    pub fn plant(&self) -> &Apparatus {
        &self.plant
    }

    /// The scheme.
    pub fn scheme(&self) -> &FeedbackScheme {
        &self.scheme
    }

    /// The loop gain G (1/s).
    pub fn gain_per_s(&self) -> f64 {
        self.plant.servo.gain_per_s()
    }

    /// The open loop `L = (a)(b)(c)(d)·C·H` as labelled factors (Eq. 17 and the compensator).
    pub fn open_loop(&self) -> OpenLoop {
        let mut ol = OpenLoop::eq17(&self.plant);
        ol.factors.extend(self.scheme.loop_factors());
        ol
    }

    /// The plant `P(s) = Y/U = ω_a²(1 + 2ζ_a s/ω_a)/(s(1 + τ_d s)(s² + 2ζ_aω_a s + ω_a²))`.
    pub fn plant_tf(&self) -> Tf {
        let [_, b, c, d] = self.plant.open_loop_factors();
        let tau = self.plant.servo.time_constant_s();
        Tf::new(vec![1.0], vec![1.0, tau])
            .expect("valid")
            .series(&b)
            .series(&c)
            .series(&d)
    }

    /// The closed loop `Y/Y_c = G C P/(1 + G C H P)` (no cancellation).
    pub fn closed_loop_tf(&self) -> Tf {
        let g = self.gain_per_s();
        let c = self.scheme.forward_tf();
        let h = self.scheme.feedback_tf();
        let p = self.plant_tf();
        let num = &(&c.num().scale(g) * p.num()) * h.den();
        Tf::from_polys(num, self.characteristic_polynomial())
            .expect("the characteristic polynomial of a validated loop is not zero")
    }

    /// The characteristic polynomial `D_C D_H D_P + G N_C N_H N_P` (= `D_L + N_L`).
    pub fn characteristic_polynomial(&self) -> Poly {
        freq::stability::characteristic_polynomial(&self.open_loop().total())
    }

    /// The closed-loop poles, roots of the characteristic polynomial.
    pub fn closed_loop_poles(&self) -> Vec<Complex> {
        freq::closed_loop_poles(&self.open_loop().total())
    }

    /// The full frequency-domain analysis of the loop ([`freq::analyze`]).
    ///
    /// # Errors
    /// As [`freq::analyze`].
    pub fn analyze(&self) -> Result<Analysis, Error> {
        freq::analyze(&self.open_loop())
    }

    /// The stability of the loop from its closed-loop poles (the roots of the characteristic
    /// polynomial), with the critical gain. Cheap: no frequency grid.
    ///
    /// # Errors
    /// [`Error::Degenerate`] for a loop whose per-unit-gain open loop is degenerate.
    pub fn stability(&self) -> Result<LoopStability, Error> {
        let ol = self.open_loop();
        let poles = freq::closed_loop_poles(&ol.total());
        let gs = freq::gain_stability(&ol.per_unit_gain()?, ol.gain_per_s);
        Ok(LoopStability {
            stable: freq::stability::verdict(&poles) == freq::Verdict::Stable,
            critical_gain_per_s: gs.critical_gain_per_s,
            closed_loop_poles: poles.iter().map(|p| [p.re, p.im]).collect(),
        })
    }

    /// Realises the closed loop exactly (module docs).
    ///
    /// # Errors
    /// [`Error::Unsupported`] when `G C H` exceeds the plant's relative degree by more than 3
    /// (its realisation would need `u̇`); [`Error::Degenerate`] when the algebraic loop is
    /// singular (`1 + q_{y,3} r_acc B = 0`).
    pub fn realize(&self) -> Result<ClosedLoop, Error> {
        let g = self.gain_per_s();
        let c = self.scheme.forward_tf();
        let h = self.scheme.feedback_tf();
        let dk = c.den() * h.den();
        let lead = dk.leading();
        let dk = dk.scale(1.0 / lead);
        let nr = (c.num() * h.den()).scale(g / lead);
        let ny = (c.num() * h.num()).scale(g / lead);
        let (qr, rr) = nr.div_rem(&dk)?;
        let (qy, ry) = ny.div_rem(&dk)?;
        if !qy.is_zero() && qy.degree() > 3 {
            return Err(Error::Unsupported {
                what: format!(
                    "a feedback compensator G·C·H of polynomial degree {}",
                    qy.degree()
                ),
                reason: "the plant's relative degree is 3, so only y, ẏ, ÿ and y⃛ can be taken \
                         from its states; a higher derivative of the tip position would need u̇"
                    .into(),
            });
        }
        let (ap, bp) = self.plant.velocity_plant_matrices();
        let racc = self.plant.arm_acceleration_row();
        let nk = dk.degree();
        let n = 4 + nk;
        let a4 = DMatrix::from_fn(4, 4, |i, j| ap[(i, j)]);
        let b4 = DVector::from_fn(4, |i, _| bp[i]);
        let racc_v = DVector::from_row_slice(&racc);
        let racc_a = a4.transpose() * &racc_v; // (r_acc A)ᵀ
        let racc_b = racc_v.dot(&b4);
        let loop_gain = 1.0 + qy.coeff(3) * racc_b;
        if loop_gain.abs() <= 1e-12 {
            return Err(Error::Degenerate {
                what: "arm-tip feedback loop".into(),
                reason: "the algebraic loop through the derivative of the acceleration feedback \
                         is singular (1 + q₃·2ζ_aω_a/τ_d = 0)"
                    .into(),
            });
        }
        let kappa = 1.0 / loop_gain;
        // K_s: the row with q_y(s) y = K_s s + q_{y,3} r_acc B u.
        let mut ks = DVector::<f64>::zeros(4);
        ks[2] += qy.coeff(0);
        ks[3] += qy.coeff(1);
        ks += &racc_v * qy.coeff(2);
        ks += &racc_a * qy.coeff(3);

        let mut a = DMatrix::<f64>::zeros(n, n);
        let a_ss = &a4 - (&b4 * ks.transpose()) * kappa;
        a.view_mut((0, 0), (4, 4)).copy_from(&a_ss);
        if nk > 0 {
            // Observable canonical form of [rr, −ry]/dk: A_o[i][nk−1] = −d_i, subdiagonal 1,
            // C_o = e_{nk−1}ᵀ, B_o columns the numerator coefficients.
            for i in 0..nk {
                a[(4 + i, 4 + nk - 1)] = -dk.coeff(i);
                if i > 0 {
                    a[(4 + i, 4 + i - 1)] = 1.0;
                }
                // w driven by y = s[2] with −ry.
                a[(4 + i, 2)] = -ry.coeff(i);
            }
            // u gets κ C_o w: column of the last compensator state.
            for r in 0..4 {
                a[(r, 4 + nk - 1)] += kappa * b4[r];
            }
        }
        let m = if qr.is_zero() { 0 } else { qr.degree() };
        let mut bs: Vec<DVector<f64>> = (0..=m)
            .map(|i| {
                let mut v = DVector::<f64>::zeros(n);
                for r in 0..4 {
                    v[r] = kappa * b4[r] * qr.coeff(i);
                }
                v
            })
            .collect();
        for i in 0..nk {
            bs[0][4 + i] = rr.coeff(i);
        }
        let mut shifts = vec![DVector::<f64>::zeros(n); m];
        if m >= 1 {
            shifts[m - 1] = bs[m].clone();
            for i in (1..m).rev() {
                shifts[i - 1] = &bs[i] + &a * &shifts[i];
            }
        }
        let b = if m >= 1 {
            &bs[0] + &a * &shifts[0]
        } else {
            bs[0].clone()
        };
        Ok(ClosedLoop { a, b, shifts })
    }
}

pub use crate::error::format_poles;

/// Describes the stable gain range of a loop for a message, e.g. `0 < G < 0.149 1/s`.
pub fn describe_stable_gains(gs: &freq::GainStability) -> String {
    if gs.stable_intervals.is_empty() {
        return "no positive gain stabilises it".into();
    }
    let parts: Vec<String> = gs
        .stable_intervals
        .iter()
        .map(|iv| match (iv.lo_per_s > 0.0, iv.hi_per_s) {
            (false, Some(h)) => format!("G < {h:.4} 1/s"),
            (true, Some(h)) => format!("{:.4} < G < {h:.4} 1/s", iv.lo_per_s),
            (true, None) => format!("G > {:.4} 1/s", iv.lo_per_s),
            (false, None) => "every G > 0".into(),
        })
        .collect();
    format!("it is stable only for {}", parts.join(" or "))
}

/// Stability of a loop, as the sweep and the CLI need it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LoopStability {
    /// Whether every closed-loop pole is strictly in the left half-plane.
    pub stable: bool,
    /// The critical gain (1/s) of [`freq::GainStability::critical_gain_per_s`].
    pub critical_gain_per_s: Option<f64>,
    /// The closed-loop poles, `[re, im]`.
    pub closed_loop_poles: Vec<[f64; 2]>,
}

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
    grid: Grid,
    /// The interval maps, in dynamic matrices.
    sim: Simulator<Dyn>,
    samples: SampledCommand,
}

impl TipLoopSimulator {
    /// Realises `tip`'s loop, refuses what cannot be simulated, and computes the maps for
    /// `step_s` (s).
    ///
    /// # Errors
    /// - [`Error::UnstableLoop`] when the closed loop has poles in the right half-plane (the
    ///   message names them and the critical gain); nothing is simulated.
    /// - [`Error::InvalidParameter`] for a non-positive `step_s`; [`Error::Unsupported`] for
    ///   compensators the realisation cannot take, or a forward compensator whose outputs would
    ///   need derivatives of a corrected command; [`Error::NonFinite`] when a map overflows.
    pub fn new(tip: &TipFeedback, command: CorrectedCommand, step_s: f64) -> Result<Self, Error> {
        let cl = tip.realize()?;
        let poles = cl.poles()?;
        if freq::stability::rhp_count(&poles) > 0 {
            let ol = tip.open_loop();
            let gs = freq::gain_stability(&ol.per_unit_gain()?, ol.gain_per_s);
            let mut unstable: Vec<[f64; 2]> = poles
                .iter()
                .filter(|p| p.re > freq::stability::MARGINAL_TOL * p.norm().max(1.0))
                .map(|p| [p.re, p.im])
                .collect();
            unstable.sort_by(|a, b| b[1].total_cmp(&a[1]));
            return Err(Error::UnstableLoop {
                scheme: tip.scheme().name().into(),
                gain_per_s: tip.gain_per_s(),
                unstable_poles: unstable,
                critical_gain_per_s: gs.critical_gain_per_s,
                stable_gains: describe_stable_gains(&gs),
            });
        }
        let order = cl.output_derivative_order();
        if order > 0 && command.correction() != crate::feedforward::Correction::None {
            return Err(Error::Unsupported {
                what: "this forward compensator together with a feedforward correction".into(),
                reason: format!(
                    "the hub and tip outputs would need derivative {order} of the corrected command"
                ),
            });
        }
        let grid = Grid::new(step_s)?;
        let sim = Simulator::new(&cl, &grid, &command)?;
        let samples = SampledCommand::new(&command, &cl, order, step_s);
        Ok(Self { grid, sim, samples })
    }

    /// The step size (s).
    pub fn step_s(&self) -> f64 {
        self.grid.h
    }

    /// Simulates `n_intervals` steps from rest, writing the samples `t_0 … t_N` into `out`
    /// (resized to `N + 1`, reusing its allocation).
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
        out.resize(n_intervals + 1);
        // Fixed-size matrices on the stack for the usual orders (4 plant states and up to 4 of a
        // compensator), the dynamic ones above.
        let sim = &self.sim;
        match sim.full.gb.len() {
            4 => self.steps(&sim.fixed(Const::<4>), n_intervals, out),
            5 => self.steps(&sim.fixed(Const::<5>), n_intervals, out),
            6 => self.steps(&sim.fixed(Const::<6>), n_intervals, out),
            7 => self.steps(&sim.fixed(Const::<7>), n_intervals, out),
            8 => self.steps(&sim.fixed(Const::<8>), n_intervals, out),
            _ => self.steps(sim, n_intervals, out),
        }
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
    /// Steps the loop from rest through every interval with `sim`'s maps, writing the samples
    /// into `out` (already sized `n + 1`). Does not allocate for fixed `D`; for `Dyn`, only the
    /// two state vectors before the first step.
    fn steps<D: Dim>(&self, sim: &Simulator<D>, n: usize, out: &mut SimResult)
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let (grid, samples) = (&self.grid, &self.samples);
        let h = grid.h;
        let dim = sim.full.gb.shape_generic().0;
        // The state and the scratch vector the step writes into: swapped, never reallocated.
        let mut z = OVector::<f64, D>::zeros_generic(dim, Const::<1>);
        let mut scratch = z.clone();
        let mut splits = sim.splits.iter().peekable();
        let columns = out.columns_mut();
        let pc = &samples.pieces;
        // The command at t_k from the right: piece, time, polynomial part, desired position,
        // transient. Every profile's first breakpoint is t = 0, where piece 0 starts.
        let (mut cur, mut t) = (0, 0.0);
        let (mut begin, mut position, mut transient) = samples.right(0, 0.0);
        for k in 0..=n {
            let r = begin + transient;
            let (mut x, mut y) = (z[STATE_X], z[STATE_Y]);
            for (i, w) in samples.output_shifts.iter().enumerate() {
                let v = if i == 0 {
                    r
                } else {
                    samples.derivative(i, cur, t)
                };
                x += w[0] * v;
                y += w[1] * v;
            }
            columns.t_s[k] = k as f64 * h;
            columns.command_rad[k] = position;
            columns.corrected_command_rad[k] = r;
            columns.servo_rad[k] = x;
            columns.arm_rad[k] = y;
            if k == n {
                break;
            }
            match splits.next_if(|s| s.k == k) {
                Some(s) => {
                    for (j, m) in s.maps.iter().enumerate() {
                        // 0 ≤ a < b: the command is on a piece at a⁺ and at b⁻.
                        let (a, b) = (s.points[j], s.points[j + 1]);
                        let ia = pc.piece(a, Side::Right).unwrap_or(0);
                        let ib = pc.piece(b, Side::Left).unwrap_or(0);
                        let (pb, _, tb) = samples.right(ia, a);
                        let pe = pc.eval(ib, b).0;
                        m.step(&mut z, &mut scratch, pb, pe, tb);
                    }
                    t = s.points[s.maps.len()];
                    cur = pc.piece(t, Side::Right).unwrap_or(0);
                    (begin, position, transient) = samples.right(cur, t);
                }
                None => {
                    // A whole step: no breakpoint strictly inside, so it ends on the current
                    // piece, and the only breakpoint its end can be snapped onto is where the
                    // next piece starts (as `Grid::sample`, with one comparison); its end is
                    // the next step's start unless that piece starts there.
                    let mut te = (k + 1) as f64 * h;
                    let boundary =
                        cur + 1 < pc.count && (te - pc.starts[cur + 1]).abs() <= grid.snap_tol;
                    if boundary {
                        te = pc.starts[cur + 1];
                    }
                    let (end, end_position) = pc.eval(cur, te);
                    sim.full.step(&mut z, &mut scratch, begin, end, transient);
                    t = te;
                    if boundary {
                        cur += 1;
                        (begin, position, transient) = samples.right(cur, te);
                    } else {
                        (begin, position) = (end, end_position);
                        transient = samples.decayed(transient);
                    }
                }
            }
        }
    }
}

/// Beyond this step index (2⁵², where `k·h` stops being exact in f64) no run goes: a
/// breakpoint further out needs no split step.
const MAX_STEP_INDEX: usize = 1 << 52;

/// The sample grid `t_k = k·h`, each instant snapped onto a breakpoint of the command within
/// `10⁻⁶ h` (a sample computed as `k·h` may miss a breakpoint by rounding), and which steps are
/// whole.
struct Grid {
    h: f64,
    snap_tol: f64,
}

impl Grid {
    fn new(h: f64) -> Result<Self, Error> {
        crate::error::require_positive("step_s", h)?;
        Ok(Self {
            h,
            snap_tol: 1e-6 * h,
        })
    }

    /// The sample instant `t_k` (s).
    #[inline]
    fn sample(&self, k: usize, command: &CorrectedCommand) -> f64 {
        command.snap(k as f64 * self.h, self.snap_tol)
    }

    /// How the step from `t_k` to `t_{k+1}` is taken: `None` for a whole step — no breakpoint
    /// strictly inside, and neither end moved by snapping (beyond rounding, `10⁻¹² h`) — which
    /// takes the map of `h`; otherwise the points `t_k`, the distinct breakpoints strictly
    /// inside, `t_{k+1}` (at most 6: a profile has at most 4 breakpoints) and their count.
    fn split(&self, k: usize, command: &CorrectedCommand) -> Option<([f64; 6], usize)> {
        let (g0, g1) = (k as f64 * self.h, (k + 1) as f64 * self.h);
        let (t0, t1) = (self.sample(k, command), self.sample(k + 1, command));
        let (bps, nb) = command.breakpoints();
        let mut points = [0.0; 6];
        points[0] = t0;
        let mut count = 1;
        for &b in &bps[..nb] {
            // Sorted; a repeated breakpoint would give an empty sub-interval: skipped.
            if b > points[count - 1] && b < t1 {
                points[count] = b;
                count += 1;
            }
        }
        let rounding = 1e-12 * self.h;
        if count == 1 && (t0 - g0).abs() <= rounding && (t1 - g1).abs() <= rounding {
            return None;
        }
        points[count] = t1;
        Some((points, count + 1))
    }

    /// The steps `k < n` that are not whole, in increasing order, with their points. Only the
    /// steps next to a breakpoint can be: a step is split by a breakpoint strictly inside it,
    /// or has an end snapped onto one, so `t_b` lies within `[t_k − 10⁻⁶ h, t_{k+1} + 10⁻⁶ h]`;
    /// the candidates searched reach one step further on each side.
    fn split_steps(&self, n: usize, command: &CorrectedCommand) -> Vec<(usize, [f64; 6], usize)> {
        let mut steps: Vec<(usize, [f64; 6], usize)> = Vec::new();
        if n == 0 {
            return steps;
        }
        let (bps, nb) = command.breakpoints();
        let last = (n - 1) as f64;
        for &tb in &bps[..nb] {
            let lo = (((tb - self.snap_tol) / self.h).floor() - 1.0).max(0.0);
            let hi = (((tb + self.snap_tol) / self.h).floor() + 1.0).min(last);
            if lo > hi {
                continue; // beyond the end of the run
            }
            for k in lo as usize..=hi as usize {
                if steps.iter().any(|s| s.0 == k) {
                    continue;
                }
                if let Some((points, count)) = self.split(k, command) {
                    steps.push((k, points, count));
                }
            }
        }
        steps.sort_by_key(|s| s.0);
        steps
    }
}

/// Interval maps of `ż = A z + b r`: `z⁺ = Φ z + Γ_b P_b + Γ_e P_e + Γ_p T_b` for a command
/// `r = P + T` with P linear over the interval and `T = T_b e^{−p(t − t_b)}`; `D` is the state
/// dimension, fixed (`Const<N>`, on the stack) or dynamic.
struct IntervalMap<D: Dim>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    phi: OMatrix<f64, D, D>,
    gb: OVector<f64, D>,
    ge: OVector<f64, D>,
    gp: OVector<f64, D>,
}

impl<D: Dim> IntervalMap<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `z ← Φ z + Γ_b P(a⁺) + Γ_e P(b⁻) + Γ_p T(a⁺)` over `[a, b]`, given `pb = P(a⁺)`,
    /// `pe = P(b⁻)`, `tb = T(a⁺)`, through `scratch` (both keep their storage: the two are
    /// swapped). Always inlined: with fixed sizes the state then stays in registers; a
    /// call per step, which the compiler chose in some builds, made Fig. 11 a third slower.
    #[inline(always)]
    fn step(
        &self,
        z: &mut OVector<f64, D>,
        scratch: &mut OVector<f64, D>,
        pb: f64,
        pe: f64,
        tb: f64,
    ) {
        scratch.gemv(1.0, &self.phi, z, 0.0);
        // Summed in the order of `Φ z + Γ_b P_b + Γ_e P_e + Γ_p T_b`, term by term.
        for (i, s) in scratch.iter_mut().enumerate() {
            *s = *s + self.gb[i] * pb + self.ge[i] * pe + self.gp[i] * tb;
        }
        std::mem::swap(z, scratch);
    }

    /// The same map with dimension type `E` (the same size).
    fn to_dim<E: Dim>(&self, e: E) -> IntervalMap<E>
    where
        DefaultAllocator: Allocator<E, E> + Allocator<E>,
    {
        let v =
            |x: &OVector<f64, D>| OVector::<f64, E>::from_fn_generic(e, Const::<1>, |i, _| x[i]);
        IntervalMap {
            phi: OMatrix::<f64, E, E>::from_fn_generic(e, e, |i, j| self.phi[(i, j)]),
            gb: v(&self.gb),
            ge: v(&self.ge),
            gp: v(&self.gp),
        }
    }
}

/// A step that is not whole: its points and the map of each sub-interval between them.
struct Split<D: Dim>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    k: usize,
    /// `t_k`, the breakpoints inside, `t_{k+1}` (`maps.len() + 1` of them used).
    points: [f64; 6],
    maps: Vec<IntervalMap<D>>,
}

/// Every map a run needs, computed before it starts.
struct Simulator<D: Dim>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    full: IntervalMap<D>,
    /// The steps that are not whole, in increasing `k`.
    splits: Vec<Split<D>>,
}

impl Simulator<Dyn> {
    fn new(cl: &ClosedLoop, grid: &Grid, command: &CorrectedCommand) -> Result<Self, Error> {
        let ss = cl.system();
        let rate = command.transient_rate_rad_s();
        let full = Self::map(&ss, grid.h, rate)?;
        let mut splits = Vec::new();
        // The steps next to every breakpoint a run can reach: a run of any length uses them.
        for (k, points, count) in grid.split_steps(MAX_STEP_INDEX, command) {
            let maps = points[..count]
                .windows(2)
                .map(|w| Self::map(&ss, w[1] - w[0], rate))
                .collect::<Result<Vec<_>, Error>>()?;
            splits.push(Split { k, points, maps });
        }
        Ok(Self { full, splits })
    }

    fn map(
        ss: &StateSpace<Continuous>,
        h: f64,
        rate: Option<f64>,
    ) -> Result<IntervalMap<Dyn>, Error> {
        let foh = ss.discretize_foh(h)?;
        let gp = match rate {
            Some(p) => ss.exponential_input_weight(h, p)?.column(0).into_owned(),
            None => DVector::zeros(ss.a.nrows()),
        };
        Ok(IntervalMap {
            phi: foh.phi,
            gb: foh.gamma_begin.column(0).into_owned(),
            ge: foh.gamma_end.column(0).into_owned(),
            gp,
        })
    }

    /// The same maps in fixed-size matrices (`N` must be the state dimension).
    fn fixed<const N: usize>(&self, n: Const<N>) -> Simulator<Const<N>> {
        debug_assert_eq!(self.full.gb.len(), N);
        Simulator {
            full: self.full.to_dim(n),
            splits: self
                .splits
                .iter()
                .map(|s| Split {
                    k: s.k,
                    points: s.points,
                    maps: s.maps.iter().map(|m| m.to_dim(n)).collect(),
                })
                .collect(),
        }
    }
}

/// The command as the loop samples it: the corrected command's polynomial pieces
/// ([`CommandPieces`]), the derivatives of the desired motion the outputs need, and the
/// weights of the output shifts.
struct SampledCommand {
    pieces: CommandPieces,
    /// `e^{−p h}`: the transient's decay over a whole step (1 without a transient).
    decay: f64,
    /// `[β_i[x], β_i[y]]` for `i = 0 ..= order` (empty without shifts): the outputs are
    /// `x = z_x + Σ β_i[x] y_c^{(i)}`, likewise y (β_i here is the module docs' `β_{i+1}`).
    output_shifts: Vec<[f64; 2]>,
    /// For derivative order `i ≥ 1` of `output_shifts`, at index `i − 1`: the ascending
    /// coefficients of `y_c^{(i)}` on each piece (the position's, differentiated `i` times).
    derivatives: Vec<[[f64; 8]; 5]>,
}

impl SampledCommand {
    fn new(command: &CorrectedCommand, cl: &ClosedLoop, order: usize, h: f64) -> Self {
        let pieces = command.pieces();
        let decay = (-pieces.transient_rate_rad_s * h).exp();
        let output_shifts: Vec<[f64; 2]> = cl
            .shifts
            .iter()
            .take(order + 1)
            .map(|b| [b[STATE_X], b[STATE_Y]])
            .collect();
        let mut derivatives = vec![[[0.0; 8]; 5]; output_shifts.len().saturating_sub(1)];
        for (d, coefficients) in derivatives.iter_mut().enumerate() {
            let i = d + 1;
            for (piece, position) in coefficients.iter_mut().zip(&pieces.position) {
                // d^i/dτ^i Σ_k q_k τ^k = Σ_k q_{k+i} (k+i)!/k! τ^k.
                for k in 0..8usize.saturating_sub(i) {
                    let falling: f64 = (k + 1..=k + i).map(|f| f as f64).product();
                    piece[k] = position[k + i] * falling;
                }
            }
        }
        Self {
            pieces,
            decay,
            output_shifts,
            derivatives,
        }
    }

    /// `(polynomial part, desired position, transient)` on piece `i` at `t_s` (from the right
    /// where the piece starts).
    #[inline]
    fn right(&self, i: usize, t_s: f64) -> (f64, f64, f64) {
        let pc = &self.pieces;
        let (p, y) = pc.eval(i, t_s);
        let tr = pc.transient_gain
            * (pc.epsilon_after[i] * (-pc.transient_rate_rad_s * (t_s - pc.starts[i])).exp());
        (p, y, tr)
    }

    /// The transient one whole step later, `T e^{−p h}`, and exactly 0 once it is below the
    /// normal range (< 2.2·10⁻³⁰⁸ rad, invisible in any output): multiplied by `e^{−p h} > 1/2`
    /// the smallest subnormal rounds back to itself, so it would never reach 0, and every
    /// later step would do arithmetic on subnormals, which is slow.
    #[inline]
    fn decayed(&self, transient: f64) -> f64 {
        let t = transient * self.decay;
        if t.abs() < f64::MIN_POSITIVE {
            0.0
        } else {
            t
        }
    }

    /// `y_c^{(order)}` on piece `i` at `t_s` (Horner), `order ≥ 1`.
    #[inline]
    fn derivative(&self, order: usize, i: usize, t_s: f64) -> f64 {
        let c = &self.derivatives[order - 1][i];
        let tau = t_s - self.pieces.starts[i];
        let n = self.pieces.degree[i].saturating_sub(order);
        let mut v = c[n];
        for k in (0..n).rev() {
            v = v * tau + c[k];
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feedforward::Correction;
    use crate::paper;

    use crate::response::SimResult;
    use crate::scenario::Scenario;

    fn simulate_loop(s: &Scenario) -> Result<SimResult, Error> {
        crate::run::simulate(s).map(crate::run::Simulation::into_response)
    }

    fn simulator(s: &Scenario) -> TipLoopSimulator {
        let tip = TipFeedback::new(s.plant, s.feedback.clone().unwrap()).unwrap();
        let command = CorrectedCommand::new(s.command, s.correction, &s.design_model).unwrap();
        TipLoopSimulator::new(&tip, command, s.simulation.step_s).unwrap()
    }

    fn lp(s: FeedbackScheme) -> TipFeedback {
        TipFeedback::new(paper::apparatus(), s).unwrap()
    }

    #[test]
    fn realisation_poles_are_characteristic_roots() {
        for s in [
            FeedbackScheme::None,
            FeedbackScheme::PAPER_DOUBLE_LEAD,
            FeedbackScheme::PAPER_PD_FORWARD,
            FeedbackScheme::Custom {
                forward: Tf::new(vec![1.0, 0.1], vec![1.0, 0.02]).unwrap(),
                feedback: Tf::new(vec![1.0, 0.3], vec![1.0, 0.05]).unwrap(),
            },
        ] {
            let l = lp(s.clone());
            let cl = l.realize().unwrap();
            let chi = l.characteristic_polynomial();
            for p in cl.poles().unwrap() {
                let v = chi.eval_complex(p);
                let scale: f64 = chi
                    .coeffs()
                    .iter()
                    .enumerate()
                    .map(|(k, c)| c.abs() * p.norm().powi(k as i32))
                    .sum();
                assert!(v.norm() < 1e-10 * scale, "{s:?}: χ({p}) = {v}");
            }
            assert_eq!(cl.a.nrows(), chi.degree(), "{s:?}");
        }
    }

    /// The steps searched next to the breakpoints are exactly the steps that are not whole
    /// (every step checked), for breakpoints inside intervals, on sample instants, and moved
    /// onto them by snapping.
    #[test]
    fn split_steps_are_every_step_that_is_not_whole() {
        use crate::command::Profile;
        use crate::feedforward::Correction;
        let deg = std::f64::consts::PI / 180.0;
        let app = paper::apparatus();
        let profiles = [
            Profile::ramp(45.0 * deg, 1.5).unwrap(),
            // 3·10⁻¹⁰ s past a millisecond: snapped onto (both steps next to it not whole).
            Profile::ramp(45.0 * deg, 1.5 + 3e-10).unwrap(),
            Profile::quintic(45.0 * deg, 1.75).unwrap(),
            Profile::quadratic_spline(45.0 * deg, 1.75, 120.0 * deg).unwrap(),
        ];
        let mut snapped = 0;
        for p in profiles {
            let c = CorrectedCommand::new(p, Correction::None, &app).unwrap();
            for h in [0.001, 0.0007, 0.0003, 0.01, 0.4, 2.5] {
                let grid = Grid::new(h).unwrap();
                let n = (6.0 / h).ceil() as usize;
                let every: Vec<_> = (0..n)
                    .filter_map(|k| grid.split(k, &c).map(|(pts, m)| (k, pts, m)))
                    .collect();
                assert_eq!(grid.split_steps(n, &c), every, "{p:?} h={h}");
                if every.iter().any(|s| s.2 == 2) {
                    snapped += 1;
                }
            }
        }
        assert!(snapped > 0, "no case moved an end by snapping");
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

    #[test]
    fn realisation_matches_closed_loop_tf() {
        for s in [
            FeedbackScheme::PAPER_DOUBLE_LEAD,
            FeedbackScheme::PAPER_PD_FORWARD,
        ] {
            let l = lp(s);
            let sys = l.realize().unwrap().system();
            let tf = l.closed_loop_tf();
            for w in [0.0, 0.5, 5.0, 7.4, 30.0, 300.0] {
                let a = sys.freq_response(w, 1, 0);
                let b = tf.freq_response(w);
                assert!(
                    (a - b).norm() < 1e-10 * (1.0 + b.norm()),
                    "w={w}: {a} vs {b}"
                );
            }
        }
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

    /// The fixed-size steps do the dynamic ones' arithmetic in the same order (Φ z as gemv
    /// sums it, column by column, then the command's terms), so the two give the same bits:
    /// checked for every size the simulation takes on the stack, with steps split at
    /// breakpoints and the full correction's transient.
    #[test]
    fn fixed_size_steps_equal_the_dynamic_ones() {
        fn both<const N: usize>(s: &Scenario) {
            let run = simulator(s);
            let n = s.n_intervals();
            assert_eq!(run.sim.full.gb.len(), N);
            assert!(!run.sim.splits.is_empty());
            let (mut fixed, mut dynamic) = (SimResult::default(), SimResult::default());
            fixed.resize(n + 1);
            dynamic.resize(n + 1);
            run.steps(&run.sim.fixed(Const::<N>), n, &mut fixed);
            run.steps(&run.sim, n, &mut dynamic);
            assert!(fixed == dynamic, "{N} states: {:?}", s.feedback);
        }
        for (c, h) in [(Correction::None, 0.0007), (Correction::Full, 0.0007)] {
            both::<4>(&scenario(FeedbackScheme::PAPER_DOUBLE_LEAD, c, h));
            both::<4>(&scenario(FeedbackScheme::PAPER_PD_FORWARD, c, h));
            both::<5>(&scenario(compensated(5), c, h));
            both::<6>(&scenario(compensated(6), c, h));
            both::<7>(&scenario(compensated(7), c, h));
            both::<8>(&scenario(compensated(8), c, h));
        }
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
        assert_eq!(simulator(&coarse).sim.full.gb.len(), 9);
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

    /// The sampled command — pieces, transient, and the desired motion's derivatives for the
    /// output shifts — equals the analytic evaluation to rounding, on both sides of every
    /// breakpoint, for each profile and correction.
    #[test]
    fn the_sampled_command_is_the_analytic_command() {
        use crate::command::Profile;
        let deg = std::f64::consts::PI / 180.0;
        let app = paper::apparatus();
        // A closed loop whose outputs need every derivative up to 7 (only `shifts` is read).
        let cl = ClosedLoop {
            a: DMatrix::zeros(4, 4),
            b: DVector::zeros(4),
            shifts: vec![DVector::from_element(4, 1.0); 8],
        };
        for p in [
            Profile::quadratic_spline(45.0 * deg, 1.75, 120.0 * deg).unwrap(),
            Profile::quintic(45.0 * deg, 1.75).unwrap(),
            Profile::septic(45.0 * deg, 1.75).unwrap(),
            Profile::ramp(45.0 * deg, 1.5).unwrap(),
        ] {
            for c in [Correction::None, Correction::Simple, Correction::Full] {
                let Ok(command) = CorrectedCommand::new(p, c, &app) else {
                    continue;
                };
                let sc = SampledCommand::new(&command, &cl, 7, 0.001);
                let pc = &sc.pieces;
                let (bps, nb) = command.breakpoints();
                let grid = (0..=250).map(|i| i as f64 * 0.01);
                for (t, side) in grid.map(|t| (t, Side::Right)).chain(
                    bps[..nb]
                        .iter()
                        .flat_map(|&b| [(b, Side::Left), (b, Side::Right)]),
                ) {
                    let Some(i) = pc.piece(t, side) else {
                        continue; // 0 from the left: at rest
                    };
                    let (parts, position) = command.parts_and_position(t, side);
                    let (poly, pos, tr) = sc.right(i, t);
                    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-13 * scale;
                    assert!(close(poly, parts.polynomial_rad, 1.0), "{p:?} {c:?} t={t}");
                    assert!(close(pos, position, 1.0), "{p:?} {c:?} t={t}");
                    assert!(close(tr, parts.transient_rad, 1.0), "{p:?} {c:?} t={t}");
                    let d = match side {
                        Side::Right => p.eval_all(t),
                        Side::Left => p.eval_all_left(t),
                    };
                    for (order, exact) in d.iter().enumerate().skip(1) {
                        // Derivative n scales as D/Tⁿ.
                        let scale = 45.0 * deg / 1.5f64.powi(order as i32) * 1e3;
                        let v = sc.derivative(order, i, t);
                        assert!(
                            close(v, *exact, scale),
                            "{p:?} t={t} order {order}: {v} vs {exact}"
                        );
                    }
                }
            }
        }
    }

    /// The transient reaches exactly 0 (it would stop at the smallest subnormal, whatever the
    /// decay per step).
    #[test]
    fn the_decaying_transient_reaches_zero() {
        let app = paper::apparatus();
        let p = crate::command::Profile::quintic(1.0, 1.75).unwrap();
        let command = CorrectedCommand::new(p, Correction::Full, &app).unwrap();
        let cl = lp(FeedbackScheme::PAPER_DOUBLE_LEAD).realize().unwrap();
        for h in [1e-2, 1e-3, 1e-5] {
            let sc = SampledCommand::new(&command, &cl, 0, h);
            let steps = (800.0 / (command.transient_rate_rad_s().unwrap() * h)) as usize;
            let mut t = 1.0;
            for _ in 0..steps {
                t = sc.decayed(t);
            }
            assert_eq!(t, 0.0, "h = {h}");
        }
    }
}
