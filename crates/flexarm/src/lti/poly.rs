//! Real polynomials in ascending powers.

use super::Complex;
use crate::Error;
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

/// A real polynomial `c[0] + c[1] s + … + c[n] sⁿ` (coefficients ascending).
///
/// Trailing (highest-power) exact zeros are dropped, so [`Poly::degree`] is the true degree.
/// The zero polynomial has no coefficients and degree 0.
///
/// ```
/// use flexarm::lti::Poly;
/// let p = Poly::new(vec![2.0, -3.0, 1.0]); // (s − 1)(s − 2)
/// assert_eq!(p.eval(3.0), 2.0);
/// let mut r: Vec<f64> = p.roots().iter().map(|z| z.re).collect();
/// r.sort_by(f64::total_cmp);
/// assert!((r[0] - 1.0).abs() < 1e-12 && (r[1] - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly {
    c: Vec<f64>,
}

impl Poly {
    /// A polynomial from ascending coefficients.
    pub fn new(mut coeffs: Vec<f64>) -> Self {
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Self { c: coeffs }
    }

    /// The constant polynomial `k`.
    pub fn constant(k: f64) -> Self {
        Self::new(vec![k])
    }

    /// The monomial `s`.
    pub fn s() -> Self {
        Self::new(vec![0.0, 1.0])
    }

