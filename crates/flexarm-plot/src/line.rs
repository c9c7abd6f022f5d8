//! Line plots: [`Series`], shaded [`Band`]s and [`LinePlot`] (reference lines and markers, shared
//! with the other plot types, are [`RefLine`] and [`Marker`]).

use crate::axis::Scale;
use crate::color::{palette, Color};
use crate::draw::{self, LegendEntry, LegendKind, PBand, PLine, PMarker, PRef, Panel};
use crate::error::PlotError;
use crate::output::Render;
use crate::style::{LegendPosition, LineStyle, Marker, MarkerShape, RefLine};

/// One curve: `y` versus `x` with a legend label.
///
/// Non-finite samples are skipped and leave a gap in the curve. An empty
/// `label` keeps the series out of the legend.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Series {
    /// Legend label (empty: not listed in the legend).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, same length as `x`.
    pub y: Vec<f64>,
    /// Stroke pattern.
    pub style: LineStyle,
    /// Explicit colour; `None` takes the next colour of [`PALETTE`](crate::PALETTE).
    pub color: Option<Color>,
    /// Line width in pixels (at the default 1200 px wide image).
    pub width: f64,
    /// Also draw a dot at every sample (useful for sparse sweeps).
    pub show_points: bool,
}

impl Series {
    /// A solid series with palette colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
            color: None,
            width: 2.0,
            show_points: false,
        }
    }

    /// Set the stroke pattern.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// Shorthand for `with_style(LineStyle::Dashed)`.
    pub fn dashed(self) -> Self {
        self.with_style(LineStyle::Dashed)
    }

    /// Shorthand for `with_style(LineStyle::Dotted)`.
    pub fn dotted(self) -> Self {
        self.with_style(LineStyle::Dotted)
    }

    /// Set an explicit colour.
    pub fn with_color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }

    /// Set the line width in pixels.
    pub fn with_width(mut self, width: f64) -> Self {
        self.width = width;
        self
    }

    /// Draw a dot at every sample.
    pub fn with_points(mut self) -> Self {
        self.show_points = true;
        self
    }

    pub(crate) fn validate(&self, what: &str) -> Result<(), PlotError> {
        let what = format!("{what} \"{}\"", self.label);
        if self.x.is_empty() || self.y.is_empty() {
            return Err(PlotError::EmptyData { what });
        }
        if self.x.len() != self.y.len() {
            return Err(PlotError::LengthMismatch {
                what: format!("{what}: x vs y"),
                expected: self.x.len(),
                found: self.y.len(),
            });
        }
        Ok(())
    }
}

/// A shaded horizontal band between two y values, e.g. a ±0.5° settling
/// tolerance around a target.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Band {
    /// Lower edge (data units).
    pub lo: f64,
    /// Upper edge (data units).
    pub hi: f64,
    /// Label drawn at the band's upper edge (empty: none).
    pub label: String,
    /// Colour (default grey); drawn translucent.
    pub color: Option<Color>,
}

impl Band {
    /// A grey band between `lo` and `hi`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            label: String::new(),
            color: None,
        }
    }

    /// A band `center ± half_width`.
    pub fn around(center: f64, half_width: f64) -> Self {
        Self::new(center - half_width, center + half_width)
    }

    /// Set the label.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Set the colour.
    pub fn with_color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }
}

/// A single-panel line plot.
///
/// Build with [`LinePlot::new`] and the `with_*` methods, or set the public
/// fields directly. Units belong in the axis labels, e.g. `"time [s]"`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LinePlot {
    /// Title above the plot (empty: none).
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// x-axis scale.
    pub x_scale: Scale,
    /// y-axis scale.
    pub y_scale: Scale,
    /// Explicit x limits (data units); `None`: fit the data with a small margin.
    pub x_range: Option<(f64, f64)>,
    /// Explicit y limits (data units); `None`: fit the data with a small margin.
    pub y_range: Option<(f64, f64)>,
    /// Fixed x tick spacing (linear axes only); `None`: automatic.
    pub x_tick_step: Option<f64>,
    /// Fixed y tick spacing (linear axes only); `None`: automatic.
    pub y_tick_step: Option<f64>,
    /// Curves.
    pub series: Vec<Series>,
    /// Horizontal reference lines (at y values).
    pub h_lines: Vec<RefLine>,
    /// Vertical reference lines (at x values).
    pub v_lines: Vec<RefLine>,
    /// Shaded horizontal bands.
    pub bands: Vec<Band>,
    /// Labelled point markers.
    pub markers: Vec<Marker>,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Legend rows after the labelled series: a symbol (shape, colour) and what it marks, so
    /// the markers of a plot are explained in its legend rather than in a key drawn over data.
    pub legend_symbols: Vec<(MarkerShape, Color, String)>,
    /// Draw grid lines.
    pub grid: bool,
    /// Image size in pixels (width, height).
    pub size: (u32, u32),
}

