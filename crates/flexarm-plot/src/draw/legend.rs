//! The legend: its size, its placement (the candidate covering the fewest curve samples), and
//! drawing it.

use plotters::prelude::DrawingBackend;
use plotters::style::RGBAColor;

use super::canvas::Canvas;
use super::clip::{sample_pieces, Pieces};
use super::geom::{Geom, Rect};
use super::panel::{LegendEntry, LegendKind, Panel};
use super::text::{HA, VA};
use super::theme::{LEGEND_FONT, TEXT_DARK};
use crate::error::PlotError;
use crate::style::LegendPosition;

/// Legend box size (device px) for the given entries.
pub(super) fn legend_size<DB: DrawingBackend>(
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

/// Pick the legend rectangle; returns (rect, score, number of samples).
pub(super) fn place_legend<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    g: &Geom,
    p: &Panel,
    entries: &[LegendEntry],
    pieces: &[Pieces],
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

/// Draw the legend box `r` with one row per entry.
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

/// Draw the panel's legend, if it has one: at `placed` inside the plot area, or, if the layout
/// put it outside, to the right of `plot`.
pub(super) fn draw_panel_legend<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    p: &Panel,
    entries: &[LegendEntry],
    placed: Option<Rect>,
    outside: bool,
    plot: Rect,
) -> Result<(), PlotError> {
    let s = cv.s;
    if !entries.is_empty() && p.legend != LegendPosition::Hidden {
        let r = match placed {
            Some(r) => Some(r),
            None if outside => {
                let (w, h) = legend_size(cv, entries)?;
                let x0 = plot.x1 + 12.0 * s;
                Some(Rect::new(x0, plot.y0, x0 + w, plot.y0 + h))
            }
            None => None,
        };
        if let Some(r) = r {
            draw_legend(cv, r, entries)?;
        }
    }
    Ok(())
}