    /// The monic polynomial with the given roots; complex roots must come in conjugate pairs
    /// (only the real part of the product is kept).
    pub fn from_roots(roots: &[Complex]) -> Self {
        let mut c = vec![Complex::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i + 1] += ci;
                next[i] -= ci * r;
            }
            c = next;
        }
        Self::new(c.into_iter().map(|z| z.re).collect())
    }

    /// Ascending coefficients (empty for the zero polynomial).
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// The coefficient of `sⁱ` (0 beyond the degree).
    pub fn coeff(&self, i: usize) -> f64 {
        self.c.get(i).copied().unwrap_or(0.0)
    }

    /// The degree (0 for constants and for the zero polynomial).
    pub fn degree(&self) -> usize {
        self.c.len().saturating_sub(1)
    }

    /// Whether every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        self.c.is_empty()
    }

    /// The highest-power coefficient (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.c.last().copied().unwrap_or(0.0)
    }

    /// Value at real `s` (Horner).
    pub fn eval(&self, s: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &ci| acc * s + ci)
    }

    /// Value at complex `s` (Horner).
    pub fn eval_complex(&self, s: Complex) -> Complex {
        self.c
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &ci| acc * s + ci)
    }

    /// `(p(s), p'(s))` at complex `s` in one Horner pass, without forming the derivative.
    pub fn eval_complex_with_derivative(&self, s: Complex) -> (Complex, Complex) {
        let zero = Complex::new(0.0, 0.0);
        self.c
            .iter()
            .rev()
            .fold((zero, zero), |(p, dp), &ci| (p * s + ci, dp * s + p))
    }

    /// The derivative `dp/ds`.
    pub fn derivative(&self) -> Self {
        Self::new(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, &ci)| i as f64 * ci)
                .collect(),
        )
    }

    /// `k · p`.
    pub fn scale(&self, k: f64) -> Self {
        Self::new(self.c.iter().map(|&ci| k * ci).collect())
    }

    /// `p(s)ⁿ`.
    pub fn pow(&self, n: u32) -> Self {
        (0..n).fold(Self::constant(1.0), |acc, _| &acc * self)
    }

    /// Whether all coefficients are finite.
    pub fn is_finite(&self) -> bool {
        self.c.iter().all(|c| c.is_finite())
    }

    /// The number of roots at s = 0 (the lowest non-zero coefficient's index).
    pub fn zero_roots(&self) -> usize {
        self.c.iter().take_while(|&&c| c == 0.0).count()
    }

    /// All complex roots. Exact zero roots (vanishing low-order coefficients) come first as
    /// exact zeros; the rest are the eigenvalues of the balanced companion matrix of the
    /// variable-scaled polynomial (Schur with an iteration limit), or, if the QR iteration does
    /// not converge, the Aberth–Ehrlich simultaneous iteration; each root then gets up to two
    /// Newton steps on the unscaled polynomial when they reduce |p|. The order is unspecified.
    /// Constants (and the zero polynomial) have no roots.
    pub fn roots(&self) -> Vec<Complex> {
        let p = self;
        let z = p.zero_roots();
        let mut out = vec![Complex::new(0.0, 0.0); z.min(p.degree())];
        let c = &p.coeffs()[z.min(p.coeffs().len())..];
        if c.len() < 2 {
            return out;
        }
        // A polynomial in s² (|N(jω)|² − |D(jω)|² of the margins is one): its roots are ±√ of
        // the roots of the half-degree polynomial in x = s², which is better conditioned and
        // converges where the full companion matrix may not.
        if c.len() > 2 && c.iter().skip(1).step_by(2).all(|&v| v == 0.0) {
            let half = Poly::new(c.iter().step_by(2).copied().collect());
            for x in half.roots() {
                let r = x.sqrt();
                out.push(r);
                out.push(-r);
            }
            return out;
        }
        let n = c.len() - 1;
        let sigma = (c[0].abs() / c[n].abs()).powf(1.0 / n as f64);
        let sigma = if sigma.is_finite() && sigma > 0.0 {
            sigma
        } else {
            1.0
        };
        let mut sc: Vec<f64> = c
            .iter()
            .enumerate()
            .map(|(k, &ck)| ck * sigma.powi(k as i32))
            .collect();
        if !sc.iter().all(|v| v.is_finite()) || sc[n] == 0.0 {
            // A term |c_k| σ^k beyond f64 (a middle coefficient far larger than the ends — found
            // by fuzzing: the roots were NaN): the same scaled coefficients divided by the
            // largest of them, formed in log₂ so that nothing overflows. (Rarely needed; the
            // direct form above is exact to rounding.)
            let ls = sigma.log2();
            let log_term = |k: usize, ck: f64| ck.abs().log2() + k as f64 * ls;
            let top = c
                .iter()
                .enumerate()
                .filter(|(_, &ck)| ck != 0.0)
                .map(|(k, &ck)| log_term(k, ck))
                .fold(f64::NEG_INFINITY, f64::max);
            sc = c
                .iter()
                .enumerate()
                .map(|(k, &ck)| {
                    if ck == 0.0 {
                        0.0
                    } else {
                        ck.signum() * (log_term(k, ck) - top).exp2()
                    }
                })
                .collect();
        }
        let lead = sc[n];
        let scaled: Vec<Complex> = if n == 1 {
            vec![Complex::new(-sc[0] / lead, 0.0)]
        } else {
            let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
            for i in 0..n - 1 {
                m[(i, i + 1)] = 1.0;
            }
            for j in 0..n {
                m[(n - 1, j)] = -sc[j] / lead;
            }
            // Through the overflow-safe eigenvalue routine: an unscaled companion matrix with
            // entries beyond 10¹⁵⁴ hung nalgebra's balancing (a fuzzing finding).
            match super::eigenvalues(&m) {
                Some(eigs) => eigs,
                None => aberth(&sc),
            }
        };
        let poly = Poly::new(c.to_vec());
        let dpoly = poly.derivative();
        for r in scaled {
            let mut x = r * sigma;
            // A value where |p| is not small against its terms is no root: a small root lost to
            // the scaled matrix's dynamic range (with a huge middle coefficient it came out as 0
            // — found by fuzzing). Newton from there, unrestricted, for as long as |p| falls.
            let terms: f64 = c
                .iter()
                .enumerate()
                .map(|(k, ck)| ck.abs() * x.norm().powi(k as i32))
                .sum();
            let lost = poly.eval_complex(x).norm() > 1e-6 * terms;
            for _ in 0..if lost { 200 } else { 2 } {
                let f = poly.eval_complex(x);
                let d = dpoly.eval_complex(x);
                if d.norm() == 0.0 {
                    break;
                }
                let next = x - smith_div(f, d);
                if poly.eval_complex(next).norm() < f.norm()
                    && (lost || (next - x).norm() < 1e-3 * x.norm().max(1e-300))
                {
                    x = next;
                } else {
                    break;
                }
            }
            out.push(x);
        }
        out
    }

    /// Polynomial division: `self = q · d + r` with `deg r < deg d`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when `d` is the zero polynomial.
    pub fn div_rem(&self, d: &Poly) -> Result<(Poly, Poly), Error> {
        if d.is_zero() {
            return Err(Error::Degenerate {
                what: "polynomial division".into(),
                reason: "division by the zero polynomial".into(),
            });
        }
        if self.degree() < d.degree() || self.is_zero() {
            return Ok((Poly::default(), self.clone()));
        }
        let mut r = self.c.clone();
        let dn = d.degree();
        let mut q = vec![0.0; self.degree() - dn + 1];
        for k in (0..q.len()).rev() {
            let f = r[k + dn] / d.leading();
            q[k] = f;
            for (j, &dj) in d.c.iter().enumerate() {
                r[k + j] -= f * dj;
            }
            r[k + dn] = 0.0;
        }
        r.truncate(dn);
        Ok((Poly::new(q), Poly::new(r)))
    }
}

