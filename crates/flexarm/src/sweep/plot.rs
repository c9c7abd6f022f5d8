//! The data of a sweep's plot, accumulated one row at a time (memory flat in the sweep size).

use super::parse::*;
use super::row::SweepRow;
use super::spec::*;

/// A sweep's plot as data, accumulated row by row: one point per (x value, value of the second
/// key — `y` or `series` — or none), combined by the plot's [`Reduce`] when further keys vary.
/// Memory is one cell per plotted point, whatever the number of combinations.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotData {
    /// What is plotted.
    pub spec: PlotSpec,
    /// The x key's values, in the sweep file's order.
    pub x_values: Vec<f64>,
    /// Whether the x values were a log-spaced range (plot them on a log axis).
    pub x_log_scale: bool,
    /// The second key and its values (`y` or `series`), if any.
    pub second: Option<Axis>,
    /// Grid keys with several values that no plot axis shows (combined by `spec.reduce`).
    pub reduced_keys: Vec<String>,
    pub(super) x_axis: usize,
    pub(super) second_axis: Option<usize>,
    pub(super) cells: Vec<Cell>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Cell {
    pub(super) count: u32,
    pub(super) acc: f64,
    pub(super) missing: bool,
}

impl PlotData {
    /// An empty plot for `spec`'s `[plot]`, or `None` when the sweep has none.
    pub fn new(spec: &SweepSpec) -> Option<Self> {
        let p = spec.plot.clone()?;
        let pos = |k: &str| spec.axes.iter().position(|a| a.key == k);
        let x_axis = pos(&p.x)?;
        let second_axis = p.y.as_deref().or(p.series.as_deref()).and_then(pos);
        let x_values = spec.axes[x_axis]
            .values
            .iter()
            .map(|v| v.as_number().unwrap_or(f64::NAN))
            .collect::<Vec<_>>();
        let n2 = second_axis.map_or(1, |a| spec.axes[a].values.len());
        let plotted = [Some(&p.x), p.y.as_ref(), p.series.as_ref()];
        let reduced_keys = unplotted(spec.combine, &spec.axes, &plotted)
            .into_iter()
            .map(str::to_string)
            .collect();
        Some(Self {
            cells: vec![Cell::default(); x_values.len() * n2],
            x_values,
            x_log_scale: spec.axes[x_axis].log_scale,
            second: second_axis.map(|a| spec.axes[a].clone()),
            reduced_keys,
            spec: p,
            x_axis,
            second_axis,
        })
    }

    /// Adds one combination's result; `spec` is the sweep it came from.
    pub fn add(&mut self, spec: &SweepSpec, row: &SweepRow) {
        let idx = spec.indices(row.index);
        let (ix, i2) = (idx[self.x_axis], self.second_axis.map_or(0, |a| idx[a]));
        let reduce = self.spec.reduce.unwrap_or(Reduce::Max);
        let cell = &mut self.cells[i2 * self.x_values.len() + ix];
        match row.value(&self.spec.metric).filter(|v| !v.is_nan()) {
            None => cell.missing = true,
            Some(v) => {
                cell.acc = match (cell.count, reduce) {
                    (0, _) => v,
                    (_, Reduce::Max) => cell.acc.max(v),
                    (_, Reduce::Min) => cell.acc.min(v),
                    (_, Reduce::Mean) => cell.acc + v,
                };
                cell.count += 1;
            }
        }
    }

    /// The plotted value at x index `ix` and second-key index `i2` (0 without a second key);
    /// NaN when a combination there has no value, or none has been added.
    pub fn value(&self, ix: usize, i2: usize) -> f64 {
        let Some(c) = self.cells.get(i2 * self.x_values.len() + ix) else {
            return f64::NAN;
        };
        if c.missing || c.count == 0 {
            return f64::NAN;
        }
        match self.spec.reduce {
            Some(Reduce::Mean) => c.acc / f64::from(c.count),
            _ => c.acc,
        }
    }

    /// A title for the plot: the metric against the plotted keys, and how other keys combine.
    pub fn title(&self) -> String {
        let mut t = format!("{} against {}", self.spec.metric, self.spec.x);
        if let Some(y) = &self.spec.y {
            t.push_str(&format!(" and {y}"));
        }
        if !self.reduced_keys.is_empty() {
            let r = self.spec.reduce.unwrap_or(Reduce::Max).name();
            t.push_str(&format!(" ({r} over {})", self.reduced_keys.join(", ")));
        }
        t
    }
}
