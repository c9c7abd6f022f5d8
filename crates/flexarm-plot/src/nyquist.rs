//! Nyquist diagrams.

use plotters::prelude::DrawingBackend;

use crate::axis::Scale;
use crate::color::{palette, Color};
use crate::draw::{self, Canvas, LegendEntry, LegendKind, PLine, PMarker, PRef, Panel};
use crate::error::PlotError;
use crate::output::Render;
use crate::style::{LegendPosition, LineStyle, MarkerShape};

/// One curve `L(jω)` for increasing ω ≥ 0, as real and imaginary parts.
///
/// Samples must be ordered by increasing frequency: the direction arrows
/// follow the sample order.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NyquistCurve {
    /// Legend label (empty: not listed).
    pub label: String,
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts, same length as `re`.
    pub im: Vec<f64>,
    /// Stroke pattern for the ω ≥ 0 branch (the mirror is always dashed).
    pub style: LineStyle,
    /// Explicit colour (`None`: palette).
    pub color: Option<Color>,
    /// Line width in pixels.
    pub width: f64,
}

impl NyquistCurve {
    /// A solid curve.
    pub fn new(label: impl Into<String>, re: Vec<f64>, im: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            re,
            im,
            style: LineStyle::Solid,
            color: None,
            width: 2.0,
        }
    }

    /// Set an explicit colour.
    pub fn with_color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }

    /// Set the stroke pattern.
    pub fn with_style(mut self, s: LineStyle) -> Self {
        self.style = s;
        self
    }
}

