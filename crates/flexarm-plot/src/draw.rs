//! The internal drawing layer: a pixel-space canvas over a plotters drawing
//! area, and the panel renderer shared by every plot type.
//!
//! Plotters is used only for primitives (paths, polygons, rectangles,
//! circles, text). Axis transforms, tick placement, clipping, dash patterns,
//! label placement and legend placement are done here so that linear and
//! logarithmic axes behave identically on the SVG and bitmap backends.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor};

use crate::axis::{self, Scale, Tick};
use crate::color::Color;
use crate::line::{LegendPosition, LineStyle, Marker, MarkerShape, RefLine};
use crate::PlotError;

/// Map any plotters drawing-area error into [`PlotError::Backend`].
pub(crate) fn be<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Backend(e.to_string())
}

// Font sizes in px at scale 1 (a 1200 px wide image).
pub(crate) const TICK_FONT: f64 = 16.0;
pub(crate) const LABEL_FONT: f64 = 19.0;
pub(crate) const TITLE_FONT: f64 = 22.0;
pub(crate) const LEGEND_FONT: f64 = 16.0;
pub(crate) const NOTE_FONT: f64 = 15.0;

const TEXT_DARK: Color = Color::rgb(30, 30, 30);
const FRAME: Color = Color::rgb(60, 60, 60);
const GRID_MAJOR: Color = Color::rgb(215, 215, 215);
const GRID_MINOR: Color = Color::rgb(236, 236, 236);

/// Horizontal text alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HA {
    Left,
    Center,
    Right,
}

/// Vertical text alignment (by the capital letters, not the font box).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VA {
    /// Top of capitals at y.
    Top,
    /// Middle of capitals at y.
    Center,
    /// Baseline at y.
    Baseline,
}

/// A pixel rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self { x0, y0, x1, y1 }
    }
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    fn inside(&self, outer: &Rect) -> bool {
        self.x0 >= outer.x0 && self.x1 <= outer.x1 && self.y0 >= outer.y0 && self.y1 <= outer.y1
    }
}

/// A pixel-space canvas. All sizes passed in are "logical" pixels (as in
/// a 1200 px wide image) and multiplied by `s`.
pub(crate) struct Canvas<'a, DB: DrawingBackend> {
    area: &'a DrawingArea<DB, Shift>,
    /// Scale from logical to device pixels.
    pub s: f64,
    bitmap: bool,
}

