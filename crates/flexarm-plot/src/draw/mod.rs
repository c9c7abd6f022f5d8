//! The internal drawing layer: a pixel-space canvas over a plotters drawing
//! area, and the panel renderer shared by every plot type.
//!
//! Plotters is used only for primitives (paths, polygons, rectangles,
//! circles, text). Axis transforms, tick placement, clipping, dash patterns,
//! label placement and legend placement are done here so that linear and
//! logarithmic axes behave identically on the SVG and bitmap backends.
//!
//! The submodules, each using only those listed before it:
//!
//! | module | what it is |
//! |---|---|
//! | `theme` | font sizes and ink colours |
//! | `geom` | `Rect`, the axis-to-pixel `Map`, the laid-out plot area `Geom` |
//! | `stroke` | dash patterns; sharp turns at which thick paths are broken |
//! | `canvas` | the surface over a plotters area: rectangles, paths, polygons, circles, markers |
//! | `text` | the one place text enters drawing: sanitising, measuring, fitting, drawing |
//! | `panel` | the panel model the plot types fill in (lines, references, bands, markers, cells) |
//! | `clip` | curves to visible device-pixel pieces; sampling pieces into obstacles |
//! | `legend` | legend size, placement and drawing |
//! | `layout` | axis ranges, margins, ticks, equal aspect |
//! | `labels` | placement of reference-line, band and marker labels |
//! | `render` | `draw_panel`: layout, then the drawing steps back to front |

mod canvas;
mod clip;
mod geom;
mod labels;
mod layout;
mod legend;
mod panel;
mod render;
mod stroke;
mod text;
mod theme;

pub(crate) use canvas::{be, Canvas};
pub(crate) use geom::Rect;
pub(crate) use layout::measure_left;
pub(crate) use panel::{LegendEntry, LegendKind, PBand, PCell, PLine, PMarker, PRef, Panel};
pub(crate) use render::{draw_panel, outside_legend_width};
pub(crate) use text::{HA, VA};
pub(crate) use theme::{LABEL_FONT, NOTE_FONT, TICK_FONT};
