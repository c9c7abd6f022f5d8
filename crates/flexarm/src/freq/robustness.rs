//! Robustness of a loop beyond its gain and phase margins: the delay margin at every gain
//! crossover, the sensitivity and complementary-sensitivity peaks, the disk margins that follow
//! from the sensitivity peak, the closed-loop bandwidth and resonant peak — each from a
//! polynomial, not read off a grid.
//!
//! With `L = N/D` under negative unity feedback and `χ = D + N` (the characteristic
//! polynomial), `S = 1/(1 + L) = D/χ` and `T = L/(1 + L) = N/χ`. For a real polynomial `p`,
//! `|p(jω)|² = p_re(ω)² + p_im(ω)²` (see [`super::jw`]) is even in ω, so it is a polynomial
//! `P(x)` in `x = ω²`. Then
//! ```text
//! |S(jω)|² = D̂(x)/χ̂(x),    |T(jω)|² = N̂(x)/χ̂(x)          (hats: |·(jω)|² in x = ω²)
//! d/dω = 2ω d/dx, so for ω > 0:   d|S|²/dω = 0  ⇔  D̂'(x) χ̂(x) − D̂(x) χ̂'(x) = 0,
//!                                 d|T|²/dω = 0  ⇔  N̂'(x) χ̂(x) − N̂(x) χ̂'(x) = 0.
//! ```
//! The peaks `Ms = sup |S|` and `Mt = sup |T|` are the largest of the values at the positive
//! real roots `x` of those polynomials (each polished by bisection on
//! `d/dω ln|·|² = 2ω (P̂'/P̂ − χ̂'/χ̂)`, and guarded by a sign scan on the guard grid as the
//! crossovers are), at ω = 0 and at ω → ∞ (the limit of the leading coefficients). The value at
//! a stationary point is insensitive to its location to first order, so the peak is accurate to
//! rounding even where the location is only accurate to √ε.
//!
//! The peaks are those of the frequency responses of `S` and `T`; they are the H∞ norms only
//! when the closed loop is stable (otherwise they are still reported, but mean little).
//!
//! - **Delay margin** at a gain crossover ω_c with phase margin PM (rad): a delay `τ` turns
//!   `L(jω_c)` by `−ω_c τ`, so the smallest `τ ≥ 0` that puts it on −1 is
//!   `τ = (PM mod 2π)/ω_c` — for a non-positive PM (the crossover already past −1, an unstable
//!   or conditionally stable loop) the delay has to turn it a full turn less the overshoot,
//!   `(PM + 2π)/ω_c`, as MATLAB's `allmargin` reports it. No gain crossover: no delay moves
//!   `L` onto −1 (|L| ≠ 1 everywhere), the margin is +∞ (`min_delay_margin_s` is `None`).
//! - **Disk margins from Ms**: `|1 + L| ≥ 1/Ms` everywhere, so a gain `k` on the loop keeps
//!   the Nyquist curve off −1 for `k ∈ [Ms/(Ms+1), Ms/(Ms−1)]`, and a phase rotation `φ` for
//!   `|φ| ≤ 2 asin(1/(2Ms))`.
//! - **Bandwidth**: the first ω > 0 where `|T(jω)|` falls to `r |T(0)|` with
//!   `r = 10^(−3/20)` ([`BANDWIDTH_DROP_DB`] = −3 dB exactly, as MATLAB's and python-control's
//!   `bandwidth` define it; the half-power point 1/√2 is −3.0103 dB and lies about 0.4 %
//!   higher in ω on the paper's loops), the smallest positive root of `N̂(x) − r²|T(0)|² χ̂(x)`
//!   where `|T|` falls through the level; `None` when `T(0) = 0` or `|T|` never falls that far.
//!   The resonant peak is `20 log₁₀ Mt` (dB).
//!
//! ```
//! use flexarm::feedback::{FeedbackScheme, TipFeedback};
//! // The paper's double lead (Fig. 11): PM 46.8° at 12.87 rad/s, so 63.5 ms of delay.
//! let lp = TipFeedback::new(flexarm::paper::apparatus(), FeedbackScheme::PAPER_DOUBLE_LEAD).unwrap();
//! let r = lp.analyze().unwrap().robustness;
//! assert!((r.min_delay_margin_s.unwrap() - 0.063511).abs() < 1e-6);
//! assert!((r.sensitivity_peak.value - 1.273802).abs() < 1e-6); // python-control: 1.2738024
//! assert!((r.bandwidth_rad_s.unwrap() - 2.261625).abs() < 1e-6);
//! ```

use super::jw;
use crate::lti::{Poly, Tf};

