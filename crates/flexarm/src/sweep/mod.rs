//! Parameter sweeps: one base scenario, some of its keys varied over lists or ranges, combined as
//! a full grid or zipped.
//!
//! ```toml
//! base = "fig06-spline-simple.toml"     # a scenario file, relative to the sweep file
//! combine = "grid"                      # "grid" | "zip"
//! [vary]
//! "arm.mass_kg" = { from = 0.3, to = 1.2, steps = 10 }   # linear; scale = "log" for log spacing
//! "feedforward.correction" = ["none", "simple", "full"] # a list (numbers or strings)
//! [plot]                                # optional: what `flexarm sweep` draws
//! metric = "residual_vibration_deg"
//! x = "arm.mass_kg"
//! series = "feedforward.correction"     # one line per value (line plot) …
//! # y = "servo.gain_per_s"              # … or a second parameter (heatmap)
//! # reduce = "max"                      # when a grid key of several values is not plotted
//! ```
//!
//! A combination's scenario is the base file's TOML table with the varied keys set, parsed and
//! validated by [`Scenario::from_toml_str`] — so any scenario key can be varied, and every value
//! gets the scenario's own validation. An invalid combination is reported at the varied key's
//! value in the sweep file. The library reads no files: the caller hands it both texts.
//!
//! Combinations are numbered from 0 in grid (last key fastest) or zip order; a [`Shard`] `K/N`
//! is combinations `K, K+N, …`, and [`Sweep::run`] evaluates one on all cores. Every row of
//! `sweep.csv` carries its index in the [`COMBINATION_COLUMN`], so shards' rows put together
//! are the whole sweep's.

mod expand;
mod parse;
mod plot;
mod row;
mod shard;
mod spec;
#[cfg(test)]
mod tests;
mod typed;
#[cfg(test)]
mod typed_tests;

pub use expand::Sweep;
pub use plot::PlotData;
pub use row::{evaluate, ResultColumn, SweepRow, COMBINATION_COLUMN, RESULT_COLUMNS};
pub use shard::Shard;
pub use spec::*;
pub use typed::{SweepBase, SweepBuilder};