/// A Nyquist diagram in the complex plane.
///
/// Lightly damped resonances make `L(jω)` very large; set `x_range` /
/// `y_range` (or use [`NyquistPlot::zoomed`] / [`NyquistPlot::zoom_critical`])
/// to look at the neighbourhood of `−1`. Curves are clipped to the limits.
/// With `equal_aspect` (default) one unit is the same length on both axes;
/// the shorter range is widened to achieve that, so the requested window is
/// always fully visible.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NyquistPlot {
    /// Title.
    pub title: String,
    /// Curves.
    pub curves: Vec<NyquistCurve>,
    /// Draw the mirror image `conj(L)` for ω < 0, dashed.
    pub show_mirror: bool,
    /// Draw the unit circle.
    pub unit_circle: bool,
    /// Mark the critical point `−1`.
    pub critical_point: bool,
    /// Direction arrows per visible curve (0: none).
    pub arrows: usize,
    /// Explicit real-axis limits.
    pub x_range: Option<(f64, f64)>,
    /// Explicit imaginary-axis limits.
    pub y_range: Option<(f64, f64)>,
    /// Same scale on both axes.
    pub equal_aspect: bool,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl NyquistPlot {
    /// An empty Nyquist plot of the default size.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            curves: Vec::new(),
            show_mirror: true,
            unit_circle: true,
            critical_point: true,
            arrows: 3,
            x_range: None,
            y_range: None,
            equal_aspect: true,
            x_label: "Re L(jω)".to_string(),
            y_label: "Im L(jω)".to_string(),
            legend: LegendPosition::Auto,
            size: (crate::DEFAULT_WIDTH, crate::DEFAULT_HEIGHT),
        }
    }

    /// Add a curve.
    pub fn with_curve(mut self, c: NyquistCurve) -> Self {
        self.curves.push(c);
        self
    }

    /// Enable or disable the ω < 0 mirror image.
    pub fn with_mirror(mut self, on: bool) -> Self {
        self.show_mirror = on;
        self
    }

    /// Set explicit limits for both axes.
    pub fn with_limits(mut self, re: (f64, f64), im: (f64, f64)) -> Self {
        self.x_range = Some(re);
        self.y_range = Some(im);
        self
    }

    /// Set the image size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// A copy showing the square window `center ± half_width` (widened to
    /// the image aspect ratio when `equal_aspect` is set), with
    /// " (zoom)" appended to the title.
    pub fn zoomed(&self, center: (f64, f64), half_width: f64) -> NyquistPlot {
        let mut z = self.clone();
        let h = half_width.abs();
        z.x_range = Some((center.0 - h, center.0 + h));
        z.y_range = Some((center.1 - h, center.1 + h));
        if !z.title.is_empty() {
            z.title.push_str(" (zoom)");
        }
        z
    }

    /// A copy zoomed on the critical point: `−1 ± radius` on both axes.
    pub fn zoom_critical(&self, radius: f64) -> NyquistPlot {
        self.zoomed((-1.0, 0.0), radius)
    }

    crate::output::render_methods!();

    fn to_panel(&self) -> Result<Panel, PlotError> {
        let what = format!("Nyquist plot \"{}\"", self.title);
        if self.curves.is_empty() {
            return Err(PlotError::EmptyData {
                what: format!("{what}: curve list"),
            });
        }
        let mut p = Panel::new(&what);
        p.title = self.title.clone();
        p.x_label = self.x_label.clone();
        p.y_label = self.y_label.clone();
        p.x.scale = Scale::Linear;
        p.y.scale = Scale::Linear;
        p.x.range = self.x_range;
        p.y.range = self.y_range;
        p.x.margin = 0.05;
        p.y.margin = 0.05;
        p.equal_aspect = self.equal_aspect;
        p.legend = self.legend;
        let axis_col = Color::rgb(150, 150, 150);
        for v in [&mut p.h_refs, &mut p.v_refs] {
            v.push(PRef {
                value: 0.0,
                label: String::new(),
                style: LineStyle::Solid,
                color: axis_col,
                width: 1.0,
            });
        }
        if self.unit_circle {
            let n = 240;
            let pts = (0..=n)
                .map(|k| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    (a.cos(), a.sin())
                })
                .collect();
            p.lines.push(PLine {
                pts,
                color: Color::rgb(120, 120, 120),
                width: 1.3,
                style: LineStyle::Dotted,
                points: false,
                label: String::new(),
                arrows: 0,
                arrows_reverse: false,
                in_range: true,
            });
        }
        for (i, c) in self.curves.iter().enumerate() {
            let cw = format!("Nyquist curve \"{}\"", c.label);
            if c.re.is_empty() || c.im.is_empty() {
                return Err(PlotError::EmptyData { what: cw });
            }
            if c.re.len() != c.im.len() {
                return Err(PlotError::LengthMismatch {
                    what: format!("{cw}: re vs im"),
                    expected: c.re.len(),
                    found: c.im.len(),
                });
            }
            let color = c.color.unwrap_or_else(|| palette(i));
            let pts: Vec<(f64, f64)> = c.re.iter().copied().zip(c.im.iter().copied()).collect();
            if self.show_mirror {
                p.lines.push(PLine {
                    pts: pts.iter().map(|&(x, y)| (x, -y)).collect(),
                    color,
                    width: (c.width * 0.8).max(1.0),
                    style: LineStyle::Dashed,
                    points: false,
                    label: String::new(),
                    arrows: self.arrows.min(2),
                    arrows_reverse: true,
                    in_range: true,
                });
            }
            p.lines.push(PLine {
                pts,
                color,
                width: c.width,
                style: c.style,
                points: false,
                label: c.label.clone(),
                arrows: self.arrows,
                arrows_reverse: false,
                in_range: true,
            });
        }
        if self.show_mirror {
            p.legend_extra.push(LegendEntry {
                label: "mirror (ω < 0)".to_string(),
                color: Color::rgb(90, 90, 90),
                kind: LegendKind::Line(LineStyle::Dashed, 1.6),
            });
        }
        if self.unit_circle {
            p.legend_extra.push(LegendEntry {
                label: "unit circle".to_string(),
                color: Color::rgb(120, 120, 120),
                kind: LegendKind::Line(LineStyle::Dotted, 1.3),
            });
        }
        if self.critical_point {
            p.markers.push(PMarker {
                x: -1.0,
                y: 0.0,
                label: "−1".to_string(),
                shape: MarkerShape::Plus,
                color: Color::RED,
            });
            p.legend_extra.push(LegendEntry {
                label: "critical point −1".to_string(),
                color: Color::RED,
                kind: LegendKind::Marker(MarkerShape::Plus),
            });
        }
        Ok(p)
    }
}

impl Render for NyquistPlot {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn render<DB: DrawingBackend>(&self, cv: &Canvas<'_, DB>) -> Result<(), PlotError> {
        let p = self.to_panel()?;
        draw::draw_panel(cv, cv.full_rect(), &p, None).map(|_| ())
    }
}
