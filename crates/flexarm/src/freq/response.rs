//! Frequency responses on an adaptively refined grid, with a continuously unwrapped phase.
//!
//! ## The phase branch
//! With `L(s) = k·Π(s − z_i)/Π(s − p_j)`, the phase along `s = jω`, `ω > 0`, is
//! `φ(ω) = arg k + Σ arg(jω − z_i) − Σ arg(jω − p_j)`, each term on a continuous branch:
//! a left-half-plane root `a + jb` (`a < 0`) gives `atan2(ω − b, −a) ∈ (−90°, 90°)`, a
//! right-half-plane root `π − atan2(ω − b, a) ∈ (90°, 270°)`. A root `jb` **on** the
//! imaginary axis gives `−90°` below `b` and `+90°` above: the contour is indented to the
//! right of it (as in the Nyquist contour), so crossing a zero on the axis raises the phase by
//! 180° and crossing a pole lowers it by 180° — the P-D² term `1 + 0.04 s²` adds +180° at
//! 5 rad/s, as the paper says. The root-based value only selects the branch: the reported
//! phase is `arg L(jω)` evaluated exactly (Horner) plus the multiple of 360° closest to it.
//! The whole curve is then shifted by a multiple of 360° so that its low-frequency asymptote
//! `L ≈ c (jω)^m` has phase `90°·m` (`c > 0`) or `90°·m − 180°` (`c < 0`).
//!
//! ## The grid
//! Logarithmic, from a decade below the smallest non-zero root modulus of the factors to a
//! decade above the largest, 24 points per decade, plus the natural frequency and damped
//! resonance peak `ω_n √(1 − 2ζ²)` of every lightly damped pair, points either side of every
//! root on the imaginary axis, and the caller's special frequencies (crossovers, least phase).
//! It is then refined by inserting geometric midpoints wherever neighbours differ by more than
//! [`MAX_PHASE_STEP_DEG`] in phase or [`MAX_LOG10_MAG_STEP`] in `log₁₀|L|`, for every curve,
//! until no interval violates the thresholds, an interval is narrower than 1e-7 relative
//! (next to a zero or pole on the axis), or [`MAX_POINTS`] is reached.

use crate::lti::{Complex, Poly, Tf};
use crate::DEG_PER_RAD;
use std::f64::consts::PI;

/// Largest phase change between neighbouring grid points after refinement (deg).
pub const MAX_PHASE_STEP_DEG: f64 = 2.0;
/// Largest change of `log₁₀|L|` between neighbouring grid points after refinement (≈ 0.4 dB).
pub const MAX_LOG10_MAG_STEP: f64 = 0.02;
/// Grid size limit.
pub const MAX_POINTS: usize = 40_000;
/// Base grid density (points per decade).
pub const POINTS_PER_DECADE: f64 = 24.0;
/// The most refinement passes of [`adaptive_grid`]. A pass halves (geometrically) every
/// interval that needs it; from the base grid's 10^(1/24) ≈ 1.10 to the 1e-7 floor takes about
/// 20, so the bound never stops a refinement that would finish.
pub const MAX_REFINEMENT_PASSES: usize = 64;
/// The band every frequency range is clipped to (rad/s): 10⁻¹² … 10¹². Compensators are held
/// to 10⁻⁸ … 10⁸ rad/s ([`crate::feedback::CHARACTERISTIC_FREQUENCY_BAND_RAD_S`]), so this only
/// bounds the grid of a loop beyond that (e.g. built in code).
pub const GRID_BAND_RAD_S: (f64, f64) = (1e-12, 1e12);
/// A root `a + jb` counts as lying on the imaginary axis when `|a| ≤ AXIS_TOL·|a + jb|`.
pub const AXIS_TOL: f64 = 1e-7;

/// One sampled frequency response (ω in rad/s, phase in degrees, unwrapped).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FrequencyResponse {
    /// What this is (e.g. `(a) servo G/(1 + τ_d s)`).
    pub label: String,
    /// Frequencies (rad/s), ascending.
    pub omega_rad_s: Vec<f64>,
    /// `|L(jω)|`.
    pub magnitude: Vec<f64>,
    /// `∠L(jω)` (deg), on the continuous branch of the module docs.
    pub phase_deg: Vec<f64>,
    /// `Re L(jω)`.
    pub re: Vec<f64>,
    /// `Im L(jω)`.
    pub im: Vec<f64>,
}