fn ip(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

impl<'a, DB: DrawingBackend> Canvas<'a, DB> {
    pub fn new(area: &'a DrawingArea<DB, Shift>, s: f64, bitmap: bool) -> Self {
        Self { area, s, bitmap }
    }

    pub fn full_rect(&self) -> Rect {
        let (w, h) = self.area.dim_in_pixel();
        Rect::new(0.0, 0.0, w as f64, h as f64)
    }

    fn font(&self, size: f64, bold: bool) -> FontDesc<'static> {
        FontDesc::new(
            FontFamily::SansSerif,
            size * self.s,
            if bold {
                FontStyle::Bold
            } else {
                FontStyle::Normal
            },
        )
    }

    /// Width of `text` in device pixels.
    pub fn text_width(&self, text: &str, size: f64, bold: bool) -> Result<f64, PlotError> {
        if text.is_empty() {
            return Ok(0.0);
        }
        let style = TextStyle::from(self.font(size, bold));
        let (w, _) = self.area.estimate_text_size(text, &style).map_err(be)?;
        Ok(w as f64)
    }

    /// `text` and a font size (logical px, at most `size`) at which it fits in `max_w` device
    /// pixels: shrunk down to 60 % of `size`, then shortened with an ellipsis.
    pub fn fit_text(
        &self,
        text: &str,
        size: f64,
        bold: bool,
        max_w: f64,
    ) -> Result<(String, f64), PlotError> {
        let w = self.text_width(text, size, bold)?;
        if w <= max_w || max_w <= 0.0 {
            return Ok((text.to_string(), size));
        }
        let small = (size * max_w / w).max(0.6 * size);
        if self.text_width(text, small, bold)? <= max_w {
            return Ok((text.to_string(), small));
        }
        let chars: Vec<char> = text.chars().collect();
        for keep in (1..chars.len()).rev() {
            let t: String = chars[..keep]
                .iter()
                .collect::<String>()
                .trim_end()
                .to_string()
                + "…";
            if self.text_width(&t, small, bold)? <= max_w {
                return Ok((t, small));
            }
        }
        Ok(("…".to_string(), small))
    }

    /// Height of capitals in device pixels.
    pub fn cap_height(&self, size: f64) -> f64 {
        0.59 * size * self.s
    }

    /// Draw text; `rotated` draws it reading upwards (for y-axis labels),
    /// in which case `x` is the perpendicular position (with `va`, the
    /// capitals' top facing left) and `y` the position along the text.
    #[allow(clippy::too_many_arguments)]
    pub fn text(
        &self,
        text: &str,
        x: f64,
        y: f64,
        size: f64,
        bold: bool,
        color: Color,
        ha: HA,
        va: VA,
        rotated: bool,
    ) -> Result<(), PlotError> {
        if text.is_empty() {
            return Ok(());
        }
        let sz = size * self.s;
        // Offset from the wanted reference line to the baseline.
        let to_base = match va {
            VA::Top => 0.588 * sz,
            VA::Center => 0.294 * sz,
            VA::Baseline => 0.0,
        };
        // Plotters' "top" anchor sits 0.613 size above the SVG baseline; the
        // ab_glyph bitmap renderer puts the baseline 0.5 size below it.
        let mut off = to_base - 0.613 * sz;
        if self.bitmap {
            off += 0.113 * sz;
        }
        let hpos = match ha {
            HA::Left => HPos::Left,
            HA::Center => HPos::Center,
            HA::Right => HPos::Right,
        };
        let rgba = color.rgba(1.0);
        let mut style = TextStyle::from(self.font(size, bold))
            .color(&rgba)
            .pos(Pos::new(hpos, VPos::Top));
        let pos = if rotated {
            style = style.transform(FontTransform::Rotate270);
            (x + off, y)
        } else {
            (x, y + off)
        };
        self.area.draw_text(text, &style, ip(pos)).map_err(be)
    }

    /// Draw text on a translucent white box; returns the box.
    #[allow(clippy::too_many_arguments)]
    pub fn boxed_text(
        &self,
        text: &str,
        x: f64,
        y_top: f64,
        size: f64,
        color: Color,
        ha: HA,
    ) -> Result<Rect, PlotError> {
        let r = self.text_box(text, x, y_top, size, ha)?;
        self.fill_rect(r, RGBAColor(255, 255, 255, 0.85))?;
        let pad = 3.0 * self.s;
        self.text(
            text,
            match ha {
                HA::Left => r.x0 + pad,
                HA::Center => (r.x0 + r.x1) / 2.0,
                HA::Right => r.x1 - pad,
            },
            r.y0 + pad,
            size,
            false,
            color,
            ha,
            VA::Top,
            false,
        )?;
        Ok(r)
    }

    /// The box `boxed_text` would occupy.
    pub fn text_box(
        &self,
        text: &str,
        x: f64,
        y_top: f64,
        size: f64,
        ha: HA,
    ) -> Result<Rect, PlotError> {
        let w = self.text_width(text, size, false)?;
        let pad = 3.0 * self.s;
        let h = self.cap_height(size) + 0.25 * size * self.s + 2.0 * pad;
        let x0 = match ha {
            HA::Left => x - pad,
            HA::Center => x - w / 2.0 - pad,
            HA::Right => x - w - pad,
        };
        Ok(Rect::new(x0, y_top, x0 + w + 2.0 * pad, y_top + h))
    }

    pub fn fill_rect(&self, r: Rect, color: RGBAColor) -> Result<(), PlotError> {
        let style = ShapeStyle {
            color,
            filled: true,
            stroke_width: 0,
        };
        self.area
            .draw(&Rectangle::new([ip((r.x0, r.y0)), ip((r.x1, r.y1))], style))
            .map_err(be)
    }

    pub fn stroke_rect(&self, r: Rect, color: RGBAColor, width: f64) -> Result<(), PlotError> {
        let pts = vec![
            (r.x0, r.y0),
            (r.x1, r.y0),
            (r.x1, r.y1),
            (r.x0, r.y1),
            (r.x0, r.y0),
        ];
        self.path(&pts, color, width)
    }

    /// Stroke a polyline (device pixels), `width` in logical pixels.
    pub fn path(&self, pts: &[(f64, f64)], color: RGBAColor, width: f64) -> Result<(), PlotError> {
        if pts.len() < 2 {
            return Ok(());
        }
        let style = ShapeStyle {
            color,
            filled: false,
            stroke_width: ((width * self.s).round() as u32).max(1),
        };
        // The backend joins thick segments with miters, which shoot far past a vertex where the
        // line turns back sharply (a command that jumps down and then climbs on). Break the
        // path at such vertices (interior angle under 60°) so each piece ends flat there.
        let mut start = 0;
        for i in 1..pts.len() - 1 {
            if sharp_turn(pts[i - 1], pts[i], pts[i + 1]) {
                let v: Vec<(i32, i32)> = pts[start..=i].iter().map(|p| ip(*p)).collect();
                self.area.draw(&PathElement::new(v, style)).map_err(be)?;
                start = i;
            }
        }
        let v: Vec<(i32, i32)> = pts[start..].iter().map(|p| ip(*p)).collect();
        self.area.draw(&PathElement::new(v, style)).map_err(be)
    }

    /// Stroke a polyline with a dash pattern.
    pub fn styled_path(
        &self,
        pts: &[(f64, f64)],
        color: RGBAColor,
        width: f64,
        style: LineStyle,
    ) -> Result<(), PlotError> {
        let wf = (width / 2.0).max(0.75) * self.s;
        let pattern = match style {
            LineStyle::Solid => return self.path(pts, color, width),
            LineStyle::Dashed => [9.0 * wf, 5.0 * wf],
            LineStyle::Dotted => [1.6 * wf, 3.6 * wf],
        };
        for dash in dash_polyline(pts, &pattern) {
            self.path(&dash, color, width)?;
        }
        Ok(())
    }

    pub fn polygon(&self, pts: &[(f64, f64)], color: RGBAColor) -> Result<(), PlotError> {
        let v: Vec<(i32, i32)> = pts.iter().map(|p| ip(*p)).collect();
        self.area
            .draw(&Polygon::new(v, ShapeStyle::from(color).filled()))
            .map_err(be)
    }

    pub fn circle(
        &self,
        c: (f64, f64),
        r: f64,
        color: RGBAColor,
        filled: bool,
    ) -> Result<(), PlotError> {
        let style = ShapeStyle {
            color,
            filled,
            stroke_width: (1.5 * self.s).round() as u32,
        };
        self.area
            .draw(&Circle::new(ip(c), (r * self.s).round() as i32, style))
            .map_err(be)
    }

    /// Draw a marker symbol of logical radius `r` centred on `c`.
    pub fn marker(
        &self,
        c: (f64, f64),
        shape: MarkerShape,
        r: f64,
        color: Color,
    ) -> Result<(), PlotError> {
        let rr = r * self.s;
        let col = color.rgba(1.0);
        match shape {
            MarkerShape::Circle => {
                self.circle(c, r, col, true)?;
                self.circle(c, r, RGBAColor(255, 255, 255, 1.0), false)
            }
            MarkerShape::Square => self.polygon(
                &[
                    (c.0 - rr, c.1 - rr),
                    (c.0 + rr, c.1 - rr),
                    (c.0 + rr, c.1 + rr),
                    (c.0 - rr, c.1 + rr),
                ],
                col,
            ),
            MarkerShape::Diamond => {
                let d = rr * 1.3;
                self.polygon(
                    &[
                        (c.0, c.1 - d),
                        (c.0 + d, c.1),
                        (c.0, c.1 + d),
                        (c.0 - d, c.1),
                    ],
                    col,
                )
            }
            MarkerShape::Cross => {
                let d = rr * 1.1;
                self.path(&[(c.0 - d, c.1 - d), (c.0 + d, c.1 + d)], col, 2.5)?;
                self.path(&[(c.0 - d, c.1 + d), (c.0 + d, c.1 - d)], col, 2.5)
            }
            MarkerShape::Plus => {
                let d = rr * 1.5;
                self.path(&[(c.0 - d, c.1), (c.0 + d, c.1)], col, 2.5)?;
                self.path(&[(c.0, c.1 - d), (c.0, c.1 + d)], col, 2.5)
            }
        }
    }
}

/// Split a polyline into "on" pieces of a dash pattern `[on, off]`.
pub(crate) fn dash_polyline(pts: &[(f64, f64)], pattern: &[f64; 2]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut on = true;
    let mut left = pattern[0];
    let mut cur: Vec<(f64, f64)> = vec![pts[0]];
    for w in pts.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut seg = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while seg > 0.0 {
            if seg <= left {
                left -= seg;
                if on {
                    cur.push(b);
                }
                seg = 0.0;
            } else {
                let f = left / seg;
                let m = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
                if on {
                    cur.push(m);
                    out.push(std::mem::take(&mut cur));
                } else {
                    cur = vec![m];
                }
                seg -= left;
                a = m;
                on = !on;
                left = if on { pattern[0] } else { pattern[1] };
            }
        }
    }
    if on && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

// ---------------------------------------------------------------------------
// Panel model
// ---------------------------------------------------------------------------

