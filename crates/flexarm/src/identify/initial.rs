//! Starting values that need no guess. Only integrals and sums of the data are taken; nothing
//! measured is differentiated.
//!
//! * **Servo** ([`servo`]): `τ_d ẍ + ẋ = G(u − x)` from rest, integrated twice:
//!   `τ_d (x − x₀) + ∫(x − x₀) = G ∬(u − x)`, linear in `(τ_d, G)`: least squares over every
//!   sample (trapezoidal integrals, the command integrated as the hold reads it).
//! * **Arm frequency** ([`arm`]): the peak of the Hann-windowed DFT `|Σ wₖ dₖ e^{−iωtₖ}|` of
//!   the oscillating signal `d` (the deflection, or arm − servo, or the acceleration), evaluated
//!   directly at the sample times (uniform or not) on a grid, then refined by golden-section
//!   search: the damped frequency `ω_d'`. Taken on the free decay (after the command's last
//!   change) when it is long enough, detrended.
//! * **Arm damping** ([`log_decrement`], else [`half_power_bandwidth`]; both public, to compare
//!   with the fit): the envelope by demodulation at `ω_d'` over windows of one period,
//!   `A_j = |2/N_j Σ dₖ e^{−iω_d' tₖ}|`; `ln A_j = a − σ t_j` by least squares (weights `A_j²`,
//!   windows above a tenth of the largest), `ω_a = √(ω_d'² + σ²)`, `ζ_a = σ/ω_a` (log
//!   decrement). Fewer than three windows: the half-power bandwidth of the spectral peak,
//!   `ζ_a ≈ Δω/(2ω_a)`.

use std::f64::consts::PI;

/// `(τ_d, G)` from the servo channel `x` and the command segments.
pub(crate) fn servo(t: &[f64], segs: &[(f64, f64)], x: &[f64]) -> Option<(f64, f64)> {
    let n = t.len();
    let x0 = x[0];
    // i1 = ∫(x − x0), i2 = ∬(u − x).
    let (mut i1, mut i2, mut e_int) = (0.0, 0.0, 0.0);
    let (mut saa, mut sac, mut scc, mut sab, mut scb) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        if k > 0 {
            let h = t[k] - t[k - 1];
            i1 += 0.5 * h * (x[k] + x[k - 1] - 2.0 * x0);
            let e_prev = e_int;
            e_int += 0.5 * h * (segs[k - 1].0 + segs[k - 1].1 - x[k] - x[k - 1]);
            i2 += 0.5 * h * (e_int + e_prev);
        }
        // τ a − G c = −b with a = x − x0, b = i1, c = i2.
        let (a, b, c) = (x[k] - x0, i1, i2);
        saa += a * a;
        sac += a * c;
        scc += c * c;
        sab += a * b;
        scb += c * b;
    }
    // Normal equations of [a, −c][τ, G]ᵀ = −b.
    let det = saa * scc - sac * sac;
    if det.abs() <= 1e-300 {
        return None;
    }
    // Solve [saa, −sac; −sac, scc] [τ; G] = [−sab; scb].
    let g = (saa * scb - sac * sab) / det;
    let tau_ls = (-sab * scc + sac * scb) / det;
    if !(g.is_finite() && g > 0.0) {
        return None;
    }
    // τ_d is weakly determined by a smooth response; where the fit gives a non-positive value,
    // start from a drive ten times faster than the loop (1/τ_d = 10 G).
    let tau = if tau_ls.is_finite() && tau_ls > 0.0 {
        tau_ls
    } else {
        0.1 / g
    };
    Some((tau, g))
}

/// `(ω_a, ζ_a)` from the oscillating signal `d` and the command `u` (samples): the log
/// decrement, else the half-power bandwidth (module docs).
pub(crate) fn arm(t: &[f64], u: &[f64], d: &[f64]) -> Option<(f64, f64)> {
    let sp = Spectrum::new(t, u, d)?;
    let sigma = sp.decay_rate().or_else(|| sp.half_power_rate())?;
    Some(sp.modal(sigma))
}

