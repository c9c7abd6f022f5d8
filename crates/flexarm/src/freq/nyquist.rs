//! The Nyquist criterion, evaluated by following `1 + L(s)` around the indented D-contour.
//!
//! The contour runs up the imaginary axis from `−jR` to `+jR`, bypassing every pole **and**
//! zero of `L` on the axis (the integrator's pole at 0, the P-D² term's zeros at `±5j`, …) by
//! a small semicircle `s = jb + ε e^{jθ}`, `θ: −90° → +90°`, into the right half-plane, and
//! closes clockwise along `s = R e^{jθ}`, `θ: 90° → −90°`. Its interior is the right
//! half-plane minus the indentations, so a pole on the axis is **not** counted in `P`.
//!
//! The argument of `F = 1 + L` is accumulated along the contour with adaptive steps: an
//! interval is bisected until `|Δ arg F| ≤ 0.3 rad` and `|Δ ln|F|| ≤ 0.5` (so the principal
//! value of `arg(F_{k+1}/F_k)` is the true increment). `L` has real coefficients, so
//! `F(s̄) = conj F(s)` and the lower half of the contour turns `arg F` exactly as much as the
//! upper half: the walk follows the upper half (from 0, or around the indentation at 0, up to
//! `+jR`) and counts it twice, then adds the closing arc. The counter-clockwise winding number is
//! `W = ΣΔarg/2π`; the contour being clockwise, the clockwise encirclements of `−1` by `L` are
//! `N = −W`, and the argument principle gives the closed-loop poles inside,
//! `Z = N + P`, with `P` the open-loop poles in the open right half-plane. The loop is stable
//! iff `Z = 0` — computed without looking at the closed-loop poles, so it cross-checks them.
//!
//! `ε` is a thousandth of the distance from `jb` to the nearest other root of `N`, `D` or
//! `D + N`; `R` is a thousand times the largest root modulus. A closed-loop pole *on* the axis
//! puts a zero of `F` on the contour: the count is undefined and the verdict is marginal.

use super::response::Rooted;
use super::stability::{rhp_count, verdict, Verdict};
use crate::lti::Complex;
use std::f64::consts::PI;

/// Largest argument step of `1 + L` between contour points (rad).
pub const MAX_ARG_STEP_RAD: f64 = 0.3;

/// The most evaluations of `1 + L` one walk of the contour may make (10⁶, tens of
/// milliseconds). The bisection of an interval is also limited to 60 levels, but that alone
/// allows 2⁶⁰ points; with this budget spent the walk stops refining, marks the result
/// [`NyquistData::truncated`], and [`super::analyze`] reports an error rather than a count it
/// cannot vouch for. The paper's loops take a few thousand.
pub const MAX_CONTOUR_EVALUATIONS: usize = 1_000_000;

/// The Nyquist criterion's ingredients and verdict.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NyquistData {
    /// P: open-loop poles in the open right half-plane.
    pub open_loop_rhp_poles: usize,
    /// Poles of L on the imaginary axis, bypassed by indentations (as `[re, im]`).
    pub indented_poles: Vec<[f64; 2]>,
    /// Zeros of L on the imaginary axis, bypassed likewise (as `[re, im]`).
    pub indented_zeros: Vec<[f64; 2]>,
    /// N: clockwise encirclements of −1 by L along the contour (`None` when a closed-loop pole
    /// lies on the imaginary axis, so that the count is undefined).
    pub encirclements_cw: Option<i64>,
    /// Z = N + P, the closed-loop poles in the right half-plane by the argument principle.
    pub closed_loop_rhp_poles: Option<i64>,
    /// The verdict: stable iff Z = 0.
    pub verdict: Verdict,
    /// The radius R of the closing arc.
    pub arc_radius: f64,
    /// How many points the adaptive walk used.
    pub contour_points: usize,
    /// The winding number before rounding (a check: it is an integer to rounding error).
    pub winding_unrounded: f64,
    /// Whether the walk ran out of [`MAX_CONTOUR_EVALUATIONS`] before every step met its
    /// thresholds (the count is then not reliable; [`super::analyze`] refuses it).
    #[serde(skip)]
    pub truncated: bool,
}

