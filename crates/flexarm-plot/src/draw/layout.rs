//! Laying out a panel: axis ranges from the data, margins for title, labels, ticks and an
//! outside legend, tick placement, and equal aspect.

use plotters::prelude::DrawingBackend;

use super::canvas::Canvas;
use super::geom::{Geom, Map, Rect};
use super::legend::legend_size;
use super::panel::Panel;
use super::theme::{LABEL_FONT, TICK_FONT};
use crate::axis::{self, Scale, Tick};
use crate::error::PlotError;
use crate::style::LegendPosition;

/// A laid-out panel: the plot area and its maps, the ticks, the left margin and whether the
/// legend goes outside.
pub(super) struct Layout {
    pub geom: Geom,
    pub x_ticks: Vec<Tick>,
    pub y_ticks: Vec<Tick>,
    /// Left margin in device px from the panel rectangle's left edge.
    pub left: f64,
    pub legend_outside: bool,
}

/// An axis range `(lo, hi)` in axis space.
type Range = (f64, f64);

/// The axis ranges: explicit limits, or the drawable data (and reference lines and bands)
/// padded by the axis margin.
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

/// Lay out `p` inside `rect`; `left_override` forces at least that left margin (device px from
/// `rect.x0`).
pub(super) fn layout<DB: DrawingBackend>(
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
