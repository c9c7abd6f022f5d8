//! Heat maps of a scalar over a two-parameter grid.

use plotters::prelude::DrawingBackend;
use plotters::style::RGBAColor;

use crate::axis::{self, Scale};
use crate::color::{Color, ColorMap};
use crate::draw::{
    self, Canvas, PCell, PMarker, Panel, Rect, HA, LABEL_FONT, NOTE_FONT, TICK_FONT, VA,
};
use crate::error::PlotError;
use crate::output::Render;
use crate::style::{LegendPosition, Marker};

const BAR_GAP: f64 = 22.0;
const BAR_W: f64 = 22.0;

/// A heat map `z[iy][ix]` over cell centres `x[ix]`, `y[iy]`, with a colour
/// bar.
///
/// Cell edges lie halfway between neighbouring centres (geometrically
/// halfway on a log axis). `x` and `y` must be finite and strictly
/// increasing (and positive on a log axis). NaN (or, with a log colour
/// scale, non-positive) cells are drawn in a distinct "no data" colour that
/// is explained next to the colour bar by `nan_label`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Cell centres along x.
    pub x: Vec<f64>,
    /// Cell centres along y.
    pub y: Vec<f64>,
    /// Values, row-major: `z[iy][ix]`.
    pub z: Vec<Vec<f64>>,
    /// x-axis scale.
    pub x_scale: Scale,
    /// y-axis scale.
    pub y_scale: Scale,
    /// Colour scale of z.
    pub z_scale: Scale,
    /// Explicit colour range; values outside are clamped to the end colours.
    pub z_range: Option<(f64, f64)>,
    /// Colour map.
    pub colormap: ColorMap,
    /// Colour-bar label (with units).
    pub colorbar_label: String,
    /// Meaning of NaN cells, e.g. `"unstable"`.
    pub nan_label: String,
    /// Labelled markers on top of the map (e.g. the nominal design).
    pub markers: Vec<Marker>,
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl Heatmap {
    /// A heat map with linear axes and the viridis colour map.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<Vec<f64>>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            y,
            z,
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            z_scale: Scale::Linear,
            z_range: None,
            colormap: ColorMap::Viridis,
            colorbar_label: String::new(),
            nan_label: "no data".to_string(),
            markers: Vec::new(),
            size: (crate::DEFAULT_WIDTH, crate::DEFAULT_HEIGHT),
        }
    }

    /// Set the axis scales.
    pub fn with_scales(mut self, x: Scale, y: Scale) -> Self {
        self.x_scale = x;
        self.y_scale = y;
        self
    }

    /// Set the colour-bar label.
    pub fn with_colorbar_label(mut self, l: impl Into<String>) -> Self {
        self.colorbar_label = l.into();
        self
    }

    /// Set the meaning of NaN cells.
    pub fn with_nan_label(mut self, l: impl Into<String>) -> Self {
        self.nan_label = l.into();
        self
    }

    /// Set the colour map.
    pub fn with_colormap(mut self, c: ColorMap) -> Self {
        self.colormap = c;
        self
    }

    /// Set an explicit colour range.
    pub fn with_z_range(mut self, lo: f64, hi: f64) -> Self {
        self.z_range = Some((lo, hi));
        self
    }

    /// Add a labelled marker.
    pub fn with_marker(mut self, m: Marker) -> Self {
        self.markers.push(m);
        self
    }

    /// Set the image size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    crate::output::render_methods!();

    fn what(&self) -> String {
        format!("heat map \"{}\"", self.title)
    }

    fn validate(&self) -> Result<(), PlotError> {
        let what = self.what();
        if self.x.is_empty() || self.y.is_empty() {
            return Err(PlotError::EmptyData {
                what: format!("{what}: x or y"),
            });
        }
        if self.z.len() != self.y.len() {
            return Err(PlotError::LengthMismatch {
                what: format!("{what}: rows of z vs y"),
                expected: self.y.len(),
                found: self.z.len(),
            });
        }
        for (iy, row) in self.z.iter().enumerate() {
            if row.len() != self.x.len() {
                return Err(PlotError::LengthMismatch {
                    what: format!("{what}: z[{iy}] vs x"),
                    expected: self.x.len(),
                    found: row.len(),
                });
            }
        }
        for (name, v, sc) in [("x", &self.x, self.x_scale), ("y", &self.y, self.y_scale)] {
            if v.iter().any(|a| sc.fwd(*a).is_none()) {
                return Err(PlotError::InvalidData {
                    what: format!("{what}: {name}"),
                    reason: if sc == Scale::Log {
                        "values must be finite and positive on a logarithmic axis".into()
                    } else {
                        "values must be finite".into()
                    },
                });
            }
            if v.windows(2).any(|w| w[1] <= w[0]) {
                return Err(PlotError::InvalidData {
                    what: format!("{what}: {name}"),
                    reason: "values must be strictly increasing".into(),
                });
            }
        }
        Ok(())
    }

    /// Colour range in z-axis space.
    fn z_limits(&self) -> Result<(f64, f64), PlotError> {
        if let Some(r) = self.z_range {
            return axis::explicit_range(
                self.z_scale,
                r,
                &format!("{}: colour scale", self.what()),
            );
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in self.z.iter().flatten() {
            if let Some(t) = self.z_scale.fwd(*v) {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        if lo > hi {
            return Ok((0.0, 1.0));
        }
        Ok(axis::pad_range(self.z_scale, lo, hi, 0.0))
    }
}

/// Cell edges in axis space from centres in axis space.
fn edges(t: &[f64], scale: Scale) -> Vec<f64> {
    let n = t.len();
    if n == 1 {
        let d = if scale == Scale::Log {
            0.5
        } else {
            0.5 * t[0].abs().max(1.0)
        };
        return vec![t[0] - d, t[0] + d];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(t[0] - 0.5 * (t[1] - t[0]));
    for w in t.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(t[n - 1] + 0.5 * (t[n - 1] - t[n - 2]));
    e
}

impl Render for Heatmap {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn render<DB: DrawingBackend>(&self, cv: &Canvas<'_, DB>) -> Result<(), PlotError> {
        self.validate()?;
        let s = cv.s;
        let (zlo, zhi) = self.z_limits()?;
        let has_nan = self
            .z
            .iter()
            .flatten()
            .any(|v| self.z_scale.fwd(*v).is_none());
        let tx: Vec<f64> = self
            .x
            .iter()
            .map(|v| self.x_scale.fwd(*v).unwrap_or(0.0))
            .collect();
        let ty: Vec<f64> = self
            .y
            .iter()
            .map(|v| self.y_scale.fwd(*v).unwrap_or(0.0))
            .collect();
        let ex: Vec<f64> = edges(&tx, self.x_scale)
            .into_iter()
            .map(|t| self.x_scale.inv(t))
            .collect();
        let ey: Vec<f64> = edges(&ty, self.y_scale)
            .into_iter()
            .map(|t| self.y_scale.inv(t))
            .collect();

        let mut p = Panel::new(&self.what());
        p.title = self.title.clone();
        p.x_label = self.x_label.clone();
        p.y_label = self.y_label.clone();
        p.x.scale = self.x_scale;
        p.y.scale = self.y_scale;
        p.x.range = Some((ex[0], ex[ex.len() - 1]));
        p.y.range = Some((ey[0], ey[ey.len() - 1]));
        p.grid = false;
        p.legend = LegendPosition::Hidden;
        let nan_col = self.colormap.nan_color();
        for (iy, row) in self.z.iter().enumerate() {
            for (ix, v) in row.iter().enumerate() {
                let color = match self.z_scale.fwd(*v) {
                    Some(t) => self.colormap.at((t - zlo) / (zhi - zlo)),
                    None => nan_col,
                };
                p.cells.push(PCell {
                    x0: ex[ix],
                    x1: ex[ix + 1],
                    y0: ey[iy],
                    y1: ey[iy + 1],
                    color,
                });
            }
        }
        for m in &self.markers {
            p.markers.push(PMarker::from(m));
        }

        // Reserve room for the colour bar, its ticks, label and NaN note.
        let z_ticks_probe =
            axis::ticks(self.z_scale, zlo, zhi, 400.0 * s, 3.4 * TICK_FONT * s, None);
        let mut tick_w: f64 = 0.0;
        for t in &z_ticks_probe {
            if let Some(l) = &t.label {
                tick_w = tick_w.max(cv.text_width(l, TICK_FONT, false)?);
            }
        }
        let label_w = if self.colorbar_label.is_empty() {
            0.0
        } else {
            (LABEL_FONT + 12.0) * s
        };
        // One more digit than the probe's labels, in case the drawn ticks are denser.
        let tick_w = tick_w + cv.text_width("0", TICK_FONT, false)?;
        let bar_block = (BAR_GAP + BAR_W + 10.0) * s + tick_w + label_w;
        let note_w = if has_nan {
            (BAR_GAP + 20.0) * s + cv.text_width(&self.nan_label, NOTE_FONT, false)?
        } else {
            0.0
        };
        p.right_reserve = bar_block.max(note_w) / s;

        let g = draw::draw_panel(cv, cv.full_rect(), &p, None)?;
        let plot = g.plot;

        // Colour bar.
        let x0 = plot.x1 + BAR_GAP * s;
        let x1 = x0 + BAR_W * s;
        let note_h = if has_nan { 34.0 * s } else { 0.0 };
        let (b_top, b_bot) = (plot.y0, plot.y1 - note_h);
        let steps = ((b_bot - b_top) / s).max(2.0) as usize;
        for k in 0..steps {
            let f0 = k as f64 / steps as f64;
            let f1 = (k + 1) as f64 / steps as f64;
            let col = self.colormap.at((f0 + f1) / 2.0);
            cv.fill_rect(
                Rect::new(
                    x0,
                    b_bot - f1 * (b_bot - b_top),
                    x1,
                    b_bot - f0 * (b_bot - b_top) + 0.5,
                ),
                col.rgba(1.0),
            )?;
        }
        let frame = RGBAColor(60, 60, 60, 1.0);
        cv.stroke_rect(Rect::new(x0, b_top, x1, b_bot), frame, 1.0)?;
        let ticks = axis::ticks(
            self.z_scale,
            zlo,
            zhi,
            b_bot - b_top,
            3.4 * TICK_FONT * s,
            None,
        );
        let dark = Color::rgb(30, 30, 30);
        for t in &ticks {
            let y = b_bot - (t.t - zlo) / (zhi - zlo) * (b_bot - b_top);
            let len = if t.major { 5.0 * s } else { 3.0 * s };
            cv.path(&[(x1, y), (x1 + len, y)], frame, 1.0)?;
            if let Some(l) = &t.label {
                cv.text(
                    l,
                    x1 + 8.0 * s,
                    y,
                    TICK_FONT,
                    false,
                    dark,
                    HA::Left,
                    VA::Center,
                    false,
                )?;
            }
        }
        if !self.colorbar_label.is_empty() {
            // The drawn ticks may be denser than the probe (longer labels): measure them.
            let mut drawn_w = tick_w;
            for t in &ticks {
                if let Some(l) = &t.label {
                    drawn_w = drawn_w.max(cv.text_width(l, TICK_FONT, false)?);
                }
            }
            let lx = x1 + 8.0 * s + drawn_w + 10.0 * s;
            cv.text(
                &self.colorbar_label,
                lx,
                (b_top + b_bot) / 2.0,
                LABEL_FONT,
                false,
                dark,
                HA::Center,
                VA::Top,
                true,
            )?;
        }
        if has_nan {
            let sy = plot.y1 - 16.0 * s;
            cv.fill_rect(
                Rect::new(x0, sy - 8.0 * s, x0 + 16.0 * s, sy + 8.0 * s),
                nan_col.rgba(1.0),
            )?;
            cv.stroke_rect(
                Rect::new(x0, sy - 8.0 * s, x0 + 16.0 * s, sy + 8.0 * s),
                frame,
                1.0,
            )?;
            cv.text(
                &self.nan_label,
                x0 + 22.0 * s,
                sy,
                NOTE_FONT,
                false,
                dark,
                HA::Left,
                VA::Center,
                false,
            )?;
        }
        Ok(())
    }
}
