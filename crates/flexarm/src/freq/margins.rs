//! Gain and phase crossovers with their margins, and the least phase.
//!
//! Every crossover is a positive real root of a real polynomial in ω (see [`super::jw`]):
//! - **gain crossover** `|L(jω)| = 1`: `|N(jω)|² − |D(jω)|² = 0`; the phase margin there is
//!   `PM = (∠L mod 360°) − 180°` in `[−180°, 180°)` (python-control's convention), and the
//!   unwrapped phase is reported beside it;
//! - **phase crossover** `∠L(jω) = −180° mod 360°`: `Im(N(jω)·conj D(jω)) = 0` with
//!   `Re(N·conj D) < 0`; the gain margin there is `GM = 1/|L(jω)|` (a factor on the loop gain).
//!   Frequencies where `L(jω)` passes through 0 or ∞ (zeros or poles of `L` on the imaginary
//!   axis, e.g. the P-D² term's `±5j`) also solve the polynomial but are **not** crossovers:
//!   `L` does not pass `−1` there, it jumps by 180° through the origin or infinity. They are
//!   excluded and listed separately.
//!
//! All roots of the polynomials are taken (companion matrix), then polished to adjacent
//! floating-point numbers by bisection on the analytic function (`ln|L(jω)|` for gain
//! crossovers, `Im L(jω)/|L(jω)|` for phase crossovers). As a guard against a root the
//! eigenvalue solver might miss, sign changes of the same functions on the adaptive grid are
//! bisected too; the two sets are merged.
//!
//! The least phase is the smallest unwrapped phase over the analysis range: the stationary
//! points `dφ/dω = Re[(N'/N − D'/D)(jω)] = 0` (roots of the stationary-phase polynomial,
//! polished the same way) and the range's ends are compared.

use super::jw;
use super::response::{phase_slope, Rooted};
use crate::lti::Poly;
use crate::DEG_PER_RAD;

/// `|L(jω)| = 1`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GainCrossover {
    /// The crossover frequency (rad/s).
    pub omega_rad_s: f64,
    /// The unwrapped phase there (deg).
    pub phase_deg: f64,
    /// `(∠L mod 360°) − 180°` (deg), in `[−180, 180)`; negative means −1 is on the wrong side.
    pub phase_margin_deg: f64,
}

/// `∠L(jω) = −180° mod 360°`, with `L(jω)` a negative real number.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PhaseCrossover {
    /// The crossover frequency (rad/s).
    pub omega_rad_s: f64,
    /// `|L(jω)|` there.
    pub magnitude: f64,
    /// The unwrapped phase there (deg), an odd multiple of −180.
    pub phase_deg: f64,
    /// `1/|L(jω)|`: the factor on the loop gain that puts `L(jω)` on −1.
    pub gain_margin: f64,
    /// `−20 log₁₀|L(jω)|` (dB).
    pub gain_margin_db: f64,
}

/// All crossovers and margins of a loop, and its least phase.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Margins {
    /// Every gain crossover, ascending in ω.
    pub gain_crossovers: Vec<GainCrossover>,
    /// Every phase crossover, ascending in ω.
    pub phase_crossovers: Vec<PhaseCrossover>,
    /// The least unwrapped phase over the analysis range (deg).
    pub min_phase_deg: f64,
    /// Where it occurs (rad/s).
    pub min_phase_rad_s: f64,
    /// Whether the least phase is a stationary point (`dφ/dω = 0`) rather than an end of the
    /// range (where the phase keeps falling towards an asymptote).
    pub min_phase_is_stationary: bool,
    /// Zeros of `L` on the positive imaginary axis (rad/s): `L(jω) = 0`, the phase jumps +180°.
    pub axis_zeros_rad_s: Vec<f64>,
    /// Poles of `L` on the positive imaginary axis (rad/s), other than at 0.
    pub axis_poles_rad_s: Vec<f64>,
}

/// `Σ |c_k| ω^k`, the scale against which `p(ω)` is small.
fn abs_scale(p: &Poly, w: f64) -> f64 {
    p.coeffs()
        .iter()
        .enumerate()
        .map(|(k, c)| c.abs() * w.powi(k as i32))
        .sum()
}