/// The classical log-decrement estimate of the arm's mode (a starting value of
/// [`identify`](super::identify), exposed to compare with the fit): the damped frequency
/// `ω_d'` from the spectral peak of `d` on its free decay (after the command's last change),
/// the decay rate `σ` from the envelope's logarithm, `ω_a = √(ω_d'² + σ²)`, `ζ_a = σ/ω_a`.
/// `t` (s), `u` the command (any unit), `d` the oscillating signal (a deflection, arm − servo
/// or the tip acceleration) at the same samples.
///
/// `None` when the decay shows fewer than three one-period windows above a tenth of the
/// largest, or no positive decay.
pub fn log_decrement(t: &[f64], u: &[f64], d: &[f64]) -> Option<ModalEstimate> {
    let sp = Spectrum::new(t, u, d)?;
    let (w, z) = sp.modal(sp.decay_rate()?);
    Some(ModalEstimate {
        omega_a_rad_s: w,
        damping_ratio: z,
    })
}

/// The classical half-power-bandwidth estimate of the arm's mode: the spectral peak of `d` on
/// its free decay (Hann-windowed DFT at the sample times), `ζ_a ≈ Δω/(2ω_a)` with `Δω` the width
/// where the magnitude is above `1/√2` of the peak. The window's own main lobe (its half-power
/// width about `1.44·2π/T` for a record of length T) widens the peak: for a lightly damped arm on a
/// record shorter than its decay time this overestimates ζ_a many times (docs/identification.md).
/// Arguments as [`log_decrement`].
pub fn half_power_bandwidth(t: &[f64], u: &[f64], d: &[f64]) -> Option<ModalEstimate> {
    let sp = Spectrum::new(t, u, d)?;
    let (w, z) = sp.modal(sp.half_power_rate()?);
    Some(ModalEstimate {
        omega_a_rad_s: w,
        damping_ratio: z,
    })
}

/// A classical estimate of the arm's mode ([`log_decrement`], [`half_power_bandwidth`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalEstimate {
    /// ω_a (rad/s).
    pub omega_a_rad_s: f64,
    /// ζ_a.
    pub damping_ratio: f64,
}

/// The detrended free decay with its Hann window, and the damped frequency of its peak.
struct Spectrum {
    ts: Vec<f64>,
    ds: Vec<f64>,
    win: Vec<f64>,
    wd: f64,
    peak: f64,
}

impl Spectrum {
    fn new(t: &[f64], u: &[f64], d: &[f64]) -> Option<Self> {
        let n = t.len();
        if n < 2 || u.len() != n || d.len() != n {
            return None;
        }
        let range = u.iter().fold(0.0f64, |a, &x| a.max((x - u[0]).abs()));
        let last_change = (1..n)
            .rev()
            .find(|&k| (u[k] - u[k - 1]).abs() > 1e-9 * range.max(1e-300))
            .unwrap_or(0);
        let start = if n - last_change >= 64 {
            last_change
        } else {
            0
        };
        let (ts, ds) = detrend(&t[start..], &d[start..]);
        let m = ts.len();
        if m < 16 {
            return None;
        }
        let span = ts[m - 1] - ts[0];
        let mean_h = span / (m - 1) as f64;
        let (w_lo, w_hi) = (2.0 * PI * 2.0 / span, 2.0 * PI * 0.25 / mean_h);
        if w_lo >= w_hi {
            return None;
        }
        let win: Vec<f64> = ts
            .iter()
            .map(|&x| (PI * (x - ts[0]) / span).sin().powi(2))
            .collect();
        let mut sp = Self {
            ts,
            ds,
            win,
            wd: 0.0,
            peak: 0.0,
        };
        // A log-spaced grid, then golden-section search around the best point.
        const GRID: usize = 400;
        let ratio = (w_hi / w_lo).powf(1.0 / (GRID - 1) as f64);
        let mut best = (0, 0.0);
        let grid: Vec<f64> = (0..GRID).map(|i| w_lo * ratio.powi(i as i32)).collect();
        for (i, &w) in grid.iter().enumerate() {
            let v = sp.mag(w);
            if v > best.1 {
                best = (i, v);
            }
        }
        let (mut a, mut b) = (
            grid[best.0.saturating_sub(1)],
            grid[(best.0 + 1).min(GRID - 1)],
        );
        let gr = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..60 {
            let (c, e) = (b - gr * (b - a), a + gr * (b - a));
            if sp.mag(c) > sp.mag(e) {
                b = e;
            } else {
                a = c;
            }
        }
        sp.wd = 0.5 * (a + b);
        sp.peak = sp.mag(sp.wd);
        (sp.wd.is_finite() && sp.peak > 0.0).then_some(sp)
    }