impl LinePlot {
    /// An empty linear–linear plot of the default size.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            x_tick_step: None,
            y_tick_step: None,
            series: Vec::new(),
            h_lines: Vec::new(),
            v_lines: Vec::new(),
            bands: Vec::new(),
            markers: Vec::new(),
            legend: LegendPosition::Auto,
            legend_symbols: Vec::new(),
            grid: true,
            size: (crate::DEFAULT_WIDTH, crate::DEFAULT_HEIGHT),
        }
    }

    /// Add a series.
    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Set both axis scales.
    pub fn with_scales(mut self, x: Scale, y: Scale) -> Self {
        self.x_scale = x;
        self.y_scale = y;
        self
    }

    /// Set explicit x limits.
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Set explicit y limits.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Add a horizontal reference line.
    pub fn with_h_line(mut self, l: RefLine) -> Self {
        self.h_lines.push(l);
        self
    }

    /// Add a vertical reference line.
    pub fn with_v_line(mut self, l: RefLine) -> Self {
        self.v_lines.push(l);
        self
    }

    /// Add a shaded band.
    pub fn with_band(mut self, b: Band) -> Self {
        self.bands.push(b);
        self
    }

    /// Add a labelled marker.
    pub fn with_marker(mut self, m: Marker) -> Self {
        self.markers.push(m);
        self
    }

    /// Add a legend row for a marker symbol (`shape` in `color`) saying what it marks.
    pub fn with_legend_symbol(
        mut self,
        shape: MarkerShape,
        color: Color,
        text: impl Into<String>,
    ) -> Self {
        self.legend_symbols.push((shape, color, text.into()));
        self
    }

    /// Set the legend placement.
    pub fn with_legend(mut self, p: LegendPosition) -> Self {
        self.legend = p;
        self
    }

    /// Set the image size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    crate::output::render_methods!();

    /// Convert to the internal panel description (validates the data).
    pub(crate) fn to_panel(&self) -> Result<Panel, PlotError> {
        let what = if self.title.is_empty() {
            "line plot".to_string()
        } else {
            format!("plot \"{}\"", self.title)
        };
        if self.series.is_empty() {
            return Err(PlotError::EmptyData {
                what: format!("{what}: series list"),
            });
        }
        let mut p = Panel::new(&what);
        p.title = self.title.clone();
        p.x_label = self.x_label.clone();
        p.y_label = self.y_label.clone();
        p.x.scale = self.x_scale;
        p.y.scale = self.y_scale;
        p.x.range = self.x_range;
        p.y.range = self.y_range;
        p.x.step = self.x_tick_step;
        p.y.step = self.y_tick_step;
        p.legend = self.legend;
        for (shape, color, text) in &self.legend_symbols {
            p.legend_extra.push(LegendEntry {
                label: text.clone(),
                color: *color,
                kind: LegendKind::Marker(*shape),
            });
        }
        p.grid = self.grid;
        for (i, s) in self.series.iter().enumerate() {
            s.validate("series")?;
            p.lines.push(PLine {
                pts: s.x.iter().copied().zip(s.y.iter().copied()).collect(),
                color: s.color.unwrap_or_else(|| palette(i)),
                width: s.width,
                style: s.style,
                points: s.show_points,
                label: s.label.clone(),
                arrows: 0,
                arrows_reverse: false,
                in_range: true,
            });
        }
        for l in &self.h_lines {
            p.h_refs.push(PRef::from(l));
        }
        for l in &self.v_lines {
            p.v_refs.push(PRef::from(l));
        }
        for b in &self.bands {
            p.bands.push(PBand {
                lo: b.lo.min(b.hi),
                hi: b.hi.max(b.lo),
                label: b.label.clone(),
                color: b.color.unwrap_or(Color::GREY),
            });
        }
        for m in &self.markers {
            p.markers.push(PMarker::from(m));
        }
        Ok(p)
    }
}

impl Render for LinePlot {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn render<DB: plotters::prelude::DrawingBackend>(
        &self,
        cv: &draw::Canvas<'_, DB>,
    ) -> Result<(), PlotError> {
        let panel = self.to_panel()?;
        let r = cv.full_rect();
        draw::draw_panel(cv, r, &panel, None).map(|_| ())
    }
}