/// Axis configuration of a panel.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxisSpec {
    pub scale: Scale,
    pub range: Option<(f64, f64)>,
    pub step: Option<f64>,
    /// Auto-range margin as a fraction of the span.
    pub margin: f64,
}

/// A curve in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PLine {
    pub pts: Vec<(f64, f64)>,
    pub color: Color,
    pub width: f64,
    pub style: LineStyle,
    pub points: bool,
    pub label: String,
    /// Number of direction arrows to draw along the visible curve.
    pub arrows: usize,
    /// Arrows point against the sample order.
    pub arrows_reverse: bool,
    /// Whether the curve takes part in the automatic axis range.
    pub in_range: bool,
}

/// A reference line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PRef {
    pub value: f64,
    pub label: String,
    pub style: LineStyle,
    pub color: Color,
    pub width: f64,
}

impl From<&RefLine> for PRef {
    fn from(l: &RefLine) -> Self {
        Self {
            value: l.value,
            label: l.label.clone(),
            style: l.style,
            color: l.color.unwrap_or(Color::GREY),
            width: 1.5,
        }
    }
}

/// A horizontal band.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PBand {
    pub lo: f64,
    pub hi: f64,
    pub label: String,
    pub color: Color,
}

/// A point marker.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PMarker {
    pub x: f64,
    pub y: f64,
    pub label: String,
    pub shape: MarkerShape,
    pub color: Color,
}

impl From<&Marker> for PMarker {
    fn from(m: &Marker) -> Self {
        Self {
            x: m.x,
            y: m.y,
            label: m.label.clone(),
            shape: m.shape,
            color: m.color.unwrap_or(Color::BLACK),
        }
    }
}

/// A filled heat-map cell in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PCell {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub color: Color,
}

/// What a legend row shows as its sample.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LegendKind {
    Line(LineStyle, f64),
    Marker(MarkerShape),
}

/// One legend row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub color: Color,
    pub kind: LegendKind,
}

/// Everything one panel shows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Panel {
    pub what: String,
    pub title: String,
    pub title_size: f64,
    pub title_bold: bool,
    pub x_label: String,
    pub y_label: String,
    pub x: AxisSpec,
    pub y: AxisSpec,
    pub lines: Vec<PLine>,
    pub h_refs: Vec<PRef>,
    pub v_refs: Vec<PRef>,
    pub bands: Vec<PBand>,
    pub markers: Vec<PMarker>,
    pub cells: Vec<PCell>,
    pub legend: LegendPosition,
    /// Legend rows after the labelled lines.
    pub legend_extra: Vec<LegendEntry>,
    pub grid: bool,
    pub equal_aspect: bool,
    /// Extra logical pixels reserved right of the plot area (colour bar).
    pub right_reserve: f64,
    /// Draw v-ref labels (off for the lower panels of a Bode plot).
    pub v_ref_labels: bool,
}

impl Panel {
    pub fn new(what: &str) -> Self {
        let ax = AxisSpec {
            scale: Scale::Linear,
            range: None,
            step: None,
            margin: 0.04,
        };
        Self {
            what: what.to_string(),
            title: String::new(),
            title_size: TITLE_FONT,
            title_bold: true,
            x_label: String::new(),
            y_label: String::new(),
            x: AxisSpec {
                margin: 0.02,
                ..ax.clone()
            },
            y: ax,
            lines: Vec::new(),
            h_refs: Vec::new(),
            v_refs: Vec::new(),
            bands: Vec::new(),
            markers: Vec::new(),
            cells: Vec::new(),
            legend: LegendPosition::Auto,
            legend_extra: Vec::new(),
            grid: true,
            equal_aspect: false,
            right_reserve: 0.0,
            v_ref_labels: true,
        }
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut v: Vec<LegendEntry> = self
            .lines
            .iter()
            .filter(|l| !l.label.is_empty())
            .map(|l| LegendEntry {
                label: l.label.clone(),
                color: l.color,
                kind: LegendKind::Line(l.style, l.width),
            })
            .collect();
        v.extend(self.legend_extra.iter().cloned());
        v
    }
}

/// Linear map from axis space to device pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Map {
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
    pub p0: f64,
    pub p1: f64,
}

impl Map {
    pub fn px(&self, t: f64) -> f64 {
        self.p0 + (t - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)
    }
    /// Data value → pixel, `None` if not representable on this scale.
    pub fn data_px(&self, v: f64) -> Option<f64> {
        self.scale.fwd(v).map(|t| self.px(t))
    }
    fn contains_t(&self, t: f64) -> bool {
        let eps = 1e-9 * (self.hi - self.lo);
        t >= self.lo - eps && t <= self.hi + eps
    }
}

/// Result of laying out a panel.
#[derive(Debug, Clone)]
pub(crate) struct Geom {
    pub plot: Rect,
    pub x: Map,
    pub y: Map,
}

struct Layout {
    geom: Geom,
    x_ticks: Vec<Tick>,
    y_ticks: Vec<Tick>,
    left: f64,
    legend_outside: bool,
}

// ---------------------------------------------------------------------------
// Ranges
// ---------------------------------------------------------------------------

/// An axis range `(lo, hi)` in axis space.
type Range = (f64, f64);

fn data_ranges(p: &Panel) -> Result<(Range, Range), PlotError> {
    let xs = p.x.scale;
    let ys = p.y.scale;
    let x_explicit = match p.x.range {
        Some(r) => Some(axis::explicit_range(xs, r, &format!("{}: x axis", p.what))?),
        None => None,
    };
    let y_explicit = match p.y.range {
        Some(r) => Some(axis::explicit_range(ys, r, &format!("{}: y axis", p.what))?),
        None => None,
    };
    let mut bx = (f64::INFINITY, f64::NEG_INFINITY);
    let mut by = (f64::INFINITY, f64::NEG_INFINITY);
    let grow = |b: &mut (f64, f64), v: f64| {
        b.0 = b.0.min(v);
        b.1 = b.1.max(v);
    };
    let mut n = 0usize;
    let x_ok = |tx: f64| match x_explicit {
        Some((a, b)) => tx >= a && tx <= b,
        None => true,
    };
    let mut add_pt = |x: f64, y: f64, bx: &mut (f64, f64), by: &mut (f64, f64)| {
        if let (Some(tx), Some(ty)) = (xs.fwd(x), ys.fwd(y)) {
            n += 1;
            grow(bx, tx);
            if x_ok(tx) {
                grow(by, ty);
            }
        }
    };
    for l in p.lines.iter().filter(|l| l.in_range) {
        for &(x, y) in &l.pts {
            add_pt(x, y, &mut bx, &mut by);
        }
    }
    for m in &p.markers {
        add_pt(m.x, m.y, &mut bx, &mut by);
    }
    for c in &p.cells {
        add_pt(c.x0, c.y0, &mut bx, &mut by);
        add_pt(c.x1, c.y1, &mut bx, &mut by);
    }
    if n == 0 {
        let log_note = if xs == Scale::Log || ys == Scale::Log {
            "; samples <= 0 are skipped on logarithmic axes".to_string()
        } else {
            String::new()
        };
        return Err(PlotError::NoDrawableData {
            what: p.what.clone(),
            log_note,
        });
    }
    for r in &p.h_refs {
        if let Some(t) = ys.fwd(r.value) {
            grow(&mut by, t);
        }
    }
    for b in &p.bands {
        for v in [b.lo, b.hi] {
            if let Some(t) = ys.fwd(v) {
                grow(&mut by, t);
            }
        }
    }
    if by.0 > by.1 {
        // All y data outside the explicit x window.
        by = (0.0, 1.0);
    }
    let xr = x_explicit.unwrap_or_else(|| axis::pad_range(xs, bx.0, bx.1, p.x.margin));
    let yr = y_explicit.unwrap_or_else(|| axis::pad_range(ys, by.0, by.1, p.y.margin));
    Ok((xr, yr))
}

