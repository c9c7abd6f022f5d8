//! Feedforward conditioning of the motion command (the paper's "Feedforward Compensation").

/// How the command sent to the servo is conditioned (`[feedforward] correction = …`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Correction {
    /// The command as it is.
    #[default]
    None,
    /// Eq. 13: `y_cor = y_c + (m/k) ÿ_c`.
    Simple,
    /// Eqs. 15–16: the command passed through the inverse of servo and arm.
    Full,
}