/// Aberth–Ehrlich simultaneous iteration for the roots of `Σ c_k x^k` (c ascending, c_n ≠ 0).
/// `a / b` by Smith's algorithm: no overflow of `|b|²` (num-complex's `/` forms it, so a
/// Newton step with |p′| beyond 10¹⁵⁴ was NaN).
fn smith_div(a: Complex, b: Complex) -> Complex {
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let den = b.re + b.im * r;
        Complex::new((a.re + a.im * r) / den, (a.im - a.re * r) / den)
    } else {
        let r = b.re / b.im;
        let den = b.re * r + b.im;
        Complex::new((a.re * r + a.im) / den, (a.im * r - a.re) / den)
    }
}

fn aberth(c: &[f64]) -> Vec<Complex> {
    let n = c.len() - 1;
    let p = Poly::new(c.to_vec());
    let dp = p.derivative();
    // Cauchy bound for the initial circle.
    let r = 1.0 + c[..n].iter().map(|v| (v / c[n]).abs()).fold(0.0, f64::max);
    let mut z: Vec<Complex> = (0..n)
        .map(|k| {
            Complex::from_polar(
                0.5 * r,
                2.0 * std::f64::consts::PI * k as f64 / n as f64 + 0.4,
            )
        })
        .collect();
    for _ in 0..1000 {
        let mut done = true;
        for i in 0..n {
            let f = p.eval_complex(z[i]);
            let d = dp.eval_complex(z[i]);
            if f.norm() == 0.0 {
                continue;
            }
            let ratio = f / d;
            let s: Complex = (0..n)
                .filter(|&j| j != i)
                .map(|j| Complex::new(1.0, 0.0) / (z[i] - z[j]))
                .sum();
            let w = ratio / (Complex::new(1.0, 0.0) - ratio * s);
            z[i] -= w;
            if w.norm() > 1e-15 * z[i].norm() {
                done = false;
            }
        }
        if done {
            break;
        }
    }
    z
}

impl fmt::Display for Poly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.c.is_empty() {
            return write!(f, "0");
        }
        let mut first = true;
        for (i, &ci) in self.c.iter().enumerate().rev() {
            if ci == 0.0 {
                continue;
            }
            let sign = if ci < 0.0 { "-" } else { "+" };
            if first {
                if ci < 0.0 {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            first = false;
            let a = ci.abs();
            match i {
                0 => write!(f, "{a}")?,
                1 if a == 1.0 => write!(f, "s")?,
                1 => write!(f, "{a} s")?,
                _ if a == 1.0 => write!(f, "s^{i}")?,
                _ => write!(f, "{a} s^{i}")?,
            }
        }
        Ok(())
    }
}

impl Add for &Poly {
    type Output = Poly;
    fn add(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new((0..n).map(|i| self.coeff(i) + o.coeff(i)).collect())
    }
}

impl Sub for &Poly {
    type Output = Poly;
    fn sub(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new((0..n).map(|i| self.coeff(i) - o.coeff(i)).collect())
    }
}

impl Mul for &Poly {
    type Output = Poly;
    fn mul(self, o: &Poly) -> Poly {
        if self.is_zero() || o.is_zero() {
            return Poly::default();
        }
        let mut c = vec![0.0; self.c.len() + o.c.len() - 1];
        for (i, &a) in self.c.iter().enumerate() {
            for (j, &b) in o.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(c)
    }
}

impl Neg for &Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        self.scale(-1.0)
    }
}