// ---------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------

fn max_label_width<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    ticks: &[Tick],
) -> Result<f64, PlotError> {
    let mut w: f64 = 0.0;
    for t in ticks {
        if let Some(l) = &t.label {
            w = w.max(cv.text_width(l, TICK_FONT, false)?);
        }
    }
    Ok(w)
}

/// Legend box size (device px) for the given entries.
fn legend_size<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    entries: &[LegendEntry],
) -> Result<(f64, f64), PlotError> {
    let s = cv.s;
    let mut w: f64 = 0.0;
    for e in entries {
        w = w.max(cv.text_width(&e.label, LEGEND_FONT, false)?);
    }
    let row = LEGEND_FONT * 1.5 * s;
    Ok((
        w + (10.0 + 34.0 + 8.0 + 10.0) * s,
        entries.len() as f64 * row + 10.0 * s,
    ))
}

fn layout<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    rect: Rect,
    p: &Panel,
    legend_outside: bool,
    left_override: Option<f64>,
) -> Result<Layout, PlotError> {
    let s = cv.s;
    let ((mut xlo, mut xhi), (mut ylo, mut yhi)) = data_ranges(p)?;
    let pad = 12.0 * s;
    let tick_len = 5.0 * s;
    let top = rect.y0
        + pad
        + if p.title.is_empty() {
            4.0 * s
        } else {
            p.title_size * 1.3 * s + 4.0 * s
        };
    let bottom = rect.y1
        - pad * 0.6
        - tick_len
        - 5.0 * s
        - TICK_FONT * 1.05 * s
        - if p.x_label.is_empty() {
            0.0
        } else {
            (LABEL_FONT * 1.0 + 10.0) * s
        };
    let ph = (bottom - top).max(40.0 * s);

    // Right margin: reserve + legend + half the widest x tick label.
    let entries = p.legend_entries();
    let mut right = rect.x1 - pad * 1.5 - p.right_reserve * s;
    if legend_outside && !entries.is_empty() {
        right -= legend_size(cv, &entries)?.0 + 10.0 * s;
    }

    let y_ticks_for = |ylo: f64, yhi: f64, ph: f64| {
        axis::ticks(p.y.scale, ylo, yhi, ph, 3.4 * TICK_FONT * s, p.y.step)
    };
    let mut y_ticks = y_ticks_for(ylo, yhi, ph);
    let y_lab_w = max_label_width(cv, &y_ticks)?;
    let mut left = rect.x0
        + pad
        + if p.y_label.is_empty() {
            0.0
        } else {
            (LABEL_FONT * 1.0 + 10.0) * s
        }
        + y_lab_w
        + 6.0 * s
        + tick_len;
    if let Some(l) = left_override {
        left = left.max(rect.x0 + l);
    }
    let mut pw = (right - left).max(40.0 * s);

    // x ticks: widen spacing until labels don't collide.
    let mut spacing = 90.0 * s;
    let mut x_ticks = axis::ticks(p.x.scale, xlo, xhi, pw, spacing, p.x.step);
    for _ in 0..3 {
        let w = max_label_width(cv, &x_ticks)?;
        let need = w + 18.0 * s;
        if need <= spacing {
            break;
        }
        spacing = need;
        x_ticks = axis::ticks(p.x.scale, xlo, xhi, pw, spacing, p.x.step);
    }
    // Keep the last x label inside the image.
    if let Some(last) = x_ticks.iter().rev().find(|t| t.label.is_some()) {
        let w = cv.text_width(last.label.as_deref().unwrap_or(""), TICK_FONT, false)?;
        let xpx = left + (last.t - xlo) / (xhi - xlo) * pw;
        let over = xpx + w / 2.0 - (rect.x1 - 4.0 * s);
        if over > 0.0 {
            pw -= over;
        }
    }

    if p.equal_aspect && p.x.scale == Scale::Linear && p.y.scale == Scale::Linear {
        let ux = (xhi - xlo) / pw;
        let uy = (yhi - ylo) / ph;
        if ux > uy {
            let c = 0.5 * (ylo + yhi);
            let half = 0.5 * ux * ph;
            ylo = c - half;
            yhi = c + half;
        } else {
            let c = 0.5 * (xlo + xhi);
            let half = 0.5 * uy * pw;
            xlo = c - half;
            xhi = c + half;
        }
        y_ticks = y_ticks_for(ylo, yhi, ph);
        x_ticks = axis::ticks(p.x.scale, xlo, xhi, pw, spacing, p.x.step);
    }

    let plot = Rect::new(left, top, left + pw, top + ph);
    Ok(Layout {
        geom: Geom {
            plot,
            x: Map {
                scale: p.x.scale,
                lo: xlo,
                hi: xhi,
                p0: plot.x0,
                p1: plot.x1,
            },
            y: Map {
                scale: p.y.scale,
                lo: ylo,
                hi: yhi,
                p0: plot.y1,
                p1: plot.y0,
            },
        },
        x_ticks,
        y_ticks,
        left: left - rect.x0,
        legend_outside,
    })
}

/// Left margin (device px from `rect.x0`) this panel needs; used to align
/// the plot areas of a column of panels.
pub(crate) fn measure_left<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    rect: Rect,
    p: &Panel,
) -> Result<f64, PlotError> {
    Ok(layout(cv, rect, p, p.legend == LegendPosition::OutsideRight, None)?.left)
}

// ---------------------------------------------------------------------------
// Geometry helpers
// ---------------------------------------------------------------------------

/// Liang–Barsky clipping of segment a→b to a box.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    // Return the end points exactly when they are not clipped
    // (`a + 1.0 * (b - a)` need not equal `b` in floating point).
    let pa = if t0 <= 0.0 {
        a
    } else {
        (a.0 + t0 * dx, a.1 + t0 * dy)
    };
    let pb = if t1 >= 1.0 {
        b
    } else {
        (a.0 + t1 * dx, a.1 + t1 * dy)
    };
    Some((pa, pb))
}