/// A transfer function with its roots, for evaluating the continuous phase.
#[derive(Clone, Debug)]
pub struct Rooted {
    /// The transfer function.
    pub tf: Tf,
    zeros: Vec<Complex>,
    poles: Vec<Complex>,
    /// `arg(num lead / den lead)` plus the 360° shift of the low-frequency normalisation (rad).
    offset_rad: f64,
}

fn on_axis(z: Complex) -> bool {
    z.re.abs() <= AXIS_TOL * z.norm()
}

/// `arg(jω − z)` on the branch of the module docs (rad).
fn branch_arg(omega: f64, z: Complex) -> f64 {
    if z.norm() == 0.0 || on_axis(z) {
        match omega.partial_cmp(&z.im) {
            Some(std::cmp::Ordering::Less) => -PI / 2.0,
            Some(std::cmp::Ordering::Greater) => PI / 2.0,
            _ => 0.0,
        }
    } else if z.re < 0.0 {
        (omega - z.im).atan2(-z.re)
    } else {
        PI - (omega - z.im).atan2(z.re)
    }
}

impl Rooted {
    /// Computes the roots and the branch offset of `tf`.
    pub fn new(tf: &Tf) -> Self {
        let zeros = super::jw::roots(tf.num());
        let poles = super::jw::roots(tf.den());
        let k = tf.num().leading() / tf.den().leading();
        let mut r = Self {
            tf: tf.clone(),
            zeros,
            poles,
            offset_rad: if k < 0.0 { PI } else { 0.0 },
        };
        // Low-frequency normalisation: L ≈ c (jω)^m with m = zeros at 0 − poles at 0.
        let m = tf.num().zero_roots() as f64 - tf.den().zero_roots() as f64;
        let c = tf.num().coeff(tf.num().zero_roots()) / tf.den().coeff(tf.den().zero_roots());
        let target = PI / 2.0 * m - if c < 0.0 { PI } else { 0.0 };
        let eps = 1e-9 * r.smallest_nonzero_root().unwrap_or(1.0);
        let at0 = r.branch_phase(eps);
        r.offset_rad += 2.0 * PI * ((target - at0) / (2.0 * PI)).round();
        r
    }

    /// The zeros.
    pub fn zeros(&self) -> &[Complex] {
        &self.zeros
    }

    /// The poles.
    pub fn poles(&self) -> &[Complex] {
        &self.poles
    }

    fn smallest_nonzero_root(&self) -> Option<f64> {
        self.zeros
            .iter()
            .chain(&self.poles)
            .map(|z| z.norm())
            .filter(|&m| m > 0.0)
            .min_by(f64::total_cmp)
    }

    /// The root-based phase of the module docs (rad), before snapping to the exact value.
    fn branch_phase(&self, omega: f64) -> f64 {
        let z: f64 = self.zeros.iter().map(|&z| branch_arg(omega, z)).sum();
        let p: f64 = self.poles.iter().map(|&p| branch_arg(omega, p)).sum();
        self.offset_rad + z - p
    }

    /// `L(jω)`.
    pub fn eval(&self, omega: f64) -> Complex {
        self.tf.freq_response(omega)
    }

    /// The unwrapped phase at ω (rad): `arg L(jω)` on the continuous branch.
    pub fn phase_rad(&self, omega: f64) -> f64 {
        let exact = self.eval(omega).arg();
        let b = self.branch_phase(omega);
        exact + 2.0 * PI * ((b - exact) / (2.0 * PI)).round()
    }

    /// Frequencies (rad/s, > 0) of the zeros on the imaginary axis.
    pub fn axis_zeros_rad_s(&self) -> Vec<f64> {
        axis_freqs(&self.zeros)
    }

    /// Frequencies (rad/s, > 0) of the poles on the imaginary axis (the integrator's pole at
    /// 0 is not listed).
    pub fn axis_poles_rad_s(&self) -> Vec<f64> {
        axis_freqs(&self.poles)
    }

