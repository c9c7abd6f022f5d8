//! Reproducing the paper: the data behind each figure and one row per quantitative claim.
//! Numerics only; the CLI renders and writes.
//!
//! Each part of the paper has a submodule whose `run()` returns a [`Reproduction`]:
//! [`feedforward::run`] (Figs. 4–8 on the paper's single-mode model), [`beam::run`] (Figs. 7 and 8
//! again on the beam in three modes, for the claims one mode cannot decide) and
//! [`feedback::run`] (Figs. 9–13). [`run_all`] concatenates them in the paper's order. Each
//! claim's `figure` names the model when it is not the single-mode one (`Fig. 8 (beam, 3 modes)`).
//!
//! Extension point for the feedback part (Figs. 9–13): add `pub mod feedback;` here with a
//! `feedback::run() -> Result<Reproduction, Error>`, call it in [`run_all`], and add a
//! [`FigureData`] variant for any figure that is not a time response (e.g. Bode or Nyquist data);
//! the CLI (`crates/flexarm-cli/src/reproduce.rs`) matches on [`FigureData`] to render it.

pub mod beam;
pub mod feedback;
pub mod feedforward;

use crate::metrics::Metrics;
use crate::response::SimResult;
use crate::scenario::Scenario;
use crate::Error;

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

/// A time-response figure: one simulated scenario (command, corrected command, servo and arm
/// against time), like the paper's Figs. 4–8.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeFigure {
    /// The file stem, e.g. `fig04` (the CLI writes `fig04.csv`, `.svg`, `.png`).
    pub id: String,
    /// The plot title, e.g. `Fig. 4 — Simulated response to quadratic spline`.
    pub title: String,
    /// What the paper's figure showed and whether it was simulation or experiment.
    pub note: String,
    /// The scenario simulated.
    pub scenario: Scenario,
    /// Its simulation.
    pub result: SimResult,
    /// Its metrics.
    pub metrics: Metrics,
}

/// The data behind one reproduced figure.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FigureData {
    /// A time response (Figs. 4–8, 11, 13).
    Time(TimeFigure),
    /// A frequency response of an open loop's factors and total (Figs. 9–10).
    Frequency(feedback::FrequencyFigure),
    /// Several signals against time on one axis (the beam's mode-2 excitation by each command).
    Lines(LinesFigure),
}

/// Several signals of several runs against time, on one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct LinesFigure {
    /// The file stem.
    pub id: String,
    /// The plot title.
    pub title: String,
    /// What it shows.
    pub note: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// Sample times (s), shared by every series.
    pub t_s: Vec<f64>,
    /// `(label, CSV column name, values)`, each as long as `t_s`, in the y axis' unit.
    pub series: Vec<(String, String, Vec<f64>)>,
}

impl FigureData {
    /// The file stem (`fig04`, …).
    pub fn id(&self) -> &str {
        match self {
            FigureData::Time(f) => &f.id,
            FigureData::Frequency(f) => &f.id,
            FigureData::Lines(f) => &f.id,
        }
    }
}

/// Figures and claims of (a part of) the paper.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reproduction {
    /// The figures, in the paper's order.
    pub figures: Vec<FigureData>,
    /// One row per quantitative claim.
    pub claims: Vec<Claim>,
}

impl Reproduction {
    /// Appends another part's figures and claims.
    pub fn extend(&mut self, other: Reproduction) {
        self.figures.extend(other.figures);
        self.claims.extend(other.claims);
    }
}

/// Every part of the paper the project covers, in order.
///
/// # Errors
/// Propagates simulation errors (none are expected for the built-in scenarios).
pub fn run_all() -> Result<Reproduction, Error> {
    #[allow(unused_mut)]
    let mut all = feedforward::run()?;
    all.extend(beam::run()?);
    all.extend(feedback::run()?);
    Ok(all)
}
