//! Fast frequency response of a transfer function on many frequencies.
//!
//! A transfer function is evaluated as a product of real sections of degree ≤ 2 — the factors
//! it was built from (Eq. 17's (a)–(d) and the compensator), or the pairs of its roots:
//! ```text
//!   L(jω) = K · Π n_i(jω) / Π d_i(jω),   q(jω) = (q₀ − q₂ω²) + j q₁ω   for q = q₀ + q₁s + q₂s²
//! ```
//! The factored form is better conditioned than expanding the polynomials (a resonance at
//! 7.4 rad/s and a lead corner at 371 rad/s do not meet in one coefficient), costs a few
//! multiply-adds per section, and needs one complex division per frequency. Four frequencies
//! are evaluated at once in SIMD lanes ([`wide::f64x4`]).

use crate::lti::{Complex, Poly, Tf};
use crate::Error;
use wide::{f64x4, CmpGe, CmpLt};

/// A real section `n(s)/d(s)` with `n`, `d` of degree ≤ 2 (ascending coefficients).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Numerator `n₀ + n₁s + n₂s²`.
    pub num: [f64; 3],
    /// Denominator `d₀ + d₁s + d₂s²`.
    pub den: [f64; 3],
}

/// A transfer function as `K · Π sections`.
#[derive(Clone, Debug, PartialEq)]
pub struct Factored {
    /// The overall gain K.
    pub gain: f64,
    /// The sections.
    pub sections: Vec<Section>,
}

/// Splits a real polynomial into real factors of degree ≤ 2 (from its roots), returning the
/// leading coefficient and the monic factors.
fn real_factors(p: &Poly) -> (f64, Vec<[f64; 3]>) {
    let lead = p.leading();
    let mut roots = p.roots();
    let mut out = Vec::new();
    // Real roots (|Im| tiny against the modulus) become linear factors, pairs become quadratics.
    roots.sort_by(|a, b| a.im.abs().total_cmp(&b.im.abs()));
    let mut used = vec![false; roots.len()];
    for i in 0..roots.len() {
        if used[i] {
            continue;
        }
        let r = roots[i];
        used[i] = true;
        if r.im.abs() <= 1e-12 * r.norm().max(1e-300) {
            out.push([-r.re, 1.0, 0.0]);
        } else {
            // Pair with the nearest unused conjugate.
            let j = (0..roots.len()).filter(|&j| !used[j]).min_by(|&a, &b| {
                (roots[a] - r.conj())
                    .norm()
                    .total_cmp(&(roots[b] - r.conj()).norm())
            });
            if let Some(j) = j {
                used[j] = true;
            }
            out.push([r.norm_sqr(), -2.0 * r.re, 1.0]);
        }
    }
    (lead, out)
}

impl Factored {
    /// From low-order factors (each used as it is when its numerator and denominator have
    /// degree ≤ 2; split by its roots otherwise).
    ///
    /// # Errors
    /// [`Error::Degenerate`] when a factor has a zero denominator.
    pub fn from_factors(factors: &[Tf]) -> Result<Self, Error> {
        let mut gain = 1.0;
        let mut sections = Vec::new();
        for f in factors {
            if f.num().degree() <= 2 && f.den().degree() <= 2 {
                let c = |p: &Poly| [p.coeff(0), p.coeff(1), p.coeff(2)];
                sections.push(Section {
                    num: c(f.num()),
                    den: c(f.den()),
                });
            } else {
                let g = Self::from_tf(f)?;
                gain *= g.gain;
                sections.extend(g.sections);
            }
        }
        Ok(Self { gain, sections })
    }

    /// From any transfer function, by its roots.
    ///
    /// # Errors
    /// [`Error::Degenerate`] for a zero denominator.
    pub fn from_tf(tf: &Tf) -> Result<Self, Error> {
        if tf.den().is_zero() {
            return Err(Error::Degenerate {
                what: "transfer function".into(),
                reason: "the denominator is zero".into(),
            });
        }
        let (kn, nf) = real_factors(tf.num());
        let (kd, df) = real_factors(tf.den());
        let n = nf.len().max(df.len());
        let one = [1.0, 0.0, 0.0];
        let sections = (0..n)
            .map(|i| Section {
                num: nf.get(i).copied().unwrap_or(one),
                den: df.get(i).copied().unwrap_or(one),
            })
            .collect();
        Ok(Self {
            gain: kn / kd,
            sections,
        })
    }