    /// Characteristic frequencies: non-zero root moduli, and the damped peaks of pairs with
    /// ζ < 1/√2.
    pub fn characteristic_frequencies(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for z in self.zeros.iter().chain(&self.poles) {
            let w = z.norm();
            if w == 0.0 {
                continue;
            }
            out.push(w);
            let zeta = -z.re / w;
            if z.im > 0.0 && zeta.abs() < std::f64::consts::FRAC_1_SQRT_2 {
                out.push(w * (1.0 - 2.0 * zeta * zeta).sqrt());
            }
        }
        out
    }
}

fn axis_freqs(roots: &[Complex]) -> Vec<f64> {
    let mut v: Vec<f64> = roots
        .iter()
        .filter(|z| z.norm() > 0.0 && on_axis(**z) && z.im > 0.0)
        .map(|z| z.im)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    v
}

impl FrequencyResponse {
    /// Samples `tf` at the given frequencies.
    pub fn sample(label: impl Into<String>, tf: &Rooted, omega_rad_s: &[f64]) -> Self {
        let mut r = Self {
            label: label.into(),
            omega_rad_s: omega_rad_s.to_vec(),
            magnitude: Vec::with_capacity(omega_rad_s.len()),
            phase_deg: Vec::with_capacity(omega_rad_s.len()),
            re: Vec::with_capacity(omega_rad_s.len()),
            im: Vec::with_capacity(omega_rad_s.len()),
        };
        for &w in omega_rad_s {
            let v = tf.eval(w);
            r.magnitude.push(v.norm());
            r.phase_deg.push(tf.phase_rad(w) * DEG_PER_RAD);
            r.re.push(v.re);
            r.im.push(v.im);
        }
        r
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.omega_rad_s.is_empty()
    }
}

/// The frequency range `[lo, hi]` (rad/s) covering every characteristic frequency of `tfs`
/// and `extra` with a decade to spare on each side, rounded out to whole decades.
pub fn frequency_range(tfs: &[Rooted], extra: &[f64]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = 0.0f64;
    for w in tfs
        .iter()
        .flat_map(|t| t.characteristic_frequencies())
        .chain(extra.iter().copied())
        .filter(|w| w.is_finite() && *w > 0.0)
    {
        lo = lo.min(w);
        hi = hi.max(w);
    }
    if !lo.is_finite() {
        return (0.01, 100.0);
    }
    let (band_lo, band_hi) = GRID_BAND_RAD_S;
    let lo = 10f64
        .powf((lo / 10.0).log10().floor())
        .clamp(band_lo, band_hi / 10.0);
    let hi = 10f64
        .powf((hi * 10.0).log10().ceil())
        .clamp(lo * 10.0, band_hi);
    (lo, hi)
}

/// The number of base-grid intervals over `(lo, hi)` at `per_decade` points per decade, at
/// least 2 and at most [`MAX_POINTS`] (also for a range that is not finite or not positive).
pub(super) fn base_intervals(range: (f64, f64), per_decade: f64) -> usize {
    let decades = (range.1 / range.0).log10();
    if decades.is_finite() && decades > 0.0 {
        ((decades * per_decade).ceil() as usize).clamp(2, MAX_POINTS)
    } else {
        2
    }
}

