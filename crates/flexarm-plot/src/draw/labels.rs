//! Annotation labels of reference lines, bands and markers, each placed at the candidate
//! position that covers the fewest curve samples and no other label.

use plotters::prelude::DrawingBackend;

use super::canvas::Canvas;
use super::clip::{sample_pieces, Pieces};
use super::geom::{Geom, Rect};
use super::panel::Panel;
use super::text::HA;
use super::theme::{NOTE_FONT, TEXT_DARK};
use crate::color::Color;
use crate::error::PlotError;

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

/// What label placement needs to know: the plot area, the curve samples to avoid, the boxes
/// already taken (the legend's, then each label's as it is drawn) and the label height.
struct Placer<'c, 'a, DB: DrawingBackend> {
    cv: &'c Canvas<'a, DB>,
    plot: Rect,
    samples: Vec<(f64, f64)>,
    taken: Vec<Rect>,
    label_h: f64,
    gap: f64,
}

impl<DB: DrawingBackend> Placer<'_, '_, DB> {
    /// The candidate for `text` anchored at `ax` (aligned by `ha`) with its box's top at `y_top`.
    fn cand(&self, text: &str, ax: f64, ha: HA, y_top: f64) -> Result<Cand, PlotError> {
        Ok(Cand {
            rect: self.cv.text_box(text, ax, y_top, NOTE_FONT, ha)?,
            ax,
            ha,
        })
    }

    /// Draw `text` at the best of `cands` (if any fits) and mark its box as taken.
    fn draw_best(&mut self, text: &str, cands: &[Cand], color: Color) -> Result<(), PlotError> {
        if let Some(c) = pick(cands, &self.samples, &self.taken, self.plot) {
            self.cv
                .boxed_text(text, c.ax, c.rect.y0, NOTE_FONT, color, c.ha)?;
            self.taken.push(c.rect);
        }
        Ok(())
    }
}

/// Draw the labels of the horizontal reference lines and bands, the vertical reference lines
/// (if `p.v_ref_labels`) and the markers (`marker_px`: each marker's pixel position, `None` if
/// not drawn), in that order, each avoiding the curves, the legend at `legend_rect` and the
/// labels before it.
pub(super) fn draw_annotations<DB: DrawingBackend>(
    cv: &Canvas<'_, DB>,
    g: &Geom,
    p: &Panel,
    pieces: &[Pieces],
    marker_px: &[Option<(f64, f64)>],
    legend_rect: Option<Rect>,
) -> Result<(), PlotError> {
    let s = cv.s;
    let mut samples = Vec::new();
    for pcs in pieces {
        sample_pieces(pcs, 3.0 * s, &mut samples);
    }
    let mut placer = Placer {
        cv,
        plot: g.plot,
        samples,
        taken: legend_rect.into_iter().collect(),
        label_h: cv.text_box("X", 0.0, 0.0, NOTE_FONT, HA::Left)?.h(),
        gap: 2.0 * s,
    };
    h_labels(&mut placer, g, p)?;
    if p.v_ref_labels {
        v_labels(&mut placer, g, p)?;
    }
    marker_labels(&mut placer, p, marker_px)
}

/// Labels of horizontal reference lines and bands: above (or below) the line, at one of five
/// positions along it.
fn h_labels<DB: DrawingBackend>(
    pl: &mut Placer<'_, '_, DB>,
    g: &Geom,
    p: &Panel,
) -> Result<(), PlotError> {
    let (s, plot) = (pl.cv.s, pl.plot);
    let xs_h = [
        (plot.x1 - 6.0 * s, HA::Right),
        (plot.x0 + 6.0 * s, HA::Left),
        (plot.x0 + 0.75 * plot.w(), HA::Center),
        (plot.x0 + 0.5 * plot.w(), HA::Center),
        (plot.x0 + 0.25 * plot.w(), HA::Center),
    ];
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
            cands.push(pl.cand(&text, ax, ha, y_above - pl.gap - pl.label_h)?);
            cands.push(pl.cand(&text, ax, ha, y_below + pl.gap)?);
        }
        pl.draw_best(&text, &cands, color.darker())?;
    }
    Ok(())
}

/// Labels of vertical reference lines: beside the line, stacked down from the top or up from
/// the bottom.
fn v_labels<DB: DrawingBackend>(
    pl: &mut Placer<'_, '_, DB>,
    g: &Geom,
    p: &Panel,
) -> Result<(), PlotError> {
    let (s, plot) = (pl.cv.s, pl.plot);
    let step = pl.label_h + pl.gap;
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
            let y_top = plot.y0 + 5.0 * s + k as f64 * step;
            cands.push(pl.cand(&r.label, x + 5.0 * s, HA::Left, y_top)?);
            cands.push(pl.cand(&r.label, x - 5.0 * s, HA::Right, y_top)?);
        }
        for k in 0..3 {
            let y_top = plot.y1 - 5.0 * s - (k + 1) as f64 * step;
            cands.push(pl.cand(&r.label, x + 5.0 * s, HA::Left, y_top)?);
            cands.push(pl.cand(&r.label, x - 5.0 * s, HA::Right, y_top)?);
        }
        pl.draw_best(&r.label, &cands, r.color.darker())?;
    }
    Ok(())
}

/// Labels of markers: diagonally beside the symbol, near or farther out.
fn marker_labels<DB: DrawingBackend>(
    pl: &mut Placer<'_, '_, DB>,
    p: &Panel,
    marker_px: &[Option<(f64, f64)>],
) -> Result<(), PlotError> {
    let s = pl.cv.s;
    let label_h = pl.label_h;
    for (m, px) in p.markers.iter().zip(marker_px) {
        let Some((x, y)) = *px else { continue };
        if m.label.is_empty() {
            continue;
        }
        let mut cands = Vec::new();
        for d in [9.0 * s, 22.0 * s] {
            cands.push(pl.cand(&m.label, x + d, HA::Left, y - d * 0.5 - label_h)?);
            cands.push(pl.cand(&m.label, x + d, HA::Left, y + d * 0.5)?);
            cands.push(pl.cand(&m.label, x - d, HA::Right, y - d * 0.5 - label_h)?);
            cands.push(pl.cand(&m.label, x - d, HA::Right, y + d * 0.5)?);
        }
        // Pale marker colours would make unreadable text.
        let col = if m.color.luma() > 150.0 {
            TEXT_DARK
        } else {
            m.color.darker()
        };
        pl.draw_best(&m.label, &cands, col)?;
    }
    Ok(())
}
