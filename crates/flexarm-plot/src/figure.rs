//! Multi-panel figures.

use plotters::prelude::DrawingBackend;

use crate::color::Color;
use crate::draw::{self, Canvas, Panel, Rect, HA, VA};
use crate::error::PlotError;
use crate::line::LinePlot;
use crate::output::Render;

/// Font size of a figure's overall title (logical px).
const FIGURE_TITLE_FONT: f64 = 24.0;
/// Font size of panel titles inside a figure (logical px).
const PANEL_TITLE_FONT: f64 = 18.0;

/// Several [`LinePlot`] panels in a grid (row-major, `columns` wide) under
/// one overall title.
///
/// The panels' own `size` fields are ignored; the figure's `size` is
/// divided evenly. Plot areas in a column share the same left edge so that
/// stacked panels (e.g. Bode magnitude over phase) line up.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Figure {
    /// Overall title (empty: none).
    pub title: String,
    /// Panels, filled row by row.
    pub panels: Vec<LinePlot>,
    /// Number of columns (at least 1).
    pub columns: usize,
    /// Relative heights of the rows (empty or wrong length: equal rows).
    pub row_weights: Vec<f64>,
    /// Image size in pixels (width, height).
    pub size: (u32, u32),
}

impl Figure {
    /// An empty single-column figure, 1200 × 900 px.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            panels: Vec::new(),
            columns: 1,
            row_weights: Vec::new(),
            size: (crate::DEFAULT_WIDTH, 900),
        }
    }

    /// Add a panel.
    pub fn with_panel(mut self, p: LinePlot) -> Self {
        self.panels.push(p);
        self
    }

    /// Set the number of columns.
    pub fn with_columns(mut self, columns: usize) -> Self {
        self.columns = columns;
        self
    }

    /// Set relative row heights, e.g. `[1.0, 1.0]`.
    pub fn with_row_weights(mut self, w: Vec<f64>) -> Self {
        self.row_weights = w;
        self
    }

    /// Set the image size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    crate::output::render_methods!();
}

impl Render for Figure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn render<DB: DrawingBackend>(&self, cv: &Canvas<'_, DB>) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::EmptyData {
                what: format!("figure \"{}\": panel list", self.title),
            });
        }
        let mut panels = Vec::with_capacity(self.panels.len());
        for lp in &self.panels {
            let mut p = lp.to_panel()?;
            p.title_size = PANEL_TITLE_FONT;
            panels.push(p);
        }
        render_grid(cv, &self.title, &panels, self.columns, &self.row_weights)
    }
}

/// Draw `panels` in a grid below an optional title.
pub(crate) fn render_grid<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    title: &str,
    panels: &[Panel],
    columns: usize,
    row_weights: &[f64],
) -> Result<(), PlotError> {
    let s = cv.s;
    let full = cv.full_rect();
    let mut top = full.y0;
    if !title.is_empty() {
        top += FIGURE_TITLE_FONT * 1.6 * s;
        let (title, size) = cv.fit_text(title, FIGURE_TITLE_FONT, true, full.w() - 16.0 * s)?;
        cv.text(
            &title,
            (full.x0 + full.x1) / 2.0,
            top - FIGURE_TITLE_FONT * 0.45 * s,
            size,
            true,
            Color::rgb(20, 20, 20),
            HA::Center,
            VA::Baseline,
            false,
        )?;
    }
    let cols = columns.max(1).min(panels.len());
    let rows = panels.len().div_ceil(cols);
    let weights: Vec<f64> = if row_weights.len() == rows && row_weights.iter().all(|w| *w > 0.0) {
        row_weights.to_vec()
    } else {
        vec![1.0; rows]
    };
    let wsum: f64 = weights.iter().sum();
    let cw = full.w() / cols as f64;
    let total_h = full.y1 - top;
    let mut row_y = Vec::with_capacity(rows + 1);
    let mut acc = top;
    row_y.push(acc);
    for w in &weights {
        acc += total_h * w / wsum;
        row_y.push(acc);
    }
    let cell = |i: usize| {
        let (r, c) = (i / cols, i % cols);
        Rect::new(
            full.x0 + c as f64 * cw,
            row_y[r],
            full.x0 + (c + 1) as f64 * cw,
            row_y[r + 1],
        )
    };
    // Align the plot areas of each column.
    let mut left = vec![0.0f64; cols];
    for (i, p) in panels.iter().enumerate() {
        left[i % cols] = left[i % cols].max(draw::measure_left(cv, cell(i), p)?);
    }
    // And their right edges: a panel whose legend sits outside is narrower, so the others in
    // its column reserve the same width (the Bode diagram's panels share one frequency axis).
    let mut outside = vec![0.0f64; panels.len()];
    let mut reserve = vec![0.0f64; cols];
    if rows > 1 {
        for (i, p) in panels.iter().enumerate() {
            outside[i] = draw::outside_legend_width(cv, cell(i), p, Some(left[i % cols]))?;
            reserve[i % cols] = reserve[i % cols].max(outside[i]);
        }
    }
    for (i, p) in panels.iter().enumerate() {
        let extra = reserve[i % cols] - outside[i];
        if extra > 0.0 {
            let mut q = p.clone();
            q.right_reserve += extra / s;
            draw::draw_panel(cv, cell(i), &q, Some(left[i % cols]))?;
        } else {
            draw::draw_panel(cv, cell(i), p, Some(left[i % cols]))?;
        }
    }
    Ok(())
}