/// The drop of `|T|` from its low-frequency value that defines the bandwidth (dB).
pub const BANDWIDTH_DROP_DB: f64 = -3.0;

/// A peak of a closed-loop magnitude.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Peak {
    /// `sup |·(jω)|`; `+∞` when the closed loop has a pole on the imaginary axis.
    pub value: f64,
    /// Where it is attained (rad/s): a stationary point, 0, or `+∞` when the supremum is the
    /// high-frequency limit (JSON `null`).
    pub omega_rad_s: f64,
}

/// The gain interval of a disk margin: factors on the loop gain that keep the loop off −1.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DiskGainInterval {
    /// `Ms/(Ms + 1)`.
    pub lo: f64,
    /// `Ms/(Ms − 1)`; `None` for `Ms ≤ 1` (every larger gain).
    pub hi: Option<f64>,
}

/// A transfer function as ascending coefficients, for another tool to pick up.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Coefficients {
    /// Numerator, ascending powers of s.
    pub num: Vec<f64>,
    /// Denominator, ascending powers of s.
    pub den: Vec<f64>,
}

impl From<&Tf> for Coefficients {
    fn from(t: &Tf) -> Self {
        Self {
            num: t.num().coeffs().to_vec(),
            den: t.den().coeffs().to_vec(),
        }
    }
}

/// Delay margins, sensitivity peaks, disk margins and bandwidth of a loop (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Robustness {
    /// The delay margin at every gain crossover, in the order of the crossovers (s).
    pub delay_margins_s: Vec<f64>,
    /// The smallest of them (s); `None` (+∞) when there is no gain crossover.
    pub min_delay_margin_s: Option<f64>,
    /// `Ms = sup |1/(1 + L(jω))|`.
    pub sensitivity_peak: Peak,
    /// `Mt = sup |L/(1 + L)|`.
    pub complementary_sensitivity_peak: Peak,
    /// The disk gain margin from Ms.
    pub disk_gain_margin: DiskGainInterval,
    /// The disk phase margin from Ms, `2 asin(1/(2Ms))` (rad).
    pub disk_phase_margin_rad: f64,
    /// `|T(0)|`, the low-frequency value the bandwidth is measured from.
    pub closed_loop_dc_gain: f64,
    /// The −3 dB bandwidth of `T` (rad/s).
    pub bandwidth_rad_s: Option<f64>,
    /// `20 log₁₀ Mt` (dB).
    pub resonant_peak_db: f64,
    /// `L(s)`.
    pub open_loop: Coefficients,
    /// `T(s) = N/(D + N)`.
    pub closed_loop: Coefficients,
}

/// `|p(jω)|²` as a polynomial in `x = ω²`.
pub fn magnitude_squared_in_x(p: &Poly) -> Poly {
    let (re, im) = jw::split(p);
    let m = &(&re * &re) + &(&im * &im);
    Poly::new(m.coeffs().iter().step_by(2).copied().collect())
}

/// `lim_{ω→∞} |a(jω)/b(jω)|`.
fn limit_at_infinity(a: &Poly, b: &Poly) -> f64 {
    match a.degree().cmp(&b.degree()) {
        std::cmp::Ordering::Less => 0.0,
        std::cmp::Ordering::Equal => (a.leading() / b.leading()).abs(),
        std::cmp::Ordering::Greater => f64::INFINITY,
    }
}

/// The supremum over ω ≥ 0 of `|a(jω)/b(jω)|`, from the stationary points of its square in
/// `x = ω²` (module docs), ω = 0 and ω → ∞; `grid` guards the polynomial roots.
pub fn peak(a: &Poly, b: &Poly, grid: &[f64]) -> Peak {
    let (ax, bx) = (magnitude_squared_in_x(a), magnitude_squared_in_x(b));
    let (dax, dbx) = (ax.derivative(), bx.derivative());
    let stat = &(&dax * &bx) - &(&ax * &dbx);
    // d/dω ln(|a|²/|b|²) up to the factor 2ω > 0.
    let slope = |w: f64| {
        let x = w * w;
        dax.eval(x) / ax.eval(x) - dbx.eval(x) / bx.eval(x)
    };
    let value = |w: f64| (jw::at(a, w) / jw::at(b, w)).norm();
    let mut cands: Vec<f64> = Vec::new();
    for x in jw::positive_real_roots(&stat, 1e-5) {
        let w = x.sqrt();
        cands.push(jw::polish(&slope, w, 1e-4).unwrap_or(w));
    }
    for p in grid.windows(2) {
        let (fa, fb) = (slope(p[0]), slope(p[1]));
        if fa.is_finite() && fb.is_finite() && fa != 0.0 && fb != 0.0 && fa.signum() != fb.signum()
        {
            cands.push(jw::bisect(&slope, p[0], p[1], fa));
        }
    }
    let mut best = Peak {
        value: limit_at_infinity(a, b),
        omega_rad_s: f64::INFINITY,
    };
    let at0 = if b.coeff(0) != 0.0 {
        (a.coeff(0) / b.coeff(0)).abs()
    } else if a.coeff(0) != 0.0 {
        f64::INFINITY
    } else {
        // 0/0 at ω = 0: the limit is the ratio of the lowest non-zero coefficients.
        value(1e-12 * grid.first().copied().unwrap_or(1.0))
    };
    if at0 > best.value {
        best = Peak {
            value: at0,
            omega_rad_s: 0.0,
        };
    }
    for w in cands {
        let v = value(w);
        let v = if v.is_nan() { f64::INFINITY } else { v };
        if v > best.value {
            best = Peak {
                value: v,
                omega_rad_s: w,
            };
        }
    }
    best
}