fn near_any(w: f64, pts: &[f64]) -> bool {
    pts.iter().any(|&p| (w - p).abs() <= 1e-6 * p)
}

/// Positive real roots of the polynomial `p` and sign changes of `f` on `grid`, each polished
/// on `f`, merged, excluding points near `exclude`.
fn roots_of(p: &Poly, f: &dyn Fn(f64) -> f64, grid: &[f64], exclude: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for r in jw::positive_real_roots(p, 1e-5) {
        if near_any(r, exclude) {
            continue;
        }
        if let Some(x) = jw::polish(f, r, 1e-4) {
            out.push(x);
        } else if p.derivative().eval(r).abs() * r <= 1e-6 * abs_scale(p, r) {
            // A tangency (double root): no sign change, keep the polished polynomial root.
            out.push(r);
        }
    }
    for w in grid.windows(2) {
        let (a, b) = (w[0], w[1]);
        if exclude
            .iter()
            .any(|&e| e >= a * (1.0 - 1e-6) && e <= b * (1.0 + 1e-6))
        {
            continue;
        }
        let (fa, fb) = (f(a), f(b));
        if fa.is_finite() && fb.is_finite() && fa != 0.0 && fb != 0.0 && fa.signum() != fb.signum()
        {
            let x = jw::bisect(f, a, b, fa);
            if !out.iter().any(|&o| (o - x).abs() <= 1e-9 * x) {
                out.push(x);
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    out
}

/// Every gain crossover (|L| = 1) and every phase crossover (∠L = −180° mod 360°) of `l`, each
/// with its margin: the roots of `|N(jω)|² − |D(jω)|²` and of `Im N(jω)·conj D(jω)`, guarded by
/// a sign scan over `grid` — the same information as python-control's `stability_margins`,
/// without the least phase of [`margins`].
pub fn crossovers(l: &Rooted, grid: &[f64]) -> (Vec<GainCrossover>, Vec<PhaseCrossover>) {
    let (n, d) = (l.tf.num().clone(), l.tf.den().clone());
    let (nr, ni) = jw::split(&n);
    let (dr, di) = jw::split(&d);
    let mut exclude = l.axis_zeros_rad_s();
    exclude.extend(&l.axis_poles_rad_s());
    // Gain crossovers.
    let mag_poly = &(&(&nr * &nr) + &(&ni * &ni)) - &(&(&dr * &dr) + &(&di * &di));
    // Only the sign of each function matters to the scan and the bisection: `|L|² − 1` has
    // the sign of `ln|L|` (`ln|L|` itself where `|L|²` overflows), and `Im L/(|Re L| + |Im L|)`
    // that of `sin ∠L` — neither needs `hypot` or `atan2`.
    let log_mag = |w: f64| {
        let v = l.eval(w);
        let q = v.norm_sqr();
        if q.is_finite() {
            q - 1.0
        } else {
            v.norm().ln()
        }
    };
    let gain_crossovers: Vec<GainCrossover> = roots_of(&mag_poly, &log_mag, grid, &exclude)
        .into_iter()
        .map(|w| {
            let v = l.eval(w);
            GainCrossover {
                omega_rad_s: w,
                phase_deg: l.phase_rad(w) * DEG_PER_RAD,
                phase_margin_deg: (v.arg() * DEG_PER_RAD).rem_euclid(360.0) - 180.0,
            }
        })
        .collect();

    // Phase crossovers: Im(N conj D) = N_im D_re − N_re D_im.
    let im_poly = &(&ni * &dr) - &(&nr * &di);
    let sin_phase = |w: f64| {
        let v = l.eval(w);
        v.im / (v.re.abs() + v.im.abs())
    };
    // ω = 0 counts when L(0) is finite and negative (a type-0 loop starting on the negative
    // real axis, e.g. with an open-loop pole in the right half-plane), as in python-control.
    let at_zero = (d.coeff(0) != 0.0 && n.coeff(0) / d.coeff(0) < 0.0).then_some(0.0);
    let phase_crossovers: Vec<PhaseCrossover> = at_zero
        .into_iter()
        .chain(roots_of(&im_poly, &sin_phase, grid, &exclude))
        .filter(|&w| l.eval(w).re < 0.0)
        .map(|w| {
            let m = l.eval(w).norm();
            PhaseCrossover {
                omega_rad_s: w,
                magnitude: m,
                phase_deg: l.phase_rad(w) * DEG_PER_RAD,
                gain_margin: 1.0 / m,
                gain_margin_db: -20.0 * m.log10(),
            }
        })
        .collect();

    (gain_crossovers, phase_crossovers)
}

/// The crossovers, margins and least phase of the loop `l` over the frequency range `range`
/// (rad/s); `grid` is a grid over that range (see [`super::response::adaptive_grid`]) used for
/// the guard scan and the least phase at the ends.
pub fn margins(l: &Rooted, grid: &[f64]) -> Margins {
    let (n, d) = (l.tf.num().clone(), l.tf.den().clone());
    let (nr, ni) = jw::split(&n);
    let (dr, di) = jw::split(&d);
    let axis_zeros = l.axis_zeros_rad_s();
    let axis_poles = l.axis_poles_rad_s();
    let mut exclude = axis_zeros.clone();
    exclude.extend(&axis_poles);
    let (gain_crossovers, phase_crossovers) = crossovers(l, grid);

    // Least phase: stationary points and the ends of the grid.
    let (dnr, dni) = (nr.derivative(), ni.derivative());
    let (ddr, ddi) = (dr.derivative(), di.derivative());
    let n2 = &(&nr * &nr) + &(&ni * &ni);
    let d2 = &(&dr * &dr) + &(&di * &di);
    let stat_poly =
        &(&(&(&nr * &dni) - &(&ni * &dnr)) * &d2) - &(&(&(&dr * &ddi) - &(&di * &ddr)) * &n2);
    let slope = |w: f64| phase_slope(&n, &d, w);
    let (lo, hi) = (grid[0], grid[grid.len() - 1]);
    let mut best = (f64::INFINITY, f64::NAN, false);
    for w in roots_of(&stat_poly, &slope, grid, &exclude) {
        if w < lo || w > hi {
            continue;
        }
        let p = l.phase_rad(w) * DEG_PER_RAD;
        if p < best.0 {
            best = (p, w, true);
        }
    }
    for w in [lo, hi] {
        let p = l.phase_rad(w) * DEG_PER_RAD;
        if p < best.0 - 1e-9 {
            best = (p, w, false);
        }
    }

    Margins {
        gain_crossovers,
        phase_crossovers,
        min_phase_deg: best.0,
        min_phase_rad_s: best.1,
        min_phase_is_stationary: best.2,
        axis_zeros_rad_s: axis_zeros,
        axis_poles_rad_s: axis_poles,
    }
}

/// A plain guard grid over `range` (rad/s): 40 log-spaced points per decade plus `l`'s
/// characteristic frequencies inside it. The crossovers and stationary points come from
/// polynomial roots; the grid only guards against a root the eigenvalue solver missed, and
/// gives the range's ends, so it needs none of the adaptive grid's refinement (which is for
/// plotting).
pub fn guard_grid(l: &Rooted, range: (f64, f64)) -> Vec<f64> {
    let (lo, hi) = range;
    let decades = (hi / lo).log10();
    let n = super::response::base_intervals(range, 40.0);
    let mut grid: Vec<f64> = (0..=n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .chain(l.characteristic_frequencies())
        .filter(|w| w.is_finite() && *w >= lo && *w <= hi)
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-13 * b.abs());
    grid
}

/// [`crossovers`] on the [`guard_grid`] of `l`'s default range (see [`super::response`]).
pub fn crossovers_default(l: &Rooted) -> (Vec<GainCrossover>, Vec<PhaseCrossover>) {
    let range = super::response::frequency_range(std::slice::from_ref(l), &[]);
    crossovers(l, &guard_grid(l, range))
}

/// [`margins`] on the [`guard_grid`] of `l`'s default range (see [`super::response`]).
pub fn margins_default(l: &Rooted) -> Margins {
    let range = super::response::frequency_range(std::slice::from_ref(l), &[]);
    margins(l, &guard_grid(l, range))
}
