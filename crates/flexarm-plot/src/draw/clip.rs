//! Curves to device pixels: clipping to the axis limits, gaps at invalid samples, sub-pixel
//! decimation; and sampling the visible pieces into points that label placement avoids.

use super::geom::Geom;
use super::panel::PLine;

/// The visible pieces of one curve, each a polyline in device pixels.
pub(crate) type Pieces = Vec<Vec<(f64, f64)>>;

/// Liang–Barsky clipping of segment a→b to a box.
pub(super) fn clip_segment(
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
pub(super) fn visible_pieces(l: &PLine, g: &Geom, min_step: f64) -> Pieces {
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

/// Points every `step` device pixels along `pieces`, appended to `out` (the obstacles that
/// legend and label placement avoid).
pub(super) fn sample_pieces(pieces: &[Vec<(f64, f64)>], step: f64, out: &mut Vec<(f64, f64)>) {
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

#[cfg(test)]
mod tests {
    use super::super::geom::{Map, Rect};
    use super::*;
    use crate::axis::Scale;
    use crate::color::Color;
    use crate::style::LineStyle;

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
}