/// The first ω > 0 where `|a(jω)/b(jω)|` falls to `level` (from above), the smallest positive
/// root of `â(x) − level² b̂(x)` where it changes sign, polished on `|a/b|² − level²`.
pub fn first_fall_to(a: &Poly, b: &Poly, level: f64, grid: &[f64]) -> Option<f64> {
    let (ax, bx) = (magnitude_squared_in_x(a), magnitude_squared_in_x(b));
    let p = &ax - &bx.scale(level * level);
    // The sign of `ln|a/b| − ln level` without `hypot`/`ln`: `|a/b|² − level²` (the
    // logarithm itself only where the square overflows).
    let f = |w: f64| {
        let v = jw::at(a, w) / jw::at(b, w);
        let q = v.norm_sqr();
        if q.is_finite() {
            q - level * level
        } else {
            v.norm().ln() - level.ln()
        }
    };
    let mut cands: Vec<f64> = jw::positive_real_roots(&p, 1e-5)
        .into_iter()
        .filter_map(|x| jw::polish(&f, x.sqrt(), 1e-4))
        .collect();
    for g in grid.windows(2) {
        let (fa, fb) = (f(g[0]), f(g[1]));
        if fa > 0.0 && fb < 0.0 {
            cands.push(jw::bisect(&f, g[0], g[1], fa));
            break;
        }
    }
    // A crossing from above: f > 0 just below it.
    cands
        .into_iter()
        .filter(|&w| f(w * (1.0 - 1e-6)) > 0.0)
        .min_by(f64::total_cmp)
}