/// The adaptively refined grid of the module docs over `range` for all of `tfs`, including
/// `special` frequencies inside the range.
pub fn adaptive_grid(tfs: &[Rooted], special: &[f64], range: (f64, f64)) -> Vec<f64> {
    let (lo, hi) = range;
    let decades = (hi / lo).log10();
    let n = base_intervals(range, POINTS_PER_DECADE);
    let mut grid: Vec<f64> = (0..=n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .collect();
    let mut axis: Vec<f64> = Vec::new();
    for t in tfs {
        grid.extend(t.characteristic_frequencies());
        axis.extend(t.axis_zeros_rad_s());
        axis.extend(t.axis_poles_rad_s());
    }
    for &w in &axis {
        grid.extend([w * (1.0 - 1e-6), w * (1.0 + 1e-6)]);
    }
    grid.extend(special.iter().copied());
    grid.retain(|w| w.is_finite() && *w >= lo && *w <= hi && !is_axis_point(*w, &axis));
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-13 * b.abs());

    let sample = |w: f64| -> Vec<(f64, f64)> {
        tfs.iter()
            .map(|t| (t.phase_rad(w) * DEG_PER_RAD, t.eval(w).norm().log10()))
            .collect()
    };
    let mut vals: Vec<Vec<(f64, f64)>> = grid.iter().map(|&w| sample(w)).collect();
    for _ in 0..MAX_REFINEMENT_PASSES {
        if crate::cancel::requested() {
            break; // `crate::cancel`: the grid of a cancelled analysis is discarded
        }
        let mut new_grid = Vec::with_capacity(grid.len() * 2);
        let mut new_vals = Vec::with_capacity(grid.len() * 2);
        let mut inserted = 0usize;
        for i in 0..grid.len() {
            new_grid.push(grid[i]);
            new_vals.push(vals[i].clone());
            if i + 1 == grid.len() {
                break;
            }
            let (a, b) = (grid[i], grid[i + 1]);
            if b / a - 1.0 < 1e-7 || grid.len() + inserted >= MAX_POINTS {
                continue;
            }
            let jump_inside = axis.iter().any(|&w| w > a && w < b);
            let needs = vals[i].iter().zip(&vals[i + 1]).any(|(p, q)| {
                let dphi = (p.0 - q.0).abs();
                let dmag = (p.1 - q.1).abs();
                (!jump_inside && dphi > MAX_PHASE_STEP_DEG)
                    || (dmag.is_finite() && dmag > MAX_LOG10_MAG_STEP)
            });
            if needs {
                let m = (a * b).sqrt();
                new_grid.push(m);
                new_vals.push(sample(m));
                inserted += 1;
            }
        }
        grid = new_grid;
        vals = new_vals;
        if inserted == 0 || grid.len() >= MAX_POINTS {
            break;
        }
    }
    grid
}

fn is_axis_point(w: f64, axis: &[f64]) -> bool {
    axis.iter().any(|&a| (w - a).abs() <= 1e-12 * a)
}

/// `d∠L(jω)/dω = Re[(N'/N − D'/D)(jω)]` (rad per rad/s).
pub fn phase_slope(num: &Poly, den: &Poly, omega: f64) -> f64 {
    let s = Complex::new(0.0, omega);
    let (n, dn) = num.eval_complex_with_derivative(s);
    let (d, dd) = den.eval_complex_with_derivative(s);
    (dn / n - dd / d).re
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_of_integrator_and_axis_zeros() {
        // (1 + 0.04 s²)/s: −90° below 5 rad/s, +90° above.
        let tf = Tf::new(vec![1.0, 0.0, 0.04], vec![0.0, 1.0]).unwrap();
        let r = Rooted::new(&tf);
        assert!((r.phase_rad(1.0) * DEG_PER_RAD + 90.0).abs() < 1e-12);
        assert!((r.phase_rad(10.0) * DEG_PER_RAD - 90.0).abs() < 1e-12);
        assert_eq!(r.axis_zeros_rad_s().len(), 1);
    }

    #[test]
    fn rhp_zero_starts_at_zero_phase() {
        // (1 − s)/(1 + s): 0° → −180°.
        let tf = Tf::new(vec![1.0, -1.0], vec![1.0, 1.0]).unwrap();
        let r = Rooted::new(&tf);
        assert!(r.phase_rad(1e-6).abs() < 1e-5);
        assert!((r.phase_rad(1.0) * DEG_PER_RAD + 90.0).abs() < 1e-12);
        assert!((r.phase_rad(1e6) * DEG_PER_RAD + 180.0).abs() < 1e-3);
    }

    #[test]
    fn grid_resolves_a_light_resonance() {
        let tf = Tf::new(vec![1.0], vec![1.0, 0.02, 1.0]).unwrap(); // ζ = 0.01, ω_n = 1
        let r = Rooted::new(&tf);
        let g = adaptive_grid(
            std::slice::from_ref(&r),
            &[],
            frequency_range(std::slice::from_ref(&r), &[]),
        );
        let fr = FrequencyResponse::sample("res", &r, &g);
        for i in 1..fr.len() {
            assert!((fr.phase_deg[i] - fr.phase_deg[i - 1]).abs() <= MAX_PHASE_STEP_DEG + 1e-9);
        }
        let peak = fr.magnitude.iter().cloned().fold(0.0, f64::max);
        // Exact peak 1/(2ζ√(1 − ζ²)) = 50.0025; the damped peak is a grid point.
        assert!((peak - 1.0 / (0.02 * (1.0f64 - 1e-4).sqrt())).abs() < 1e-9);
    }
}
