//! Arm-tip feedback (the paper's "Feedback Control"): the motor as a velocity servo,
//! `τ_d ẍ + ẋ = u`, `u = G·(compensated error)`.

use crate::lti::Tf;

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