/// `tan(MAX_ARG_STEP_RAD)`.
const TAN_MAX_ARG_STEP: f64 = 0.309_336_249_609_623_2;
/// `e⁻¹`.
const E_INV: f64 = 0.367_879_441_171_442_33;

struct Walker<'a> {
    l: &'a Rooted,
    total: f64,
    points: usize,
    evaluations: usize,
    truncated: bool,
}

impl Walker<'_> {
    fn f(&mut self, s: Complex) -> Complex {
        self.evaluations += 1;
        Complex::new(1.0, 0.0) + balanced_eval(&self.l.tf, s)
    }

    /// Accumulates Δarg F along `path(t)` through the parameter values `ts` (ascending),
    /// bisecting in `t` with `mid(a, b)` where needed.
    fn walk(&mut self, path: &dyn Fn(f64) -> Complex, mid: &dyn Fn(f64, f64) -> f64, ts: &[f64]) {
        let mut prev_t = ts[0];
        let mut prev_f = self.f(path(prev_t));
        for &t in &ts[1..] {
            let ft = self.f(path(t));
            self.refine(path, mid, prev_t, prev_f, t, ft, 0);
            prev_t = t;
            prev_f = ft;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn refine(
        &mut self,
        path: &dyn Fn(f64) -> Complex,
        mid: &dyn Fn(f64, f64) -> f64,
        ta: f64,
        fa: Complex,
        tb: f64,
        fb: Complex,
        depth: usize,
    ) {
        let ratio = fb / fa;
        // `|arg ratio| ≤ MAX_ARG_STEP_RAD` and `|ln|ratio|| ≤ 0.5`, tested without `atan2`,
        // `hypot` or `ln`: Re > 0 with |Im| ≤ tan(step)·Re, and |ratio|² within [e⁻¹, e].
        let q = ratio.norm_sqr();
        let within = ratio.re > 0.0
            && ratio.im.abs() <= TAN_MAX_ARG_STEP * ratio.re
            && (E_INV..=std::f64::consts::E).contains(&q);
        let m = mid(ta, tb);
        let needs = !within;
        if needs && self.evaluations >= MAX_CONTOUR_EVALUATIONS {
            self.truncated = true;
        }
        if depth < 60 && needs && m > ta && m < tb && !self.truncated {
            let fm = self.f(path(m));
            self.refine(path, mid, ta, fa, m, fm, depth + 1);
            self.refine(path, mid, m, fm, tb, fb, depth + 1);
        } else {
            self.total += ratio.arg();
            self.points += 1;
        }
    }
}

/// `L(s) = N(s)/D(s)` without overflow far out on the contour. For `|s| ≤ 1`, Horner in `s`;
/// beyond, each polynomial in `1/s` (`p(s) = sⁿ p̃(1/s)`, `p̃` the reversed coefficients),
/// whose terms are bounded by the coefficients, times `s^(n−m)`. The closing arc lies at 10³
/// times the largest root: a loop of degree 20 (eight beam modes with the double lead) there
/// has `|s|²⁰` beyond f64, so plain Horner gave ∞/∞ and a winding number that was not a
/// number.
fn balanced_eval(l: &crate::lti::Tf, s: Complex) -> Complex {
    if s.norm() <= 1.0 {
        return l.eval(s);
    }
    let r = s.inv();
    let rev = |c: &[f64]| {
        c.iter()
            .fold(Complex::new(0.0, 0.0), |acc, &ci| acc * r + ci)
    };
    let (n, d) = (l.num().coeffs(), l.den().coeffs());
    let ratio = rev(n) / rev(d);
    let excess = n.len() as i32 - d.len() as i32;
    if excess >= 0 {
        ratio * s.powi(excess)
    } else {
        ratio * r.powi(-excess)
    }
}

fn axis_mid(a: f64, b: f64) -> f64 {
    if a > 0.0 && b > 0.0 {
        (a * b).sqrt()
    } else if a < 0.0 && b < 0.0 {
        -(a * b).sqrt()
    } else {
        0.5 * (a + b)
    }
}

/// Applies the Nyquist criterion to `l` (module docs). `grid` (rad/s, positive, ascending)
/// seeds the walk along the axis; `closed_loop_poles` is only used to detect the marginal
/// case, where a closed-loop pole lies on the contour.
pub fn nyquist(l: &Rooted, grid: &[f64], closed_loop_poles: &[Complex]) -> NyquistData {
    let open_loop_rhp_poles = rhp_count(l.poles());
    let on_axis = |z: &Complex| z.re.abs() <= super::response::AXIS_TOL * z.norm();
    let mut axis_pts: Vec<f64> = Vec::new();
    let mut indented_poles = Vec::new();
    let mut indented_zeros = Vec::new();
    for p in l.poles().iter().filter(|p| on_axis(p)) {
        indented_poles.push([0.0, p.im]);
        axis_pts.push(p.im);
    }
    for z in l.zeros().iter().filter(|z| on_axis(z)) {
        indented_zeros.push([0.0, z.im]);
        axis_pts.push(z.im);
    }
    axis_pts.sort_by(f64::total_cmp);
    axis_pts.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1e-300));

    let all_roots: Vec<Complex> = l
        .poles()
        .iter()
        .chain(l.zeros())
        .chain(closed_loop_poles)
        .copied()
        .collect();
    let max_root = all_roots.iter().map(|z| z.norm()).fold(1.0f64, f64::max);
    let arc_radius = 1e3 * max_root;

    // A closed-loop pole on the contour, by the tolerance of the one decision (`verdict`).
    let marginal = !super::stability::on_axis(closed_loop_poles).is_empty();

    let mut w = Walker {
        l,
        total: 0.0,
        points: 0,
        evaluations: 0,
        truncated: false,
    };
    if !marginal {
        // F(s̄) = conj F(s): the lower half of the contour (ω < 0, the indentations at −jb)
        // turns arg F by exactly as much as the upper half, so the upper half is walked once
        // and counted twice; the indentation at 0 and the closing arc are their own mirror
        // images and are walked whole.
        let line = |t: f64| Complex::new(0.0, t);
        let eps_at = |b: f64| {
            let jb = Complex::new(0.0, b);
            let d_min = all_roots
                .iter()
                .map(|z| (z - jb).norm())
                .filter(|&d| d > 1e-9 * b.abs().max(1e-300) && d > 0.0)
                .fold(f64::INFINITY, f64::min);
            1e-3 * if d_min.is_finite() { d_min } else { 1.0 }
        };
        let semi = |w: &mut Walker, b: f64, eps: f64| {
            let jb = Complex::new(0.0, b);
            let semi = move |th: f64| jb + Complex::from_polar(eps, th);
            let ths: Vec<f64> = (0..=32).map(|i| -PI / 2.0 + PI * i as f64 / 32.0).collect();
            w.walk(&semi, &|a, b| 0.5 * (a + b), &ths);
        };
        let seeds: Vec<f64> = grid
            .iter()
            .copied()
            .filter(|&g| g > 0.0 && g < arc_radius)
            .collect();
        // An axis root within rounding of 0 is the root at 0.
        let origin = 1e-12 * max_root;
        let mut start = 0.0;
        if axis_pts.iter().any(|&b| b.abs() <= origin) {
            let eps = eps_at(0.0);
            semi(&mut w, 0.0, eps);
            start = eps;
        }
        let (mirror_total, mirror_points) = (w.total, w.points);
        for &b in axis_pts.iter().filter(|&&b| b > origin) {
            let eps = eps_at(b);
            let end = b - eps;
            if end > start {
                let mut ts = vec![start];
                ts.extend(seeds.iter().copied().filter(|&g| g > start && g < end));
                ts.push(end);
                w.walk(&line, &axis_mid, &ts);
            }
            semi(&mut w, b, eps);
            start = b + eps;
        }
        let mut ts = vec![start];
        ts.extend(
            seeds
                .iter()
                .copied()
                .filter(|&g| g > start && g < arc_radius),
        );
        ts.push(arc_radius);
        w.walk(&line, &axis_mid, &ts);
        // The lower half, by symmetry.
        w.total += w.total - mirror_total;
        w.points += w.points - mirror_points;
        // The closing arc, clockwise through +R.
        let arc = move |th: f64| Complex::from_polar(arc_radius, th);
        let ths: Vec<f64> = (0..=64)
            .map(|i| PI / 2.0 - PI * i as f64 / 64.0)
            .rev()
            .collect();
        // Walk θ ascending from −90° to 90° and negate: the contour runs 90° → −90°.
        let before = w.total;
        w.walk(&arc, &|a, b| 0.5 * (a + b), &ths);
        let arc_part = w.total - before;
        w.total = before - arc_part;
    }
    let winding = w.total / (2.0 * PI);
    let (enc, z, v) = if marginal {
        (None, None, Verdict::Marginal)
    } else {
        let n_cw = -winding.round() as i64;
        let z = n_cw + open_loop_rhp_poles as i64;
        let v = if z == 0 {
            Verdict::Stable
        } else {
            Verdict::Unstable
        };
        (Some(n_cw), Some(z), v)
    };
    // The marginal verdict is the closed-loop poles' own; keep the functions consistent.
    let v = if marginal {
        verdict(closed_loop_poles)
    } else {
        v
    };
    NyquistData {
        open_loop_rhp_poles,
        indented_poles,
        indented_zeros,
        encirclements_cw: enc,
        closed_loop_rhp_poles: z,
        verdict: v,
        arc_radius,
        contour_points: w.points,
        winding_unrounded: winding,
        truncated: w.truncated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Z = N + P equals the closed-loop poles counted in the right half-plane, on loops with
    /// open-loop poles in the right half-plane, on the axis (at 0 and at ±2j) and axis zeros —
    /// the upper half walked and counted twice must give the whole contour's count.
    #[test]
    fn count_equals_right_half_plane_poles() {
        use crate::freq::{closed_loop_poles, Rooted};
        use crate::lti::Tf;
        let cases: Vec<(Vec<f64>, Vec<f64>)> = vec![
            // K/(s − 1): stable for K > 1 (P = 1, N = −1).
            (vec![2.0], vec![-1.0, 1.0]),
            (vec![0.5], vec![-1.0, 1.0]),
            // K(s + 1)/(s(s − 1)): P = 1, stable for K > 1.
            (vec![3.0, 3.0], vec![0.0, -1.0, 1.0]),
            (vec![0.4, 0.4], vec![0.0, -1.0, 1.0]),
            // K/(s(s² + 4)): s³ + 4s + K has two poles in the right half-plane.
            (vec![1.0], vec![0.0, 4.0, 0.0, 1.0]),
            // (s² + 25)/(s(s + 1)(s + 2)): axis zeros at ±5j, the P-D² loop's kind.
            (vec![25.0, 0.0, 1.0], vec![0.0, 2.0, 3.0, 1.0]),
            (vec![-100.0, 0.0, -4.0], vec![0.0, 2.0, 3.0, 1.0]),
            // Type 2 with a lead: K(1 + s)/s² · 1/(1 + 0.1s).
            (vec![2.0, 2.0], vec![0.0, 0.0, 1.0, 0.1]),
            // Type 2 without: s² + K, marginal, skipped below; with a lag, unstable.
            (vec![1.0], vec![0.0, 0.0, 1.0, 0.5]),
        ];
        for (num, den) in cases {
            let l = Tf::new(num.clone(), den.clone()).unwrap();
            let poles = closed_loop_poles(&l);
            if !crate::freq::stability::on_axis(&poles).is_empty() {
                continue;
            }
            let rhp = poles.iter().filter(|p| p.re > 0.0).count() as i64;
            let ny = nyquist(&Rooted::new(&l), &[0.1, 1.0, 10.0], &poles);
            assert_eq!(
                ny.closed_loop_rhp_poles,
                Some(rhp),
                "{num:?}/{den:?}: {ny:?} vs poles {poles:?}"
            );
            assert!((ny.winding_unrounded - ny.winding_unrounded.round()).abs() < 1e-6);
        }
    }

    #[test]
    fn step_test_constants() {
        assert!((TAN_MAX_ARG_STEP - MAX_ARG_STEP_RAD.tan()).abs() <= 1e-16);
        assert!((E_INV - (-1.0f64).exp()).abs() <= 1e-16);
    }
}
