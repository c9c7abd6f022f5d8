//! Style and annotation types shared by the plot types and the drawing layer: stroke patterns,
//! marker shapes, labelled markers, reference lines and legend placement.
//!
//! A leaf below both: it knows colours and nothing else of the crate.

use crate::color::Color;

/// How a curve or reference line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// Continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
}

/// A horizontal or vertical reference line at a data value, e.g. a target
/// angle or a crossover frequency.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RefLine {
    /// Position in data units (y for horizontal lines, x for vertical).
    pub value: f64,
    /// Label drawn next to the line (empty: none).
    pub label: String,
    /// Stroke pattern (default dashed).
    pub style: LineStyle,
    /// Colour (default grey).
    pub color: Option<Color>,
}

impl RefLine {
    /// A dashed grey reference line without label.
    pub fn new(value: f64) -> Self {
        Self {
            value,
            label: String::new(),
            style: LineStyle::Dashed,
            color: None,
        }
    }

    /// Set the label.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Set the stroke pattern.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// Set the colour.
    pub fn with_color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }
}

/// Marker symbol shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum MarkerShape {
    /// Filled circle.
    #[default]
    Circle,
    /// Filled square.
    Square,
    /// Filled diamond.
    Diamond,
    /// Diagonal cross.
    Cross,
    /// Upright plus sign.
    Plus,
}

/// A labelled point, e.g. a crossover frequency or a peak.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Marker {
    /// x position (data units).
    pub x: f64,
    /// y position (data units).
    pub y: f64,
    /// Label drawn beside the point (empty: none).
    pub label: String,
    /// Symbol.
    pub shape: MarkerShape,
    /// Colour (default black).
    pub color: Option<Color>,
}

impl Marker {
    /// A black circle marker.
    pub fn new(x: f64, y: f64, label: impl Into<String>) -> Self {
        Self {
            x,
            y,
            label: label.into(),
            shape: MarkerShape::Circle,
            color: None,
        }
    }

    /// Set the shape.
    pub fn with_shape(mut self, shape: MarkerShape) -> Self {
        self.shape = shape;
        self
    }

    /// Set the colour.
    pub fn with_color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum LegendPosition {
    /// Inside the plot area, in the corner (or edge centre) that covers the
    /// fewest curve pixels; moved outside to the right if every candidate
    /// would hide a noticeable part of the data.
    #[default]
    Auto,
    /// Inside, upper right.
    UpperRight,
    /// Inside, upper left.
    UpperLeft,
    /// Inside, lower right.
    LowerRight,
    /// Inside, lower left.
    LowerLeft,
    /// Outside the plot area, to the right (never hides data).
    OutsideRight,
    /// No legend.
    Hidden,
}
