//! The apparatus of the paper: a velocity servo with a position loop ([`Servo`]) driving a
//! flexible arm modelled by its first mode ([`Arm`], optionally derived from a [`Beam`]).
//!
//! ```text
//!            position loop (servo-position feedback, Eq. 2–4)
//!  x_c ──►(+)──► G ──► 1/(s(1+τ_d s)) ──┬──► x ──► F(s) ──► y      F(s) = (1 + 2ζ_a s/ω_a)·ω_a²/(s² + 2ζ_aω_a s + ω_a²)
//!         ▲ −                           │
//!         └─────────────────────────────┘
//! ```
//! Sign conventions: all positions positive in the same rotational sense; `x` is the servo
//! (hub) angle after the transmission, `y` the arm-tip angle (tip displacement / L). Internally
//! radians; the models are linear, so any consistent unit works for angles.

mod apparatus;
mod arm;
mod servo;

pub use apparatus::{Apparatus, ServoLoopState};
pub use arm::{Arm, Beam};
pub use servo::{Servo, ServoInternals};