    /// `L(jω)` at one frequency (rad/s).
    pub fn eval(&self, omega_rad_s: f64) -> Complex {
        let w2 = omega_rad_s * omega_rad_s;
        let mut n = Complex::new(self.gain, 0.0);
        let mut d = Complex::new(1.0, 0.0);
        for s in &self.sections {
            n *= Complex::new(s.num[0] - s.num[2] * w2, s.num[1] * omega_rad_s);
            d *= Complex::new(s.den[0] - s.den[2] * w2, s.den[1] * omega_rad_s);
        }
        smith_div(n, d)
    }

    /// The sections' non-constant polynomials as numerator and denominator terms, with every
    /// constant folded into one gain (the evaluation plan of [`Factored::eval_into`]).
    fn plan(&self) -> (f64, Vec<Term>, Vec<Term>) {
        let mut gain = self.gain;
        let (mut num, mut den) = (Vec::new(), Vec::new());
        for s in &self.sections {
            for (q, terms, invert) in [(&s.num, &mut num, false), (&s.den, &mut den, true)] {
                match Term::of(q) {
                    Term::Constant(c) => gain = if invert { gain / c } else { gain * c },
                    t => terms.push(t),
                }
            }
        }
        (gain, num, den)
    }

    /// `L(jω)` at every frequency of `omega_rad_s`, into `re` and `im` (same lengths). Exact
    /// but for rounding; NaN or infinite at a pole on the imaginary axis (ω = 0 for an
    /// integrator).
    ///
    /// # Errors
    /// [`Error::Dimension`] when the output slices are shorter than the input.
    pub fn eval_into(
        &self,
        omega_rad_s: &[f64],
        re: &mut [f64],
        im: &mut [f64],
    ) -> Result<(), Error> {
        let n = omega_rad_s.len();
        if re.len() < n || im.len() < n {
            return Err(Error::Dimension {
                what: "frequency response output".into(),
                expected: n,
                got: re.len().min(im.len()),
            });
        }
        let (gain, num, den) = self.plan();
        let chunks = n / 4;
        let g = f64x4::splat(gain);
        for c in 0..chunks {
            let k = 4 * c;
            let w = f64x4::from([
                omega_rad_s[k],
                omega_rad_s[k + 1],
                omega_rad_s[k + 2],
                omega_rad_s[k + 3],
            ]);
            let w2 = w * w;
            let (mut nr, mut ni) = (g, f64x4::ZERO);
            for t in &num {
                (nr, ni) = t.times(nr, ni, w, w2);
            }
            let (mut dr, mut di) = (f64x4::ONE, f64x4::ZERO);
            for t in &den {
                (dr, di) = t.times(dr, di, w, w2);
            }
            // n/d = n·conj(d)/|d|²: one division per frequency. Where |d|² over- or underflows
            // (|d| beyond about 1e±150) the scalar path, which rescales, takes those lanes.
            let d2 = dr * dr + di * di;
            let inv = f64x4::ONE / d2;
            let out_r = ((nr * dr + ni * di) * inv).to_array();
            let out_i = ((ni * dr - nr * di) * inv).to_array();
            re[k..k + 4].copy_from_slice(&out_r);
            im[k..k + 4].copy_from_slice(&out_i);
            // One vector test for the rare lanes that need the rescaling scalar path.
            let ok = d2.cmp_ge(f64x4::splat(f64::MIN_POSITIVE)) & d2.cmp_lt(f64x4::splat(1e300));
            if !ok.all() {
                for (j, &m) in d2.to_array().iter().enumerate() {
                    if !(m.is_normal() && m < 1e300) {
                        let v = self.eval(omega_rad_s[k + j]);
                        re[k + j] = v.re;
                        im[k + j] = v.im;
                    }
                }
            }
        }
        for k in 4 * chunks..n {
            let v = self.eval(omega_rad_s[k]);
            re[k] = v.re;
            im[k] = v.im;
        }
        Ok(())
    }
}

