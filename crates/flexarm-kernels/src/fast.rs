//! Fast frequency response of a transfer function on many frequencies.
//!
//! A transfer function is evaluated as a product of real sections of degree ≤ 2 — the factors
//! it was built from (Eq. 17's (a)–(d) and the compensator), or the pairs of its roots:
//! ```text
//!   L(jω) = K · Π n_i(jω) / Π d_i(jω),   q(jω) = (q₀ − q₂ω²) + j q₁ω   for q = q₀ + q₁s + q₂s²
//! ```
//! The factored form is better conditioned than expanding the polynomials (a resonance at
//! 7.4 rad/s and a lead corner at 371 rad/s do not meet in one coefficient), costs a few
//! multiply-adds per section, and needs one complex division per frequency. As many frequencies
//! as the processor's widest vectors hold are evaluated at once, the instruction set chosen at
//! run time ([`pulp`]: AVX-512 or AVX2 on x86-64, NEON on aarch64), so a portable build runs at
//! the speed of a `target-cpu=native` one.

use flexarm::lti::{Complex, Poly, Tf};
use flexarm::Error;
use pulp::{Arch, Simd, WithSimd};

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

    /// `L(jω)` at one frequency (rad/s), section by section: `K · Π (n_i/d_i)(jω)`, each
    /// quotient by Smith's division. Above 1 rad/s every polynomial is divided by `ω^degree`
    /// first (`q(jω)/ω² = (q₀/ω² − q₂) + j q₁/ω`) and the powers of ω are multiplied back one
    /// at a time at the end, so nothing overflows or underflows unless `L(jω)` itself does.
    /// [`Factored::eval_into`] takes this path for the rare frequencies where its
    /// one-division form would over- or underflow.
    pub fn eval(&self, omega_rad_s: f64) -> Complex {
        let w = omega_rad_s;
        let scaled = w.abs() > 1.0;
        let x = 1.0 / w;
        // q(jω), or q(jω)/ω^deg q when scaled, with deg q.
        let at = |q: &[f64; 3]| -> (Complex, i32) {
            let deg = if q[2] != 0.0 {
                2
            } else if q[1] != 0.0 {
                1
            } else {
                0
            };
            let v = match (scaled, deg) {
                (false, _) => Complex::new(q[0] - (q[2] * w) * w, q[1] * w),
                (true, 2) => Complex::new((q[0] * x) * x - q[2], q[1] * x),
                (true, 1) => Complex::new(q[0] * x, q[1]),
                (true, _) => Complex::new(q[0], 0.0),
            };
            (v, deg)
        };
        let mut v = Complex::new(self.gain, 0.0);
        let mut power = 0;
        for s in &self.sections {
            let ((n, dn), (d, dd)) = (at(&s.num), at(&s.den));
            v *= smith_div(n, d);
            power += dn - dd;
        }
        if scaled {
            for _ in 0..power.unsigned_abs() {
                v = if power > 0 { v * w } else { v * x };
            }
        }
        v
    }

    /// The sections' non-constant polynomials as numerator and denominator terms, with every
    /// constant folded into one gain (the evaluation plan of [`Factored::eval_into`]).
    fn plan(&self) -> Plan {
        let mut gain = self.gain;
        let mut plan = Plan::default();
        for s in &self.sections {
            for (q, terms, invert) in [
                (&s.num, &mut plan.num, false),
                (&s.den, &mut plan.den, true),
            ] {
                match Term::of(q) {
                    Term::Constant(c) => gain = if invert { gain / c } else { gain * c },
                    t => terms.push(t),
                }
            }
        }
        plan.gain = gain;
        plan
    }

    /// `L(jω)` at every frequency of `omega_rad_s`, into `re` and `im` (at least as long).
    /// Exact but for rounding; NaN or infinite at a pole on the imaginary axis (ω = 0 for an
    /// integrator).
    ///
    /// The frequencies are taken as many at a time as the processor's widest vectors hold,
    /// chosen when it runs ([`pulp::Arch`]: 8 with AVX-512, 4 with AVX2 and FMA, otherwise one
    /// at a time).
    /// No multiply-add is fused, so the result is the same to the last bit on every processor
    /// and for every length.
    ///
    /// # Errors
    /// [`Error::Dimension`] when an output slice is shorter than the input.
    pub fn eval_into(
        &self,
        omega_rad_s: &[f64],
        re: &mut [f64],
        im: &mut [f64],
    ) -> Result<(), Error> {
        self.eval_into_with(Arch::new(), omega_rad_s, re, im)
    }

    /// [`Factored::eval_into`] on a chosen SIMD level (the tests compare levels).
    fn eval_into_with(
        &self,
        arch: Arch,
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
        let plan = self.plan();
        arch.dispatch(Kernel {
            plan: &plan,
            factored: self,
            omega: omega_rad_s,
            re: &mut re[..n],
            im: &mut im[..n],
        });
        Ok(())
    }
}