/// Visible pieces of a curve in device pixels (clipped, gaps at invalid
/// samples, sub-pixel steps dropped).
fn visible_pieces(l: &PLine, g: &Geom, min_step: f64) -> Vec<Vec<(f64, f64)>> {
    let (xs, ys) = (g.x.scale, g.y.scale);
    let xb = (g.x.lo, g.x.hi);
    let yb = (g.y.lo, g.y.hi);
    let to_px = |t: (f64, f64)| (g.x.px(t.0), g.y.px(t.1));
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    for &(x, y) in &l.pts {
        let t = match (xs.fwd(x), ys.fwd(y)) {
            (Some(a), Some(b)) => (a, b),
            _ => {
                flush(&mut cur, &mut out);
                prev = None;
                continue;
            }
        };
        match prev {
            None => {
                if g.x.contains_t(t.0) && g.y.contains_t(t.1) {
                    // Isolated points still show up (as dots) if the next
                    // sample is invalid.
                    cur.push(to_px(t));
                }
            }
            Some(pv) => {
                if let Some((a, b)) = clip_segment(pv, t, xb, yb) {
                    let (pa, pb) = (to_px(a), to_px(b));
                    let joined = cur
                        .last()
                        .is_some_and(|q| (q.0 - pa.0).abs() < 1e-6 && (q.1 - pa.1).abs() < 1e-6);
                    if !joined {
                        flush(&mut cur, &mut out);
                        cur.push(pa);
                    }
                    // Drop sub-pixel steps (keeps SVG small): while the new
                    // point is within `min_step` of the last committed
                    // vertex, it replaces the tentative last vertex.
                    let n = cur.len();
                    let close = n >= 2 && {
                        let q = cur[n - 2];
                        ((q.0 - pb.0).powi(2) + (q.1 - pb.1).powi(2)).sqrt() < min_step
                    };
                    if close && b == t {
                        cur[n - 1] = pb;
                    } else {
                        cur.push(pb);
                    }
                    if b != t {
                        flush(&mut cur, &mut out);
                    }
                } else {
                    flush(&mut cur, &mut out);
                }
            }
        }
        prev = Some(t);
    }
    flush(&mut cur, &mut out);
    out
}

fn sample_pieces(pieces: &[Vec<(f64, f64)>], step: f64, out: &mut Vec<(f64, f64)>) {
    for p in pieces {
        if p.len() == 1 {
            out.push(p[0]);
        }
        for w in p.windows(2) {
            let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
            let n = (d / step).ceil().max(1.0) as usize;
            for i in 0..n {
                let f = i as f64 / n as f64;
                out.push((
                    w[0].0 + (w[1].0 - w[0].0) * f,
                    w[0].1 + (w[1].1 - w[0].1) * f,
                ));
            }
        }
        if let Some(l) = p.last() {
            out.push(*l);
        }
    }
}

