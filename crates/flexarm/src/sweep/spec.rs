//! The sweep file's contract: what is varied, how the values combine, what is plotted.

use std::ops::Range;

/// How the varied keys' values are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Every combination (the product of the lists), the last key varying fastest.
    Grid,
    /// The i-th value of every key together; all lists must have the same length.
    Zip,
}

/// Whether a sweep's design model follows the varied plant or stays nominal (`design_model`
/// in a sweep file). The correction, a shaper's design point and the board's controller are
/// designed from the design model, so this decides what a sweep over plant keys measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DesignModelRule {
    /// The base scenario's design model, pinned: every combination is designed for the
    /// nominal plant, whatever plant it simulates (a robustness study). Varied
    /// `design_model.*` keys still set it. The default: a sweep over the plant never silently
    /// redesigns the correction for the true plant.
    #[default]
    Nominal,
    /// What a scenario file means: the design-model keys the base does not set take each
    /// combination's plant values (the correction is redesigned for every plant).
    FollowsPlant,
}

impl DesignModelRule {
    /// The names accepted in a sweep file.
    pub const NAMES: &'static [&'static str] = &["nominal", "follows_plant"];

    /// The name as written in a sweep file.
    pub fn name(self) -> &'static str {
        match self {
            DesignModelRule::Nominal => "nominal",
            DesignModelRule::FollowsPlant => "follows_plant",
        }
    }

    /// One line for a sweep's output: what the design model did.
    pub fn describe(self) -> &'static str {
        match self {
            DesignModelRule::Nominal => {
                "nominal: every combination is designed for the base scenario's design model \
                 (set `design_model = \"follows_plant\"` in the sweep file to redesign for each plant)"
            }
            DesignModelRule::FollowsPlant => {
                "follows_plant: the design-model keys the base does not set take each \
                 combination's plant values (the correction is redesigned for every plant)"
            }
        }
    }

    pub(super) fn parse(s: &str) -> Option<Self> {
        match s {
            "nominal" => Some(DesignModelRule::Nominal),
            "follows_plant" => Some(DesignModelRule::FollowsPlant),
            _ => None,
        }
    }
}

impl From<f64> for SweepValue {
    fn from(x: f64) -> Self {
        SweepValue::Number(x)
    }
}

impl From<&str> for SweepValue {
    fn from(s: &str) -> Self {
        SweepValue::Text(s.to_string())
    }
}

impl From<String> for SweepValue {
    fn from(s: String) -> Self {
        SweepValue::Text(s)
    }
}

/// One value a key takes.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepValue {
    /// A number (in the scenario key's own unit).
    Number(f64),
    /// A string (e.g. a correction or profile name).
    Text(String),
}

impl SweepValue {
    /// As a CSV/JSON cell.
    pub fn to_cell(&self) -> String {
        match self {
            SweepValue::Number(x) => crate::error::Number(*x).to_string(),
            SweepValue::Text(s) => s.clone(),
        }
    }

    /// The number, if numeric.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            SweepValue::Number(x) => Some(*x),
            SweepValue::Text(_) => None,
        }
    }

    pub(super) fn to_toml(&self) -> toml::Value {
        match self {
            // Integral values stay floats: the scenario schema reads numbers either way.
            SweepValue::Number(x) => toml::Value::Float(*x),
            SweepValue::Text(s) => toml::Value::String(s.clone()),
        }
    }
}

/// One varied key with its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The dotted scenario key, as written in the sweep file (e.g. `arm.mass_kg`).
    pub key: String,
    /// Its values, in order.
    pub values: Vec<SweepValue>,
    /// Whether the values were given as a log-spaced range (plots use a log axis for them).
    pub log_scale: bool,
    /// Where each value is in the sweep file (a range's values all point at the range).
    pub(super) spans: Vec<Range<usize>>,
}

/// What to plot (`[plot]`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec {
    /// The metric (a `metrics.json` key, or `stable`/`critical_gain_per_s`).
    pub metric: String,
    /// The varied key on the x axis.
    pub x: String,
    /// A second varied key: a heatmap over (x, y).
    pub y: Option<String>,
    /// A varied key whose values become separate lines.
    pub series: Option<String>,
    /// How one plotted point combines the combinations that fall on it, when other keys vary
    /// too (a grid with an unplotted key of several values needs it).
    pub reduce: Option<Reduce>,
}

/// How a plotted point combines several combinations (`[plot] reduce`). Whichever it is, a
/// point has no value when any of its combinations has none (unstable, not settled): the plot
/// never hides a failure behind the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduce {
    /// The largest value (the worst case of a vibration or a lag).
    Max,
    /// The smallest value.
    Min,
    /// The arithmetic mean.
    Mean,
}

impl Reduce {
    /// The names accepted in a sweep file.
    pub const NAMES: &'static [&'static str] = &["max", "min", "mean"];

    /// The name as written in a sweep file.
    pub fn name(self) -> &'static str {
        match self {
            Reduce::Max => "max",
            Reduce::Min => "min",
            Reduce::Mean => "mean",
        }
    }

    pub(super) fn parse(s: &str) -> Option<Self> {
        match s {
            "max" => Some(Reduce::Max),
            "min" => Some(Reduce::Min),
            "mean" => Some(Reduce::Mean),
            _ => None,
        }
    }
}

/// A parsed, validated sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// The base scenario's path as written (relative to the sweep file).
    pub base: String,
    /// Grid or zip.
    pub combine: Combine,
    /// Whether the design model follows the varied plant (`design_model`; default nominal).
    pub design_model: DesignModelRule,
    /// The varied keys, in file order.
    pub axes: Vec<Axis>,
    /// The optional plot.
    pub plot: Option<PlotSpec>,
    pub(super) source: String,
    pub(super) file: String,
    pub(super) base_span: Range<usize>,
}

/// The column names that follow the varied keys in `sweep.csv`, in order.
pub use crate::limits::MAX_COMBINATIONS;

pub(super) const TOP_KEYS: &[&str] = &["base", "combine", "design_model", "vary", "plot"];
pub(super) const RANGE_KEYS: &[&str] = &["from", "to", "steps", "scale"];
