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
    /// trimmed) that fits with a trailing `…`. It is found in O(log k) measurements for a
    /// prefix of k characters: prefixes of 1, 2, 4, … characters until one does not fit, then
    /// bisection between the last two, so the trial texts are never much longer than the
    /// result. Both searches assume that a longer prefix is never narrower, which holds for
    /// DejaVu Sans except for zero-advance marks next to kerned pairs; whatever is returned has
    /// been measured to fit, or is a bare `…`. The whole text is measured once or twice.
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
        // Widths scale linearly with the font size (up to rounding to whole pixels), so a text
        // more than twice too wide at 60 % need not be measured again to know it does not fit.
        let hopeless = 0.6 * w > 2.0 * max_w;
        if !hopeless && self.text_width(text, small, bold)? <= max_w {
            return Ok((text.to_string(), small));
        }
        // `starts[k]` is the byte offset where character `k` starts, i.e. the end of the prefix
        // of `k` characters; prefixes of 1 ..= n − 1 characters are candidates.
        let starts: Vec<usize> = text.char_indices().map(|(i, _)| i).collect();
        let n = starts.len();
        let shortened = |keep: usize| format!("{}…", text[..starts[keep]].trim_end());
        let fits = |keep: usize| -> Result<bool, PlotError> {
            Ok(self.text_width(&shortened(keep), small, bold)? <= max_w)
        };
        // Invariant: `keep = lo` fits (0 stands for the bare ellipsis); `keep = hi` does not,
        // or is not a candidate (`hi = n`).
        let (mut lo, mut hi) = (0, 1);
        while hi < n && fits(hi)? {
            lo = hi;
            hi *= 2;
        }
        hi = hi.min(n);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if fits(mid)? {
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
    use plotters::style::register_font;

    /// A canvas over an SVG backend at scale 4, as `to_svg` makes, for measuring.
    fn with_canvas(f: impl FnOnce(&Canvas<'_, SVGBackend<'_>>)) {
        // Registering again is harmless; the crate registers the same font the same way.
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let mut out = String::new();
        let root = SVGBackend::with_string(&mut out, (4800, 3000)).into_drawing_area();
        f(&Canvas::new(&root, 4.0, false));
    }

    /// The fitting this replaced: drop one character at a time from the end.
    fn fit_linear<DB: DrawingBackend>(
        cv: &Canvas<'_, DB>,
        text: &str,
        size: f64,
        max_w: f64,
    ) -> String {
        let chars: Vec<char> = text.chars().collect();
        for keep in (1..chars.len()).rev() {
            let t = chars[..keep]
                .iter()
                .collect::<String>()
                .trim_end()
                .to_string()
                + "…";
            if cv.text_width(&t, size, true).unwrap() <= max_w {
                return t;
            }
        }
        "…".to_string()
    }

    #[test]
    fn bisection_finds_what_the_linear_scan_found() {
        with_canvas(|cv| {
            let title = "Residual vibration of the arm tip against modal mass, stiffness and \
                         damping, for every correction scheme (simple, full) — ω_n, ζ, Δt ";
            for room in [40.0, 300.0, 900.0, 1500.0, 2500.0] {
                let (fitted, small) = cv.fit_text(title, 22.0, true, room).unwrap();
                assert_eq!(small, 0.6 * 22.0);
                assert_eq!(fitted, fit_linear(cv, title, small, room), "room {room}");
            }
        });
    }

    #[test]
    fn a_200k_character_title_is_shortened_to_the_longest_fitting_prefix() {
        with_canvas(|cv| {
            let title = "W".repeat(200_000);
            let room = 2000.0;
            let (fitted, small) = cv.fit_text(&title, 22.0, true, room).unwrap();
            let kept = fitted.strip_suffix('…').expect("ends with an ellipsis");
            assert!(!kept.is_empty() && title.starts_with(kept));
            assert!(cv.text_width(&fitted, small, true).unwrap() <= room);
            let one_more = format!("{}W…", kept);
            assert!(cv.text_width(&one_more, small, true).unwrap() > room);
        });
    }

    #[test]
    fn fitting_is_measured_on_the_sanitised_text() {
        with_canvas(|cv| {
            let w = |t: &str| cv.text_width(t, 16.0, false).unwrap();
            assert_eq!(w("a\u{7}b"), w("a\u{FFFD}b"));
        });
    }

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