/// Above this `|d|²` the one-division form loses precision (1/|d|² nears the subnormals).
const D2_MAX: f64 = 1e300;

/// The evaluation plan: `gain · Π num(jω) / Π den(jω)`.
#[derive(Default)]
struct Plan {
    gain: f64,
    num: Vec<Term>,
    den: Vec<Term>,
}

/// The vector kernel of [`Factored::eval_into`], generic over the SIMD level.
struct Kernel<'a> {
    plan: &'a Plan,
    factored: &'a Factored,
    omega: &'a [f64],
    re: &'a mut [f64],
    im: &'a mut [f64],
}

impl Kernel<'_> {
    /// `L(jω)` in every lane of `w`, with `|d|²` (for the range test).
    #[inline(always)]
    fn lanes<S: Simd>(&self, simd: S, w: S::f64s) -> (S::f64s, S::f64s, S::f64s) {
        let w2 = simd.mul_f64s(w, w);
        let (nr, ni) = product(simd, &self.plan.num, self.plan.gain, w, w2);
        let (dr, di) = product(simd, &self.plan.den, 1.0, w, w2);
        // n/d = n·conj(d)/|d|²: one division per frequency.
        let d2 = simd.add_f64s(simd.mul_f64s(dr, dr), simd.mul_f64s(di, di));
        let inv = simd.div_f64s(simd.splat_f64s(1.0), d2);
        let r = simd.add_f64s(simd.mul_f64s(nr, dr), simd.mul_f64s(ni, di));
        let i = simd.sub_f64s(simd.mul_f64s(ni, dr), simd.mul_f64s(nr, di));
        (simd.mul_f64s(r, inv), simd.mul_f64s(i, inv), d2)
    }

    /// Where `|d|²` left the normal range or a product overflowed (|d| beyond about 1e±150,
    /// or |n·d| beyond 1e308), the lanes from `k` on are recomputed section by section.
    #[inline(always)]
    fn check<S: Simd>(&mut self, simd: S, k: usize, r: S::f64s, i: S::f64s, d2: S::f64s) {
        let ok = simd.and_m64s(
            simd.and_m64s(
                simd.greater_than_or_equal_f64s(d2, simd.splat_f64s(f64::MIN_POSITIVE)),
                simd.less_than_f64s(d2, simd.splat_f64s(D2_MAX)),
            ),
            simd.and_m64s(
                simd.less_than_f64s(simd.abs_f64s(r), simd.splat_f64s(f64::INFINITY)),
                simd.less_than_f64s(simd.abs_f64s(i), simd.splat_f64s(f64::INFINITY)),
            ),
        );
        if simd.first_true_m64s(simd.not_m64s(ok)) >= S::F64_LANES {
            return;
        }
        let (r, i, d2) = (lanes_of::<S>(&r), lanes_of::<S>(&i), lanes_of::<S>(&d2));
        let end = (k + S::F64_LANES).min(self.omega.len());
        for j in 0..end - k {
            if !(d2[j].is_normal() && d2[j] < D2_MAX && r[j].is_finite() && i[j].is_finite()) {
                let v = self.factored.eval(self.omega[k + j]);
                self.re[k + j] = v.re;
                self.im[k + j] = v.im;
            }
        }
    }
}

/// The lanes of a vector as a slice.
fn lanes_of<S: Simd>(v: &S::f64s) -> &[f64] {
    pulp::bytemuck::cast_slice(core::slice::from_ref(v))
}

/// `scale · Π terms(jω)` (real, imaginary).
#[inline(always)]
fn product<S: Simd>(
    simd: S,
    terms: &[Term],
    scale: f64,
    w: S::f64s,
    w2: S::f64s,
) -> (S::f64s, S::f64s) {
    let Some((first, rest)) = terms.split_first() else {
        return (simd.splat_f64s(scale), simd.splat_f64s(0.0));
    };
    let (mut r, mut i) = first.value(simd, w, w2);
    for t in rest {
        (r, i) = t.times(simd, r, i, w, w2);
    }
    if scale != 1.0 {
        let k = simd.splat_f64s(scale);
        (r, i) = (simd.mul_f64s(r, k), simd.mul_f64s(i, k));
    }
    (r, i)
}