    /// `|Σ wₖ dₖ e^{−iωtₖ}|`.
    fn mag(&self, w: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for k in 0..self.ts.len() {
            let (s, c) = (w * self.ts[k]).sin_cos();
            re += self.win[k] * self.ds[k] * c;
            im -= self.win[k] * self.ds[k] * s;
        }
        (re * re + im * im).sqrt()
    }

    /// `(ω_a, ζ_a)` from the damped frequency and a decay rate σ.
    fn modal(&self, sigma: f64) -> (f64, f64) {
        let omega = (self.wd * self.wd + sigma * sigma).sqrt();
        (omega, (sigma / omega).max(1e-4))
    }

    /// σ from the envelope: demodulation at `ω_d'` over windows of one period, then
    /// `ln A_j = a − σ t_j` by least squares (weights `A_j²`, windows above a tenth of the
    /// largest). `None` with fewer than three windows or no positive decay.
    fn decay_rate(&self) -> Option<f64> {
        let (ts, ds, wd) = (&self.ts, &self.ds, self.wd);
        let m = ts.len();
        let period = 2.0 * PI / wd;
        let mut env: Vec<(f64, f64)> = Vec::new();
        let mut k0 = 0;
        while k0 < m {
            let t_end = ts[k0] + period;
            let mut k1 = k0;
            let (mut re, mut im, mut tc) = (0.0, 0.0, 0.0);
            while k1 < m && ts[k1] < t_end {
                let (s, c) = (wd * ts[k1]).sin_cos();
                re += ds[k1] * c;
                im -= ds[k1] * s;
                tc += ts[k1];
                k1 += 1;
            }
            let cnt = (k1 - k0) as f64;
            if (k1 < m || ts[m - 1] - ts[k0] > 0.9 * period) && cnt >= 4.0 {
                env.push((tc / cnt, 2.0 * (re * re + im * im).sqrt() / cnt));
            }
            k0 = k1.max(k0 + 1);
        }
        let amax = env.iter().fold(0.0f64, |a, e| a.max(e.1));
        let pts: Vec<(f64, f64)> = env
            .into_iter()
            .filter(|e| e.1 > 0.1 * amax && e.1 > 0.0)
            .collect();
        if pts.len() < 3 {
            return None;
        }
        // Weighted least squares of ln A = a − σ t with weights A².
        let (mut sw, mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(tt, aa) in &pts {
            let w = aa * aa;
            let y = aa.ln();
            sw += w;
            st += w * tt;
            sy += w * y;
            stt += w * tt * tt;
            sty += w * tt * y;
        }
        let den = sw * stt - st * st;
        let sigma = (den > 0.0).then(|| -(sw * sty - st * sy) / den)?;
        (sigma.is_finite() && sigma > 0.0).then_some(sigma)
    }

    /// σ from the half-power bandwidth: `Δω/2 = ζ ω`.
    fn half_power_rate(&self) -> Option<f64> {
        let wd = self.wd;
        let target = self.peak / 2f64.sqrt();
        let step = wd / 2000.0;
        let mut lo = wd;
        while lo > 0.5 * wd && self.mag(lo) > target {
            lo -= step;
        }
        let mut hi = wd;
        while hi < 1.5 * wd && self.mag(hi) > target {
            hi += step;
        }
        let sigma = 0.5 * (hi - lo);
        sigma.is_finite().then_some(sigma)
    }
}

/// `(t − t₀, d − fitted line)`.
fn detrend(t: &[f64], d: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = t.len() as f64;
    let t0 = t[0];
    let tm = t.iter().map(|x| x - t0).sum::<f64>() / m;
    let dm = d.iter().sum::<f64>() / m;
    let (mut stt, mut std_) = (0.0, 0.0);
    for (x, y) in t.iter().zip(d) {
        stt += (x - t0 - tm).powi(2);
        std_ += (x - t0 - tm) * (y - dm);
    }
    let slope = if stt > 0.0 { std_ / stt } else { 0.0 };
    let ts: Vec<f64> = t.iter().map(|x| x - t0).collect();
    let ds = ts
        .iter()
        .zip(d)
        .map(|(x, y)| y - dm - slope * (x - tm))
        .collect();
    (ts, ds)
}
