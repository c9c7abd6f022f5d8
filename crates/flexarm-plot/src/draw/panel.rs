//! The panel model: everything one panel shows, in data coordinates, as the plot types hand it
//! to the renderer.

use super::theme::TITLE_FONT;
use crate::axis::Scale;
use crate::color::Color;
use crate::style::{LegendPosition, LineStyle, Marker, MarkerShape, RefLine};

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

    /// The legend rows: the labelled lines, then the extra rows.
    pub(super) fn legend_entries(&self) -> Vec<LegendEntry> {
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