/// `n/d` by Smith's algorithm: scaled by the larger part of `d`, so `|d|²` is never formed and
/// neither overflows nor underflows where the quotient itself is representable.
fn smith_div(n: Complex, d: Complex) -> Complex {
    if d.re.abs() >= d.im.abs() {
        let r = d.im / d.re;
        let t = 1.0 / (d.re + d.im * r);
        Complex::new((n.re + n.im * r) * t, (n.im - n.re * r) * t)
    } else {
        let r = d.re / d.im;
        let t = 1.0 / (d.re * r + d.im);
        Complex::new((n.re * r + n.im) * t, (n.im * r - n.re) * t)
    }
}

/// One real polynomial of degree ≤ 2 at `s = jω`, by its shape.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Term {
    Constant(f64),
    /// `c₁ s`: multiplies by `j c₁ω`.
    Derivative(f64),
    /// `c₀ + c₁ s`.
    Linear(f64, f64),
    /// `c₀ + c₁ s + c₂ s²`.
    Quadratic(f64, f64, f64),
}

impl Term {
    fn of(q: &[f64; 3]) -> Self {
        match (q[0], q[1], q[2]) {
            (c0, 0.0, 0.0) => Term::Constant(c0),
            (0.0, c1, 0.0) => Term::Derivative(c1),
            (c0, c1, 0.0) => Term::Linear(c0, c1),
            (c0, c1, c2) => Term::Quadratic(c0, c1, c2),
        }
    }

    /// `(r + j i) · q(jω)`.
    #[inline(always)]
    fn times(&self, r: f64x4, i: f64x4, w: f64x4, w2: f64x4) -> (f64x4, f64x4) {
        match *self {
            Term::Constant(c) => (r * f64x4::splat(c), i * f64x4::splat(c)),
            Term::Derivative(c1) => {
                let b = f64x4::splat(c1) * w;
                (-(i * b), r * b)
            }
            Term::Linear(c0, c1) => {
                let (a, b) = (f64x4::splat(c0), f64x4::splat(c1) * w);
                (r * a - i * b, r * b + i * a)
            }
            Term::Quadratic(c0, c1, c2) => {
                let (a, b) = (
                    f64x4::splat(c0) - f64x4::splat(c2) * w2,
                    f64x4::splat(c1) * w,
                );
                (r * a - i * b, r * b + i * a)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples;

    #[test]
    fn factored_equals_the_transfer_function() {
        let app = samples::paper_apparatus();
        let factors = app.open_loop_factors();
        let f = Factored::from_factors(&factors).unwrap();
        let total = app.open_loop_tf();
        let g = Factored::from_tf(&total).unwrap();
        let omega: Vec<f64> = (0..1001)
            .map(|i| 10f64.powf(-2.0 + 6.0 * i as f64 / 1000.0))
            .collect();
        let (mut re, mut im) = (vec![0.0; omega.len()], vec![0.0; omega.len()]);
        f.eval_into(&omega, &mut re, &mut im).unwrap();
        for (k, &w) in omega.iter().enumerate() {
            let exact = total.freq_response(w);
            let fast = Complex::new(re[k], im[k]);
            assert!(
                (fast - exact).norm() <= 1e-12 * exact.norm(),
                "ω = {w}: {fast} vs {exact}"
            );
            let by_roots = g.eval(w);
            assert!(
                (by_roots - exact).norm() <= 1e-10 * exact.norm(),
                "ω = {w}: {by_roots} vs {exact}"
            );
        }
        assert!(f.eval_into(&omega, &mut re[..10], &mut im).is_err());
    }

    #[test]
    fn extreme_frequencies_take_the_scaled_path() {
        // 1/(s² + 1) at ω = 1e100: |d|² = 1e400 overflows, the value is −1e−200 exactly enough.
        let tf = Tf::new(vec![1.0], vec![1.0, 0.0, 1.0]).unwrap();
        let f = Factored::from_factors(&[tf]).unwrap();
        let omega = [1e100, 1e100, 1e100, 1e100, 2.0];
        let (mut re, mut im) = ([0.0; 5], [0.0; 5]);
        f.eval_into(&omega, &mut re, &mut im).unwrap();
        for k in 0..4 {
            assert!(
                (re[k] / -1e-200 - 1.0).abs() < 1e-12 && im[k] == 0.0,
                "{} {}",
                re[k],
                im[k]
            );
        }
        assert!((re[4] + 1.0 / 3.0).abs() < 1e-15);
    }
}
