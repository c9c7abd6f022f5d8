//! The look shared by every drawing step: font sizes and ink colours.

use crate::color::Color;

// Font sizes in px at scale 1 (a 1200 px wide image).
pub(crate) const TICK_FONT: f64 = 16.0;
pub(crate) const LABEL_FONT: f64 = 19.0;
pub(crate) const TITLE_FONT: f64 = 22.0;
pub(crate) const LEGEND_FONT: f64 = 16.0;
pub(crate) const NOTE_FONT: f64 = 15.0;

/// Text: tick labels, axis labels, titles, legend rows.
pub(crate) const TEXT_DARK: Color = Color::rgb(30, 30, 30);
/// The plot-area frame and the tick marks.
pub(crate) const FRAME: Color = Color::rgb(60, 60, 60);
/// Grid lines at major ticks.
pub(crate) const GRID_MAJOR: Color = Color::rgb(215, 215, 215);
/// Grid lines at minor ticks.
pub(crate) const GRID_MINOR: Color = Color::rgb(236, 236, 236);