impl WithSimd for Kernel<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(mut self, simd: S) {
        let n = self.omega.len();
        let lanes = S::F64_LANES;
        let full = n / lanes * lanes;
        let (w_full, _) = S::as_simd_f64s(&self.omega[..full]);
        // The range test of `check`, folded over all vectors without a branch: the smallest
        // and largest |d|², and the sum of every value (not finite once a value is not, or,
        // rarely, when finite values overflow the sum — that only costs the vector-by-vector
        // test below).
        let (mut lo, mut hi) = (simd.splat_f64s(f64::INFINITY), simd.splat_f64s(0.0));
        let mut sum = simd.splat_f64s(0.0);
        for (c, &w) in w_full.iter().enumerate() {
            let (r, i, d2) = self.lanes(simd, w);
            let k = c * lanes;
            let (re, _) = S::as_mut_simd_f64s(&mut self.re[k..k + lanes]);
            re[0] = r;
            let (im, _) = S::as_mut_simd_f64s(&mut self.im[k..k + lanes]);
            im[0] = i;
            lo = simd.min_f64s(lo, d2);
            hi = simd.max_f64s(hi, d2);
            sum = simd.add_f64s(sum, simd.add_f64s(r, i));
        }
        let ok = simd.and_m64s(
            simd.and_m64s(
                simd.greater_than_or_equal_f64s(lo, simd.splat_f64s(f64::MIN_POSITIVE)),
                simd.less_than_f64s(hi, simd.splat_f64s(D2_MAX)),
            ),
            simd.equal_f64s(simd.sub_f64s(sum, sum), simd.splat_f64s(0.0)),
        );
        if full > 0 && simd.first_true_m64s(simd.not_m64s(ok)) < lanes {
            // Rare: some frequency needs the scaled path; find which, vector by vector.
            for (c, &w) in w_full.iter().enumerate() {
                let (r, i, d2) = self.lanes(simd, w);
                self.check(simd, c * lanes, r, i, d2);
            }
        }
        if full < n {
            // The last few frequencies in one partly filled vector (the unused lanes hold
            // ω = 0 and are never stored), so every frequency takes the same arithmetic.
            let w = simd.partial_load_f64s(&self.omega[full..]);
            let (r, i, d2) = self.lanes(simd, w);
            simd.partial_store_f64s(&mut self.re[full..], r);
            simd.partial_store_f64s(&mut self.im[full..], i);
            self.check(simd, full, r, i, d2);
        }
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

    /// `q(jω)` as (real, imaginary) parts.
    #[inline(always)]
    fn value<S: Simd>(&self, simd: S, w: S::f64s, w2: S::f64s) -> (S::f64s, S::f64s) {
        let c = |v| simd.splat_f64s(v);
        match *self {
            Term::Constant(c0) => (c(c0), c(0.0)),
            Term::Derivative(c1) => (c(0.0), simd.mul_f64s(c(c1), w)),
            Term::Linear(c0, c1) => (c(c0), simd.mul_f64s(c(c1), w)),
            Term::Quadratic(c0, c1, c2) => (
                simd.sub_f64s(c(c0), simd.mul_f64s(c(c2), w2)),
                simd.mul_f64s(c(c1), w),
            ),
        }
    }

