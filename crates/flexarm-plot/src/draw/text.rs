//! Text on the canvas: the single place where text enters drawing. Every string is sanitised
//! here (XML 1.0 forbids most control characters, so they would make the SVG invalid), then
//! measured, fitted into its room, or drawn.

use std::borrow::Cow;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor};

use super::canvas::{be, ip, Canvas};
use super::geom::Rect;
use crate::color::Color;
use crate::error::PlotError;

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

impl<DB: DrawingBackend> Canvas<'_, DB> {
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
        let (w, _) = self
            .area
            .estimate_text_size(&sanitize(text), &style)
            .map_err(be)?;
        Ok(w as f64)
    }

    /// `text` and a font size (logical px, at most `size`) at which it fits in `max_w` device
    /// pixels: shrunk down to 60 % of `size`, then shortened with an ellipsis.
    ///
    /// The shortened text is the longest prefix (whole characters, trailing white space
    /// trimmed) that fits with a trailing `…`, found by bisection over the number of characters
    /// kept: O(log n) measurements, and since the trial prefixes halve until they fit, O(n)
    /// characters measured in all. Bisection assumes that a longer prefix is never narrower,
    /// which holds for DejaVu Sans except for zero-advance marks next to kerned pairs; the
    /// result is measured and always fits, or is a bare `…`.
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
        // `starts[k]` is the byte offset where character `k` starts, i.e. the end of the prefix
        // of `k` characters; prefixes of 1 ..= n − 1 characters are candidates.
        let starts: Vec<usize> = text.char_indices().map(|(i, _)| i).collect();
        let shortened = |keep: usize| format!("{}…", text[..starts[keep]].trim_end());
        // Invariant: `keep = lo` fits (0 stands for the bare ellipsis), `keep = hi` does not
        // or is not a candidate.
        let (mut lo, mut hi) = (0, starts.len());
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.text_width(&shortened(mid), small, bold)? <= max_w {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let fitted = if lo == 0 {
            "…".to_string()
        } else {
            shortened(lo)
        };
        Ok((fitted, small))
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
        self.area
            .draw_text(&sanitize(text), &style, ip(pos))
            .map_err(be)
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
}

/// Whether `c` may not appear in drawn text: the C0 controls (tab and line feed included: text
/// is drawn on one line), DEL and the C1 controls, which XML 1.0 forbids or discourages, and the
/// noncharacters U+FFFE and U+FFFF, which it forbids.
fn is_forbidden(c: char) -> bool {
    c.is_control() || c == '\u{FFFE}' || c == '\u{FFFF}'
}

/// `text` with every forbidden character replaced by U+FFFD (one for one, so a prefix of the
/// sanitised text is the sanitised prefix and widths measured before and after fitting agree).
/// Borrowed, and so free, when there is nothing to replace.
fn sanitize(text: &str) -> Cow<'_, str> {
    if text.chars().any(is_forbidden) {
        Cow::Owned(
            text.chars()
                .map(|c| if is_forbidden(c) { '\u{FFFD}' } else { c })
                .collect(),
        )
    } else {
        Cow::Borrowed(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_are_replaced_and_other_text_is_borrowed() {
        assert!(matches!(sanitize("Bode – |L(jω)| ≤ 1 …"), Cow::Borrowed(_)));
        assert_eq!(
            sanitize("a\u{1}b\u{7}\tc\nd\u{7f}\u{85}e\u{9f}"),
            "a\u{FFFD}b\u{FFFD}\u{FFFD}c\u{FFFD}d\u{FFFD}\u{FFFD}e\u{FFFD}"
        );
        assert_eq!(sanitize("x\u{FFFE}\u{FFFF}"), "x\u{FFFD}\u{FFFD}");
    }
}