macro_rules! forward_owned {
    ($tr:ident, $m:ident) => {
        impl $tr for Poly {
            type Output = Poly;
            fn $m(self, o: Poly) -> Poly {
                (&self).$m(&o)
            }
        }
    };
}
forward_owned!(Add, add);
forward_owned!(Sub, sub);
forward_owned!(Mul, mul);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_trimming() {
        let a = Poly::new(vec![1.0, 2.0, 0.0]);
        assert_eq!(a.degree(), 1);
        let b = Poly::new(vec![-1.0, 0.0, 3.0]);
        assert_eq!((&a + &b).coeffs(), &[0.0, 2.0, 3.0]);
        assert_eq!((&a - &a).coeffs(), &[] as &[f64]);
        assert_eq!((&a * &b).coeffs(), &[-1.0, -2.0, 3.0, 6.0]);
        assert_eq!(b.derivative().coeffs(), &[0.0, 6.0]);
        assert_eq!(a.pow(2).coeffs(), &[1.0, 4.0, 4.0]);
    }

    #[test]
    fn division() {
        // (s³ + 2s + 5) = (s + 1)(s² − s + 3) + 2
        let p = Poly::new(vec![5.0, 2.0, 0.0, 1.0]);
        let (q, r) = p.div_rem(&Poly::new(vec![1.0, 1.0])).unwrap();
        assert_eq!(q.coeffs(), &[3.0, -1.0, 1.0]);
        assert_eq!(r.coeffs(), &[2.0]);
        assert!(p.div_rem(&Poly::default()).is_err());
    }

    /// Found by fuzzing (a custom compensator with `forward_num = [1e300]`): the closed loop's
    /// characteristic polynomial has a middle coefficient so large that `c₁σ` overflowed, and
    /// every root was NaN. Each root must make the polynomial small against its terms.
    #[test]
    fn roots_with_a_huge_middle_coefficient() {
        let p = Poly::new(vec![1.87e302, 5.043e299, 0.4233, 1.0007, 0.005]);
        let roots = p.roots();
        assert_eq!(roots.len(), 4);
        for r in roots {
            assert!(r.re.is_finite() && r.im.is_finite(), "{r}");
            let terms: f64 = p
                .coeffs()
                .iter()
                .enumerate()
                .map(|(k, c)| c.abs() * r.norm().powi(k as i32))
                .sum();
            assert!(p.eval_complex(r).norm() <= 1e-9 * terms, "{r}");
        }
    }

    #[test]
    fn roots_with_zero_roots_and_complex_pairs() {
        // s² (s² + 2s + 5): roots 0, 0, −1 ± 2i
        let p = Poly::new(vec![0.0, 0.0, 5.0, 2.0, 1.0]);
        let mut r = p.roots();
        assert_eq!(r.len(), 4);
        r.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert_eq!(r[1], Complex::new(0.0, 0.0));
        assert!((r[0] - Complex::new(-1.0, -2.0)).norm() < 1e-12);
        assert!((r[3] - Complex::new(-1.0, 2.0)).norm() < 1e-12);
        let back = Poly::from_roots(&p.roots());
        for (x, y) in back.coeffs().iter().zip(p.coeffs()) {
            assert!((x - y).abs() < 1e-12);
        }
    }

    #[test]
    fn even_polynomials_are_solved_in_s_squared() {
        // (s² − 1)(s² − 4) and (s² + 1)(s² + 4), and s·(s² + 9): ±1, ±2; ±j, ±2j; 0, ±3j.
        for (p, expected) in [
            (
                Poly::new(vec![4.0, 0.0, -5.0, 0.0, 1.0]),
                vec![Complex::new(1.0, 0.0), Complex::new(2.0, 0.0)],
            ),
            (
                Poly::new(vec![4.0, 0.0, 5.0, 0.0, 1.0]),
                vec![Complex::new(0.0, 1.0), Complex::new(0.0, 2.0)],
            ),
            (
                Poly::new(vec![0.0, 9.0, 0.0, 1.0]),
                vec![Complex::new(0.0, 3.0)],
            ),
        ] {
            let r = p.roots();
            assert_eq!(r.len(), p.degree());
            for e in expected {
                for root in [e, -e] {
                    assert!(
                        r.iter().any(|x| (x - root).norm() < 1e-12),
                        "{root} not in {r:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn display() {
        assert_eq!(Poly::new(vec![1.0, -2.0, 1.0]).to_string(), "s^2 - 2 s + 1");
    }
}