    /// `(r + j i) · q(jω)`.
    #[inline(always)]
    fn times<S: Simd>(
        &self,
        simd: S,
        r: S::f64s,
        i: S::f64s,
        w: S::f64s,
        w2: S::f64s,
    ) -> (S::f64s, S::f64s) {
        let mul = |a, b| simd.mul_f64s(a, b);
        let c = |v| simd.splat_f64s(v);
        match *self {
            Term::Constant(c0) => (mul(r, c(c0)), mul(i, c(c0))),
            Term::Derivative(c1) => {
                let b = mul(c(c1), w);
                (simd.neg_f64s(mul(i, b)), mul(r, b))
            }
            Term::Linear(c0, c1) => {
                let (a, b) = (c(c0), mul(c(c1), w));
                (
                    simd.sub_f64s(mul(r, a), mul(i, b)),
                    simd.add_f64s(mul(r, b), mul(i, a)),
                )
            }
            Term::Quadratic(c0, c1, c2) => {
                let (a, b) = (simd.sub_f64s(c(c0), mul(c(c2), w2)), mul(c(c1), w));
                (
                    simd.sub_f64s(mul(r, a), mul(i, b)),
                    simd.add_f64s(mul(r, b), mul(i, a)),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm::paper;

    #[test]
    fn factored_equals_the_transfer_function() {
        let app = paper::apparatus();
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
        // 20 frequencies: whole vectors and a partly filled one at every SIMD width.
        let mut omega = [2.0; 21];
        for k in [0, 3, 8, 15, 19] {
            omega[k] = 1e100;
        }
        let (mut re, mut im) = ([0.0; 21], [0.0; 21]);
        f.eval_into(&omega, &mut re, &mut im).unwrap();
        for k in 0..21 {
            if omega[k] == 1e100 {
                assert!(
                    (re[k] / -1e-200 - 1.0).abs() < 1e-12 && im[k] == 0.0,
                    "{k}: {} {}",
                    re[k],
                    im[k]
                );
            } else {
                assert!((re[k] + 1.0 / 3.0).abs() < 1e-15, "{k}: {}", re[k]);
            }
        }
    }

    #[test]
    fn a_representable_value_with_overflowing_parts_is_found() {
        // s⁴/(s² + 1) at ω = 1e100 is −1e200, though s⁴ alone is 1e400.
        let tf = Tf::new(vec![0.0, 0.0, 0.0, 0.0, 1.0], vec![1.0, 0.0, 1.0]).unwrap();
        let f = Factored::from_tf(&tf).unwrap();
        let omega = [1e100; 9];
        let (mut re, mut im) = ([0.0; 9], [0.0; 9]);
        f.eval_into(&omega, &mut re, &mut im).unwrap();
        for k in 0..9 {
            assert!((re[k] / -1e200 - 1.0).abs() < 1e-12, "{}", re[k]);
            assert!(im[k].abs() <= 1e-12 * 1e200, "{}", im[k]);
        }
        // (s² + 1)/(s² + 2) at ω = 1e160: both parts are −∞ unscaled, the quotient is 1.
        let tf = Tf::new(vec![1.0, 0.0, 1.0], vec![2.0, 0.0, 1.0]).unwrap();
        let f = Factored::from_factors(&[tf]).unwrap();
        f.eval_into(&[1e160], &mut re, &mut im).unwrap();
        assert_eq!((re[0], im[0]), (1.0, 0.0));
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn every_simd_level_gives_the_same_bits() {
        let app = paper::apparatus();
        let f = Factored::from_factors(&app.open_loop_factors()).unwrap();
        // An odd length (partly filled last vector) with extreme frequencies among the rest.
        let mut omega: Vec<f64> = (0..1003)
            .map(|i| 10f64.powf(-3.0 + 8.0 * i as f64 / 1002.0))
            .collect();
        omega[17] = 1e160;
        omega[500] = 1e-170;
        let levels = [
            Some(Arch::Scalar),
            pulp::x86::V3::try_new().map(Arch::V3),
            pulp::x86::V4::try_new().map(Arch::V4),
        ];
        let run = |arch: Arch| {
            let (mut re, mut im) = (vec![0.0; omega.len()], vec![0.0; omega.len()]);
            f.eval_into_with(arch, &omega, &mut re, &mut im).unwrap();
            (re, im)
        };
        let reference = run(Arch::Scalar);
        for arch in levels.into_iter().flatten() {
            let (re, im) = run(arch);
            for k in 0..omega.len() {
                assert_eq!(
                    re[k].to_bits(),
                    reference.0[k].to_bits(),
                    "{arch:?} re[{k}]"
                );
                assert_eq!(
                    im[k].to_bits(),
                    reference.1[k].to_bits(),
                    "{arch:?} im[{k}]"
                );
            }
        }
        // Far above every corner L ≈ K/s³ underflows to 0; far below, L ≈ G/s = −j 3.4e170.
        assert_eq!((reference.0[17], reference.1[17]), (0.0, 0.0));
        assert!((reference.1[500] / -3.4e170 - 1.0).abs() < 1e-12);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
        /// The vector path agrees with the section-by-section evaluation on random stable
        /// sections (corners and resonances from 0.01 to 1e4 rad/s, damping down to 1e-3).
        #[test]
        fn vectors_agree_with_section_by_section(
            sections in proptest::collection::vec(
                (0.01f64..1e4, 1e-3f64..2.0, 0.01f64..1e4, 1e-3f64..2.0, 0u8..4),
                1..5,
            ),
            gain in 1e-3f64..1e3,
        ) {
            let quad = |w: f64, z: f64| [w * w, 2.0 * z * w, 1.0];
            let sections: Vec<Section> = sections
                .iter()
                .map(|&(wn, zn, wd, zd, shape)| match shape {
                    0 => Section { num: quad(wn, zn), den: quad(wd, zd) },
                    1 => Section { num: [wn, 1.0, 0.0], den: quad(wd, zd) },
                    2 => Section { num: [1.0, 0.0, 0.0], den: [0.0, 1.0, 0.0] },
                    _ => Section { num: [wn, 1.0, 0.0], den: [wd, 1.0, 0.0] },
                })
                .collect();
            let f = Factored { gain, sections };
            let omega: Vec<f64> = (0..61).map(|i| 10f64.powf(-3.0 + 8.0 * i as f64 / 60.0)).collect();
            let (mut re, mut im) = (vec![0.0; 61], vec![0.0; 61]);
            f.eval_into(&omega, &mut re, &mut im).unwrap();
            for (k, &w) in omega.iter().enumerate() {
                let exact = f.eval(w);
                let fast = Complex::new(re[k], im[k]);
                proptest::prop_assert!(
                    (fast - exact).norm() <= 1e-13 * exact.norm(),
                    "ω = {}: {} vs {}", w, fast, exact
                );
            }
        }
    }
}