/// The robustness of `l` (module docs): `crossovers` are `(ω_c, PM in rad)` of its gain
/// crossovers, `grid` the guard grid.
pub fn robustness(l: &Tf, crossovers: &[(f64, f64)], grid: &[f64]) -> Robustness {
    use std::f64::consts::TAU;
    let (n, d) = (l.num(), l.den());
    let chi = n + d;
    let delay_margins_s: Vec<f64> = crossovers
        .iter()
        .map(|&(w, pm)| pm.rem_euclid(TAU) / w)
        .collect();
    let min_delay_margin_s = delay_margins_s.iter().copied().min_by(f64::total_cmp);
    let ms = peak(d, &chi, grid);
    let mt = peak(n, &chi, grid);
    let t0 = if chi.coeff(0) != 0.0 {
        (n.coeff(0) / chi.coeff(0)).abs()
    } else {
        f64::NAN
    };
    let bandwidth_rad_s = (t0.is_finite() && t0 > 0.0)
        .then(|| first_fall_to(n, &chi, t0 * 10f64.powf(BANDWIDTH_DROP_DB / 20.0), grid))
        .flatten();
    let closed = Tf::from_polys(n.clone(), chi.clone())
        .map(|t| Coefficients::from(&t))
        .unwrap_or(Coefficients {
            num: n.coeffs().to_vec(),
            den: chi.coeffs().to_vec(),
        });
    Robustness {
        delay_margins_s,
        min_delay_margin_s,
        disk_gain_margin: DiskGainInterval {
            lo: ms.value / (ms.value + 1.0),
            hi: (ms.value > 1.0).then(|| ms.value / (ms.value - 1.0)),
        },
        disk_phase_margin_rad: 2.0 * (1.0 / (2.0 * ms.value)).min(1.0).asin(),
        sensitivity_peak: ms,
        complementary_sensitivity_peak: mt,
        closed_loop_dc_gain: t0,
        bandwidth_rad_s,
        resonant_peak_db: 20.0 * mt.value.log10(),
        open_loop: Coefficients::from(l),
        closed_loop: closed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn grid(lo: f64, hi: f64) -> Vec<f64> {
        (0..=400)
            .map(|i| lo * (hi / lo).powf(i as f64 / 400.0))
            .collect()
    }

    /// The closed forms of the integrator loop `K/s`: PM = 90° at ω_c = K, so the delay margin
    /// is π/(2K); `S = s/(s + K)` rises to 1 at ∞, `T = K/(s + K)` falls from 1, bandwidth
    /// `K √(10^0.3 − 1)` (−3 dB exactly).
    #[test]
    fn integrator_loop_closed_forms() {
        for k in [0.3, 3.4, 50.0] {
            let l = Tf::new(vec![k], vec![0.0, 1.0]).unwrap();
            let r = robustness(&l, &[(k, PI / 2.0)], &grid(1e-3, 1e4));
            assert!((r.delay_margins_s[0] - PI / (2.0 * k)).abs() <= 1e-15 * (1.0 + 1.0 / k));
            assert_eq!(r.sensitivity_peak.value, 1.0);
            assert_eq!(r.sensitivity_peak.omega_rad_s, f64::INFINITY);
            assert_eq!(r.complementary_sensitivity_peak.value, 1.0);
            assert_eq!(r.complementary_sensitivity_peak.omega_rad_s, 0.0);
            let bw = r.bandwidth_rad_s.unwrap();
            let exact = k * (10f64.powf(0.3) - 1.0).sqrt();
            assert!((bw - exact).abs() <= 1e-12 * k, "{bw} vs {exact}");
            assert_eq!(r.disk_gain_margin.hi, None);
            assert!((r.disk_phase_margin_rad - PI / 3.0).abs() < 1e-15);
        }
    }

    /// First-order loops `K/(s + a)`: stable (a > 0) `|S|² = (ω² + a²)/(ω² + (a+K)²)` rises to
    /// Ms = 1 at ∞, `T = K/(s + a + K)` has Mt = K/(a+K) at 0 and bandwidth
    /// `(a + K) √(10^0.3 − 1)`; unstable
    /// open loop `K/(s − a)` with a < K < 2a: `|S|² = (ω² + a²)/(ω² + (K−a)²)` falls from
    /// Ms = a/(K − a) at ω = 0.
    #[test]
    fn first_order_loop_closed_forms() {
        let (k, a) = (4.0, 1.5);
        let l = Tf::new(vec![k], vec![a, 1.0]).unwrap();
        let r = robustness(&l, &[], &grid(1e-3, 1e4));
        assert_eq!(r.sensitivity_peak.value, 1.0);
        assert!((r.complementary_sensitivity_peak.value - k / (a + k)).abs() < 1e-15);
        let exact = (a + k) * (10f64.powf(0.3) - 1.0).sqrt();
        assert!((r.bandwidth_rad_s.unwrap() - exact).abs() < 1e-12 * (a + k));
        assert_eq!(r.min_delay_margin_s, None);
        let (k, a) = (3.0, 2.0);
        let l = Tf::new(vec![k], vec![-a, 1.0]).unwrap();
        let r = robustness(&l, &[], &grid(1e-3, 1e4));
        assert!((r.sensitivity_peak.value - a / (k - a)).abs() < 1e-15);
        assert_eq!(r.sensitivity_peak.omega_rad_s, 0.0);
        let ms = r.sensitivity_peak.value;
        assert!((r.disk_gain_margin.lo - ms / (ms + 1.0)).abs() < 1e-15);
        assert!((r.disk_gain_margin.hi.unwrap() - ms / (ms - 1.0)).abs() < 1e-15);
    }

    /// `K/(s(s + a))`: the stationary point of |S|² is interior; against a dense scan.
    #[test]
    fn second_order_loop_peak_against_a_scan() {
        let (k, a) = (10.0, 1.0);
        let l = Tf::new(vec![k], vec![0.0, a, 1.0]).unwrap();
        let r = robustness(&l, &[], &grid(1e-3, 1e4));
        let s = |w: f64| {
            let v = l.freq_response(w);
            (1.0 / (1.0 + v)).norm()
        };
        let scan = (0..200_000)
            .map(|i| 1.0 + 9.0 * i as f64 / 200_000.0)
            .map(s)
            .fold(0.0f64, f64::max);
        let ms = r.sensitivity_peak.value;
        assert!(ms >= scan && ms - scan < 1e-9, "{ms} vs {scan}");
        assert!((s(r.sensitivity_peak.omega_rad_s) - ms).abs() < 1e-15);
    }
}
