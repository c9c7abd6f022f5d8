//! The compensator schemes: [`FeedbackScheme`], its transfer functions C(s), H(s) and its
//! factors of the open loop.

use crate::freq::LoopFactor;
use crate::lti::{Poly, Tf};
use crate::Error;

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
    /// one above its range ([`COMPENSATOR_TIME_CONSTANT_S`], [`TIME_CONSTANT_SQUARED_S2`]); a
    /// custom compensator with a coefficient outside [`COEFFICIENT`] (named by its list,
    /// `forward_den`), a leading coefficient more than [`MAX_LEADING_RATIO`] below the largest,
    /// or a zero numerator.
    ///
    /// [`COMPENSATOR_TIME_CONSTANT_S`]: crate::limits::COMPENSATOR_TIME_CONSTANT_S
    /// [`TIME_CONSTANT_SQUARED_S2`]: crate::limits::TIME_CONSTANT_SQUARED_S2
    /// [`COEFFICIENT`]: crate::limits::COEFFICIENT
    /// [`MAX_LEADING_RATIO`]: crate::limits::MAX_LEADING_RATIO
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::{require_in, require_non_negative};
        use crate::limits::{COMPENSATOR_TIME_CONSTANT_S, TIME_CONSTANT_SQUARED_S2};
        let ranged = |name: &str, v: f64, range| -> Result<f64, Error> {
            require_in(name, require_non_negative(name, v)?, range)
        };
        match self {
            FeedbackScheme::None => {}
            FeedbackScheme::DoubleLead { lead_s } => {
                ranged("lead_s", *lead_s, COMPENSATOR_TIME_CONSTANT_S)?;
            }
            FeedbackScheme::PdForward { pd_s, pd2_s2 } => {
                ranged("pd_s", *pd_s, COMPENSATOR_TIME_CONSTANT_S)?;
                ranged("pd2_s2", *pd2_s2, TIME_CONSTANT_SQUARED_S2)?;
            }
            FeedbackScheme::Custom { forward, feedback } => {
                coefficients("forward_num", forward.num().coeffs())?;
                coefficients("forward_den", forward.den().coeffs())?;
                coefficients("feedback_num", feedback.num().coeffs())?;
                coefficients("feedback_den", feedback.den().coeffs())?;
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

/// The raw bounds of one coefficient list of a custom compensator (ascending powers of s; a
/// polynomial's trailing zeros are already dropped, so the last is the leading coefficient):
/// each non-zero `|c|` in [`crate::limits::COEFFICIENT`], and the largest at most
/// [`crate::limits::MAX_LEADING_RATIO`] times the leading one. Scale-aware checks of the loop
/// they make belong to the numerics; these refuse what no compensator has.
fn coefficients(name: &str, c: &[f64]) -> Result<(), Error> {
    use crate::error::Number;
    use crate::limits::{COEFFICIENT, MAX_LEADING_RATIO};
    for (i, &x) in c.iter().enumerate() {
        if x != 0.0 && !COEFFICIENT.contains(x.abs()) {
            return Err(Error::invalid(
                name,
                format!(
                    "coefficient {i} (of s^{i}) must be 0 or of magnitude {} to {} (got {})",
                    Number(COEFFICIENT.min),
                    Number(COEFFICIENT.max),
                    Number(x)
                ),
            ));
        }
    }
    if let Some(&lead) = c.last() {
        let largest = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // A few ulps of slack, so that a bound met exactly ((1 + 10⁻⁶ s)⁴) is not refused by
        // the rounding of its product.
        if largest > MAX_LEADING_RATIO * lead.abs() * (1.0 + 4.0 * f64::EPSILON) {
            return Err(Error::invalid(
                name,
                format!(
                    "the leading coefficient (of s^{}) = {} is more than {} times smaller than \
                     the largest, {}: the polynomial's roots would lie beyond any frequency",
                    c.len() - 1,
                    Number(lead),
                    Number(MAX_LEADING_RATIO),
                    Number(largest)
                ),
            ));
        }
    }
    Ok(())
}
