//! Reproducing the paper: the data behind each figure and one row per quantitative claim.
//! Numerics only; the CLI renders and writes.

/// Whether a simulated value agrees with the paper's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Agreement {
    /// Within the stated tolerance.
    Agrees,
    /// Outside it; the explanation says why.
    Disagrees,
    /// The claim is qualitative; the explanation says what was checked.
    Qualitative,
}

/// One quantitative claim of the paper, set against the simulation.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Claim {
    /// A short stable identifier, e.g. `fig04_arm_overshoot`.
    pub id: String,
    /// The figure it belongs to, e.g. `Fig. 4`.
    pub figure: String,
    /// What is claimed, in words.
    pub quantity: String,
    /// The paper's value as printed (with unit).
    pub paper: String,
    /// The paper's value as a number, where it has one.
    pub paper_value: Option<f64>,
    /// The simulated value.
    pub simulated_value: Option<f64>,
    /// The unit of both values.
    pub unit: String,
    /// The tolerance used for `agrees` (same unit), where numeric.
    pub tolerance: Option<f64>,
    /// The verdict.
    pub agreement: Agreement,
    /// Why they agree or not; whether the paper's value came from simulation or experiment.
    pub explanation: String,
}