fn arrows_on<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    pieces: &[Vec<(f64, f64)>],
    n: usize,
    reverse: bool,
    color: Color,
    width: f64,
) -> Result<(), PlotError> {
    type Seg = ((f64, f64), (f64, f64), f64);
    let segs: Vec<Seg> = pieces
        .iter()
        .flat_map(|p| p.windows(2).map(|w| (w[0], w[1])))
        .map(|(a, b)| (a, b, ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()))
        .filter(|s| s.2 > 0.0)
        .collect();
    let total: f64 = segs.iter().map(|s| s.2).sum();
    if total < 30.0 * cv.s || n == 0 {
        return Ok(());
    }
    let sz = 7.5 * cv.s * (width / 2.0).max(1.0);
    for k in 0..n {
        let target = total * (k as f64 + 0.5) / n as f64;
        let mut acc = 0.0;
        for &(a, b, len) in &segs {
            if acc + len >= target {
                let f = (target - acc) / len;
                let p = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
                // Direction from a longer chord for stability.
                let (mut dx, mut dy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
                if reverse {
                    dx = -dx;
                    dy = -dy;
                }
                let tip = (p.0 + dx * sz, p.1 + dy * sz);
                let back = (p.0 - dx * sz * 0.6, p.1 - dy * sz * 0.6);
                let (nx, ny) = (-dy * sz * 0.6, dx * sz * 0.6);
                cv.polygon(
                    &[tip, (back.0 + nx, back.1 + ny), (back.0 - nx, back.1 - ny)],
                    color.rgba(1.0),
                )?;
                break;
            }
            acc += len;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Panel renderer
// ---------------------------------------------------------------------------

/// Lay out and draw a panel inside `rect`. `left_override` forces at least
/// that left margin (device px from `rect.x0`).
pub(crate) fn draw_panel<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    rect: Rect,
    p: &Panel,
    left_override: Option<f64>,
) -> Result<Geom, PlotError> {
    let s = cv.s;
    let entries = p.legend_entries();
    let mut lay = layout(
        cv,
        rect,
        p,
        p.legend == LegendPosition::OutsideRight,
        left_override,
    )?;
    let mut pieces: Vec<Vec<Vec<(f64, f64)>>> = p
        .lines
        .iter()
        .map(|l| visible_pieces(l, &lay.geom, 0.5 * s))
        .collect();

    // Reference-line label boxes are obstacles for the legend.
    let mut legend_rect = None;
    if !entries.is_empty()
        && !matches!(
            p.legend,
            LegendPosition::Hidden | LegendPosition::OutsideRight
        )
    {
        let (r, score, n) = place_legend(cv, &lay.geom, p, &entries, &pieces)?;
        if p.legend == LegendPosition::Auto && score > (n as f64 * 0.004).max(4.0) {
            lay = layout(cv, rect, p, true, left_override)?;
            pieces = p
                .lines
                .iter()
                .map(|l| visible_pieces(l, &lay.geom, 0.5 * s))
                .collect();
        } else {
            legend_rect = Some(r);
        }
    }
    let g = &lay.geom;
    let plot = g.plot;

    // Heat-map cells.
    for c in &p.cells {
        if let (Some(x0), Some(x1), Some(y0), Some(y1)) = (
            g.x.data_px(c.x0),
            g.x.data_px(c.x1),
            g.y.data_px(c.y0),
            g.y.data_px(c.y1),
        ) {
            let r = Rect::new(
                x0.min(x1).max(plot.x0),
                y0.min(y1).max(plot.y0),
                x0.max(x1).min(plot.x1),
                y0.max(y1).min(plot.y1),
            );
            if r.w() > 0.0 && r.h() > 0.0 {
                cv.fill_rect(r, c.color.rgba(1.0))?;
            }
        }
    }

    // Bands.
    for b in &p.bands {
        if let (Some(a), Some(c)) = (g.y.data_px(b.lo), g.y.data_px(b.hi)) {
            let r = Rect::new(plot.x0, c.max(plot.y0), plot.x1, a.min(plot.y1));
            if r.h() > 0.0 {
                cv.fill_rect(r, b.color.rgba(0.16))?;
                for e in [a, c] {
                    if e >= plot.y0 && e <= plot.y1 {
                        cv.styled_path(
                            &[(plot.x0, e), (plot.x1, e)],
                            b.color.rgba(0.7),
                            1.0,
                            LineStyle::Dotted,
                        )?;
                    }
                }
            }
        }
    }

    // Grid.
    if p.grid {
        for (ticks, horizontal) in [(&lay.x_ticks, false), (&lay.y_ticks, true)] {
            for major in [false, true] {
                let (scale, span, len) = if horizontal {
                    (g.y.scale, g.y.hi - g.y.lo, plot.h())
                } else {
                    (g.x.scale, g.x.hi - g.x.lo, plot.w())
                };
                if !major && scale == Scale::Log && len / span < 70.0 * s {
                    continue;
                }
                for t in ticks.iter().filter(|t| t.major == major) {
                    let col = if major { GRID_MAJOR } else { GRID_MINOR };
                    if horizontal {
                        let y = g.y.px(t.t);
                        cv.path(&[(plot.x0, y), (plot.x1, y)], col.rgba(1.0), 1.0)?;
                    } else {
                        let x = g.x.px(t.t);
                        cv.path(&[(x, plot.y0), (x, plot.y1)], col.rgba(1.0), 1.0)?;
                    }
                }
            }
        }
    }

    // Reference lines.
    for r in &p.h_refs {
        if let Some(y) = g.y.data_px(r.value) {
            if y >= plot.y0 - 0.5 && y <= plot.y1 + 0.5 {
                cv.styled_path(
                    &[(plot.x0, y), (plot.x1, y)],
                    r.color.rgba(1.0),
                    r.width,
                    r.style,
                )?;
            }
        }
    }
    for r in &p.v_refs {
        if let Some(x) = g.x.data_px(r.value) {
            if x >= plot.x0 - 0.5 && x <= plot.x1 + 0.5 {
                cv.styled_path(
                    &[(x, plot.y0), (x, plot.y1)],
                    r.color.rgba(1.0),
                    r.width,
                    r.style,
                )?;
            }
        }
    }

    // Curves.
    for (l, pcs) in p.lines.iter().zip(&pieces) {
        let col = l.color.rgba(1.0);
        for pc in pcs {
            if pc.len() == 1 {
                cv.circle(pc[0], l.width.max(1.5), col, true)?;
            } else {
                cv.styled_path(pc, col, l.width, l.style)?;
            }
        }
        if l.points {
            let xb = (g.x.lo, g.x.hi);
            let yb = (g.y.lo, g.y.hi);
            for &(x, y) in &l.pts {
                if let (Some(tx), Some(ty)) = (g.x.scale.fwd(x), g.y.scale.fwd(y)) {
                    if tx >= xb.0 && tx <= xb.1 && ty >= yb.0 && ty <= yb.1 {
                        cv.circle((g.x.px(tx), g.y.px(ty)), l.width + 1.5, col, true)?;
                    }
                }
            }
        }
        if l.arrows > 0 {
            arrows_on(cv, pcs, l.arrows, l.arrows_reverse, l.color, l.width)?;
        }
    }

    // Markers.
    let mut marker_px = Vec::new();
    for m in &p.markers {
        if let (Some(x), Some(y)) = (g.x.data_px(m.x), g.y.data_px(m.y)) {
            if plot.contains((x, y)) {
                cv.marker((x, y), m.shape, 5.0, m.color)?;
                marker_px.push(Some((x, y)));
                continue;
            }
        }
        marker_px.push(None);
    }

    // Frame.
    cv.stroke_rect(plot, FRAME.rgba(1.0), 1.2)?;

    // Ticks and tick labels.
    let tick_len = 5.0 * s;
    for t in &lay.x_ticks {
        let x = g.x.px(t.t);
        let len = if t.major { tick_len } else { tick_len * 0.6 };
        cv.path(&[(x, plot.y1), (x, plot.y1 + len)], FRAME.rgba(1.0), 1.0)?;
        if let Some(l) = &t.label {
            cv.text(
                l,
                x,
                plot.y1 + tick_len + 5.0 * s,
                TICK_FONT,
                false,
                TEXT_DARK,
                HA::Center,
                VA::Top,
                false,
            )?;
        }
    }
    for t in &lay.y_ticks {
        let y = g.y.px(t.t);
        let len = if t.major { tick_len } else { tick_len * 0.6 };
        cv.path(&[(plot.x0 - len, y), (plot.x0, y)], FRAME.rgba(1.0), 1.0)?;
        if let Some(l) = &t.label {
            cv.text(
                l,
                plot.x0 - tick_len - 5.0 * s,
                y,
                TICK_FONT,
                false,
                TEXT_DARK,
                HA::Right,
                VA::Center,
                false,
            )?;
        }
    }

    // Axis labels and title.
    if !p.x_label.is_empty() {
        let y = plot.y1 + tick_len + 5.0 * s + TICK_FONT * 1.05 * s + 10.0 * s;
        cv.text(
            &p.x_label,
            (plot.x0 + plot.x1) / 2.0,
            y,
            LABEL_FONT,
            false,
            TEXT_DARK,
            HA::Center,
            VA::Top,
            false,
        )?;
    }
    if !p.y_label.is_empty() {
        let x = rect.x0 + 12.0 * s;
        cv.text(
            &p.y_label,
            x,
            (plot.y0 + plot.y1) / 2.0,
            LABEL_FONT,
            false,
            TEXT_DARK,
            HA::Center,
            VA::Top,
            true,
        )?;
    }
    if !p.title.is_empty() {
        let y = plot.y0 - 8.0 * s - p.title_size * 0.2 * s;
        let cx = (plot.x0 + plot.x1) / 2.0;
        let room = 2.0 * (cx - rect.x0).min(rect.x1 - cx) - 8.0 * s;
        let (title, size) = cv.fit_text(&p.title, p.title_size, p.title_bold, room)?;
        cv.text(
            &title,
            cx,
            y,
            size,
            p.title_bold,
            TEXT_DARK,
            HA::Center,
            VA::Baseline,
            false,
        )?;
    }

    // Annotation labels (after curves so they stay readable), each placed
    // at the candidate position that covers the fewest curve pixels.
    let mut samples = Vec::new();
    for pcs in &pieces {
        sample_pieces(pcs, 3.0 * s, &mut samples);
    }
    let mut taken: Vec<Rect> = legend_rect.into_iter().collect();
    let lab = |text: &str, ax: f64, ha: HA, y_top: f64| -> Result<Cand, PlotError> {
        Ok(Cand {
            rect: cv.text_box(text, ax, y_top, NOTE_FONT, ha)?,
            ax,
            ha,
        })
    };
    let label_h = cv.text_box("X", 0.0, 0.0, NOTE_FONT, HA::Left)?.h();
    let gap = 2.0 * s;
    let xs_h = [
        (plot.x1 - 6.0 * s, HA::Right),
        (plot.x0 + 6.0 * s, HA::Left),
        (plot.x0 + 0.75 * plot.w(), HA::Center),
        (plot.x0 + 0.5 * plot.w(), HA::Center),
        (plot.x0 + 0.25 * plot.w(), HA::Center),
    ];
    // Horizontal reference lines and bands: label above (or below) the line.
    let mut h_items: Vec<(String, f64, f64, Color, bool)> = Vec::new();
    for r in &p.h_refs {
        if let Some(y) = g.y.data_px(r.value) {
            h_items.push((r.label.clone(), y, y, r.color, false));
        }
    }
    for b in &p.bands {
        if let (Some(lo), Some(hi)) = (g.y.data_px(b.lo), g.y.data_px(b.hi)) {
            h_items.push((b.label.clone(), hi, lo, b.color, true));
        }
    }
    for (text, y_above, y_below, color, band) in h_items {
        if text.is_empty() || y_above > plot.y1 || y_below < plot.y0 {
            continue;
        }
        let mut cands = Vec::new();
        let order: Vec<(f64, HA)> = if band {
            // Bands prefer the left so they don't collide with line labels.
            let mut v = xs_h.to_vec();
            v.swap(0, 1);
            v
        } else {
            xs_h.to_vec()
        };
        for (ax, ha) in order {
            cands.push(lab(&text, ax, ha, y_above - gap - label_h)?);
            cands.push(lab(&text, ax, ha, y_below + gap)?);
        }
        if let Some(c) = pick(&cands, &samples, &taken, plot) {
            cv.boxed_text(&text, c.ax, c.rect.y0, NOTE_FONT, color.darker(), c.ha)?;
            taken.push(c.rect);
        }
    }
    if p.v_ref_labels {
        for r in &p.v_refs {
            if r.label.is_empty() {
                continue;
            }
            let Some(x) = g.x.data_px(r.value) else {
                continue;
            };
            if x < plot.x0 || x > plot.x1 {
                continue;
            }
            let mut cands = Vec::new();
            for k in 0..6 {
                let y_top = plot.y0 + 5.0 * s + k as f64 * (label_h + gap);
                cands.push(lab(&r.label, x + 5.0 * s, HA::Left, y_top)?);
                cands.push(lab(&r.label, x - 5.0 * s, HA::Right, y_top)?);
            }
            for k in 0..3 {
                let y_top = plot.y1 - 5.0 * s - (k + 1) as f64 * (label_h + gap);
                cands.push(lab(&r.label, x + 5.0 * s, HA::Left, y_top)?);
                cands.push(lab(&r.label, x - 5.0 * s, HA::Right, y_top)?);
            }
            if let Some(c) = pick(&cands, &samples, &taken, plot) {
                cv.boxed_text(&r.label, c.ax, c.rect.y0, NOTE_FONT, r.color.darker(), c.ha)?;
                taken.push(c.rect);
            }
        }
    }
    for (m, px) in p.markers.iter().zip(&marker_px) {
        let Some((x, y)) = *px else { continue };
        if m.label.is_empty() {
            continue;
        }
        let mut cands = Vec::new();
        for d in [9.0 * s, 22.0 * s] {
            cands.push(lab(&m.label, x + d, HA::Left, y - d * 0.5 - label_h)?);
            cands.push(lab(&m.label, x + d, HA::Left, y + d * 0.5)?);
            cands.push(lab(&m.label, x - d, HA::Right, y - d * 0.5 - label_h)?);
            cands.push(lab(&m.label, x - d, HA::Right, y + d * 0.5)?);
        }
        if let Some(c) = pick(&cands, &samples, &taken, plot) {
            let col = if m.color.luma() > 150.0 {
                TEXT_DARK
            } else {
                m.color.darker()
            };
            cv.boxed_text(&m.label, c.ax, c.rect.y0, NOTE_FONT, col, c.ha)?;
            taken.push(c.rect);
        }
    }

    // Legend.
    if !entries.is_empty() && p.legend != LegendPosition::Hidden {
        let r = match legend_rect {
            Some(r) => Some(r),
            None if lay.legend_outside => {
                let (w, h) = legend_size(cv, &entries)?;
                let x0 = plot.x1 + 12.0 * s;
                Some(Rect::new(x0, plot.y0, x0 + w, plot.y0 + h))
            }
            None => None,
        };
        if let Some(r) = r {
            draw_legend(cv, r, &entries)?;
        }
    }
    Ok(lay.geom.clone())
}

/// A candidate label position.
#[derive(Debug, Clone, Copy)]
struct Cand {
    rect: Rect,
    ax: f64,
    ha: HA,
}

/// The candidate covering the fewest curve samples and no other label;
/// earlier candidates win ties. `None` if none fits inside the plot.
fn pick(cands: &[Cand], samples: &[(f64, f64)], taken: &[Rect], plot: Rect) -> Option<Cand> {
    let mut best: Option<(Cand, f64)> = None;
    for (i, c) in cands.iter().enumerate() {
        if !c.rect.inside(&plot) {
            continue;
        }
        let r = Rect::new(
            c.rect.x0 - 2.0,
            c.rect.y0 - 2.0,
            c.rect.x1 + 2.0,
            c.rect.y1 + 2.0,
        );
        let hits = samples.iter().filter(|q| r.contains(**q)).count() as f64;
        let clash = taken.iter().filter(|t| t.intersects(&r)).count() as f64;
        let score = hits + 1000.0 * clash + 0.1 * i as f64;
        let better = match &best {
            None => true,
            Some((_, b)) => score < *b,
        };
        if better {
            best = Some((*c, score));
        }
    }
    best.map(|b| b.0)
}

/// Pick the legend rectangle; returns (rect, score, number of samples).
fn place_legend<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    g: &Geom,
    p: &Panel,
    entries: &[LegendEntry],
    pieces: &[Vec<Vec<(f64, f64)>>],
) -> Result<(Rect, f64, usize), PlotError> {
    let s = cv.s;
    let (w, h) = legend_size(cv, entries)?;
    let plot = g.plot;
    let m = 10.0 * s;
    let cx = (plot.x0 + plot.x1 - w) / 2.0;
    let cy = (plot.y0 + plot.y1 - h) / 2.0;
    let at = |x0: f64, y0: f64| Rect::new(x0, y0, x0 + w, y0 + h);
    let ur = at(plot.x1 - m - w, plot.y0 + m);
    let ul = at(plot.x0 + m, plot.y0 + m);
    let lr = at(plot.x1 - m - w, plot.y1 - m - h);
    let ll = at(plot.x0 + m, plot.y1 - m - h);
    let fixed = match p.legend {
        LegendPosition::UpperRight => Some(ur),
        LegendPosition::UpperLeft => Some(ul),
        LegendPosition::LowerRight => Some(lr),
        LegendPosition::LowerLeft => Some(ll),
        _ => None,
    };
    let mut samples = Vec::new();
    for pcs in pieces {
        sample_pieces(pcs, 3.0 * s, &mut samples);
    }
    for mk in &p.markers {
        if let (Some(x), Some(y)) = (g.x.data_px(mk.x), g.y.data_px(mk.y)) {
            for _ in 0..20 {
                samples.push((x, y));
            }
        }
    }
    let score = |r: &Rect| -> f64 {
        let grow = 4.0 * s;
        let rr = Rect::new(r.x0 - grow, r.y0 - grow, r.x1 + grow, r.y1 + grow);
        samples.iter().filter(|q| rr.contains(**q)).count() as f64
    };
    if let Some(r) = fixed {
        return Ok((r, 0.0, samples.len()));
    }
    let cands = [
        ur,
        ul,
        lr,
        ll,
        at(cx, plot.y0 + m),
        at(cx, plot.y1 - m - h),
        at(plot.x1 - m - w, cy),
        at(plot.x0 + m, cy),
    ];
    let mut best = (ur, f64::INFINITY);
    for (i, c) in cands.iter().enumerate() {
        // Slight preference for the corners, in the order listed.
        let sc = score(c) + i as f64 * 0.01;
        if sc < best.1 {
            best = (*c, sc);
        }
    }
    let fits = w < plot.w() * 0.7 && h < plot.h() * 0.8;
    let sc = if fits { best.1.floor() } else { f64::INFINITY };
    Ok((best.0, sc, samples.len()))
}

fn draw_legend<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    r: Rect,
    entries: &[LegendEntry],
) -> Result<(), PlotError> {
    let s = cv.s;
    cv.fill_rect(r, RGBAColor(255, 255, 255, 0.9))?;
    cv.stroke_rect(r, RGBAColor(170, 170, 170, 1.0), 1.0)?;
    let row = LEGEND_FONT * 1.5 * s;
    for (i, e) in entries.iter().enumerate() {
        let yc = r.y0 + 5.0 * s + row * (i as f64 + 0.5);
        let x0 = r.x0 + 10.0 * s;
        let x1 = x0 + 34.0 * s;
        match &e.kind {
            LegendKind::Line(style, width) => {
                cv.styled_path(&[(x0, yc), (x1, yc)], e.color.rgba(1.0), *width, *style)?
            }
            LegendKind::Marker(shape) => cv.marker(((x0 + x1) / 2.0, yc), *shape, 5.0, e.color)?,
        }
        cv.text(
            &e.label,
            x1 + 8.0 * s,
            yc,
            LEGEND_FONT,
            false,
            TEXT_DARK,
            HA::Left,
            VA::Center,
            false,
        )?;
    }
    Ok(())
}

impl Color {
    /// Perceived brightness, 0–255.
    pub(crate) fn luma(self) -> f64 {
        0.299 * self.r as f64 + 0.587 * self.g as f64 + 0.114 * self.b as f64
    }

    /// A darker shade for text drawn in a line's colour.
    pub(crate) fn darker(self) -> Color {
        let f = |c: u8| (c as f64 * 0.75) as u8;
        Color::rgb(f(self.r), f(self.g), f(self.b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping() {
        let r = clip_segment((-1.0, 0.5), (2.0, 0.5), (0.0, 1.0), (0.0, 1.0)).unwrap();
        assert_eq!(r, ((0.0, 0.5), (1.0, 0.5)));
        assert!(clip_segment((-1.0, 2.0), (-0.5, 3.0), (0.0, 1.0), (0.0, 1.0)).is_none());
    }

    #[test]
    fn decimation_keeps_shape() {
        // 100k samples on a circle of radius 300 px: dropping sub-pixel steps
        // must not straighten the curve.
        let n = 100_000;
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                (a.cos(), a.sin())
            })
            .collect();
        let line = PLine {
            pts,
            color: Color::BLACK,
            width: 1.0,
            style: LineStyle::Solid,
            points: false,
            label: String::new(),
            arrows: 0,
            arrows_reverse: false,
            in_range: true,
        };
        let map = |p0, p1| Map {
            scale: Scale::Linear,
            lo: -1.0,
            hi: 1.0,
            p0,
            p1,
        };
        let g = Geom {
            plot: Rect::new(0.0, 0.0, 600.0, 600.0),
            x: map(0.0, 600.0),
            y: map(600.0, 0.0),
        };
        let pieces = visible_pieces(&line, &g, 0.5);
        assert_eq!(pieces.len(), 1);
        let v = &pieces[0];
        assert!(v.len() < 20_000, "not decimated: {}", v.len());
        for w in v.windows(2) {
            let mid = (
                (w[0].0 + w[1].0) / 2.0 - 300.0,
                (w[0].1 + w[1].1) / 2.0 - 300.0,
            );
            let r = (mid.0 * mid.0 + mid.1 * mid.1).sqrt();
            assert!((r - 300.0).abs() < 1.0, "chord strays from circle: r = {r}");
        }
    }

    #[test]
    fn dashes() {
        let d = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], &[10.0, 5.0]);
        assert_eq!(d.len(), 7);
        assert_eq!(d[0], vec![(0.0, 0.0), (10.0, 0.0)]);
    }
}

/// Whether the polyline `a → b → c` turns back at `b` by more than 120° (interior angle < 60°).
fn sharp_turn(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> bool {
    let (u, v) = ((b.0 - a.0, b.1 - a.1), (c.0 - b.0, c.1 - b.1));
    let (nu, nv) = (u.0.hypot(u.1), v.0.hypot(v.1));
    if nu == 0.0 || nv == 0.0 {
        return false;
    }
    (u.0 * v.0 + u.1 * v.1) / (nu * nv) < -0.5
}

#[cfg(test)]
mod sharp_turn_tests {
    use super::sharp_turn;

    #[test]
    fn reversals_are_sharp_and_corners_are_not() {
        assert!(sharp_turn((0.0, 0.0), (0.0, 10.0), (1.0, 0.5)));
        assert!(!sharp_turn((0.0, 0.0), (0.0, 10.0), (1.0, 10.0)));
        assert!(!sharp_turn((0.0, 0.0), (1.0, 0.0), (2.0, 0.1)));
        assert!(!sharp_turn((0.0, 0.0), (0.0, 0.0), (2.0, 0.1)));
    }
}
