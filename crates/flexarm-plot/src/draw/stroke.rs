//! Polyline helpers for stroking: dash patterns and the sharp turns at which a thick path is
//! broken.

/// Split a polyline into "on" pieces of a dash pattern `[on, off]`.
pub(crate) fn dash_polyline(pts: &[(f64, f64)], pattern: &[f64; 2]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut on = true;
    let mut left = pattern[0];
    let mut cur: Vec<(f64, f64)> = vec![pts[0]];
    for w in pts.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut seg = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while seg > 0.0 {
            if seg <= left {
                left -= seg;
                if on {
                    cur.push(b);
                }
                seg = 0.0;
            } else {
                let f = left / seg;
                let m = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
                if on {
                    cur.push(m);
                    out.push(std::mem::take(&mut cur));
                } else {
                    cur = vec![m];
                }
                seg -= left;
                a = m;
                on = !on;
                left = if on { pattern[0] } else { pattern[1] };
            }
        }
    }
    if on && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Whether the polyline `a → b → c` turns back at `b` by more than 120° (interior angle < 60°).
pub(crate) fn sharp_turn(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> bool {
    let (u, v) = ((b.0 - a.0, b.1 - a.1), (c.0 - b.0, c.1 - b.1));
    let (nu, nv) = (u.0.hypot(u.1), v.0.hypot(v.1));
    if nu == 0.0 || nv == 0.0 {
        return false;
    }
    (u.0 * v.0 + u.1 * v.1) / (nu * nv) < -0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes() {
        let d = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], &[10.0, 5.0]);
        assert_eq!(d.len(), 7);
        assert_eq!(d[0], vec![(0.0, 0.0), (10.0, 0.0)]);
    }

    #[test]
    fn reversals_are_sharp_and_corners_are_not() {
        assert!(sharp_turn((0.0, 0.0), (0.0, 10.0), (1.0, 0.5)));
        assert!(!sharp_turn((0.0, 0.0), (0.0, 10.0), (1.0, 10.0)));
        assert!(!sharp_turn((0.0, 0.0), (1.0, 0.0), (2.0, 0.1)));
        assert!(!sharp_turn((0.0, 0.0), (0.0, 0.0), (2.0, 0.1)));
    }
}
