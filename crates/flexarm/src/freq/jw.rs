//! Polynomials on the imaginary axis and their real roots.
//!
//! For a real polynomial `p(s) = Σ c_k s^k`, `p(jω) = p_re(ω) + j p_im(ω)` with the real
//! polynomials
//! ```text
//! p_re(ω) = Σ_{k even} c_k (−1)^{k/2} ω^k,     p_im(ω) = Σ_{k odd} c_k (−1)^{(k−1)/2} ω^k.
//! ```
//! With `L = N/D`, every frequency-domain condition of the analysis is a real polynomial in ω:
//! - gain crossover `|L(jω)| = 1`:  `N_re² + N_im² − D_re² − D_im² = 0`;
//! - phase crossover `Im L(jω) = 0`: `N_im D_re − N_re D_im = 0` (with `Re L < 0`);
//! - stationary phase `dφ/dω = 0`:  `(N_re N_im' − N_im N_re')|D|² − (D_re D_im' − D_im D_re')|N|² = 0`.
//!
//! Their positive real roots are found from the companion matrix of the (frequency-scaled)
//! polynomial, then each is *polished* on the analytic function it stands for (evaluated
//! directly from `N(jω)` and `D(jω)`, which is better conditioned than the expanded product) by
//! bisection down to adjacent floating-point numbers.

use crate::lti::{Complex, Poly};

/// `p(jω)` split into real polynomials in ω: `(p_re, p_im)`.
pub fn split(p: &Poly) -> (Poly, Poly) {
    let n = p.coeffs().len();
    let mut re = vec![0.0; n];
    let mut im = vec![0.0; n];
    for (k, &c) in p.coeffs().iter().enumerate() {
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            re[k] = sign * c;
        } else {
            im[k] = sign * c;
        }
    }
    (Poly::new(re), Poly::new(im))
}

/// The positive real roots of `p(ω)`, ascending, deduplicated, each polished by Newton's
/// method on the polynomial. Candidates from the eigenvalues whose imaginary part exceeds
/// `imag_tol` times their modulus are dropped.
///
/// The variable is scaled, `ω = σ ν` with `σ = (|c_lo|/|c_hi|)^{1/(hi−lo)}` over the lowest
/// and highest non-zero coefficients, so that the companion matrix is balanced across the
/// decades the roots span.
pub fn positive_real_roots(p: &Poly, imag_tol: f64) -> Vec<f64> {
    let z = p.zero_roots();
    let c = &p.coeffs()[z.min(p.coeffs().len())..];
    if c.len() < 2 {
        return Vec::new();
    }
    let n = c.len() - 1;
    let sigma = (c[0].abs() / c[n].abs()).powf(1.0 / n as f64);
    let sigma = if sigma.is_finite() && sigma > 0.0 {
        sigma
    } else {
        1.0
    };
    let scaled = Poly::new(
        c.iter()
            .enumerate()
            .map(|(k, &ck)| ck * sigma.powi(k as i32))
            .collect(),
    );
    let max_c = scaled.coeffs().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let scaled = scaled.scale(1.0 / max_c);
    let dp = scaled.derivative();
    let mut out: Vec<f64> = Vec::new();
    for r in roots(&scaled) {
        if r.re <= 0.0 || r.im.abs() > imag_tol * r.norm() {
            continue;
        }
        let mut x = r.re;
        for _ in 0..8 {
            let d = dp.eval(x);
            if d == 0.0 {
                break;
            }
            let step = scaled.eval(x) / d;
            let next = x - step;
            if !next.is_finite() || next <= 0.0 || (next - r.re).abs() > 0.1 * r.re {
                break;
            }
            x = next;
            if step.abs() <= 4.0 * f64::EPSILON * x {
                break;
            }
        }
        out.push(x * sigma);
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    out
}

/// Refines a root of `f` near `x0 > 0` to adjacent floating-point numbers by bisection, once a
/// sign change is found within a relative distance up to `max_rel` of `x0`. Returns `None`
/// when `f` does not change sign there (a tangency, or a spurious candidate).
pub fn polish(f: &dyn Fn(f64) -> f64, x0: f64, max_rel: f64) -> Option<f64> {
    let f0 = f(x0);
    if f0 == 0.0 {
        return Some(x0);
    }
    let mut rel = 1e-12;
    while rel <= max_rel {
        for &(lo, hi) in &[(x0 * (1.0 - rel), x0), (x0, x0 * (1.0 + rel))] {
            let (fl, fh) = (f(lo), f(hi));
            if fl == 0.0 {
                return Some(lo);
            }
            if fh == 0.0 {
                return Some(hi);
            }
            if fl.signum() != fh.signum() && fl.is_finite() && fh.is_finite() {
                return Some(bisect(f, lo, hi, fl));
            }
        }
        rel *= 8.0;
    }
    None
}

/// Bisection on a bracket `[lo, hi]` with `f(lo) = f_lo` of the opposite sign to `f(hi)`,
/// down to adjacent floating-point numbers.
pub fn bisect(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let fm = f(mid);
        if fm == 0.0 {
            return mid;
        }
        if fm.signum() == f_lo.signum() {
            lo = mid;
            f_lo = fm;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// All complex roots of `p` (see [`Poly::roots`], which this is).
pub fn roots(p: &Poly) -> Vec<Complex> {
    p.roots()
}

/// The eigenvalues of a square matrix (see [`crate::lti::eigenvalues`]).
pub fn eigenvalues(m: &nalgebra::DMatrix<f64>) -> Option<Vec<Complex>> {
    crate::lti::eigenvalues(m)
}

/// `p(jω)`.
pub fn at(p: &Poly, omega: f64) -> Complex {
    p.eval_complex(Complex::new(0.0, omega))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_matches_evaluation() {
        let p = Poly::new(vec![1.0, -2.0, 3.0, 0.5, -0.25, 2.0]);
        let (re, im) = split(&p);
        for w in [0.0, 0.3, 1.7, 9.0] {
            let v = at(&p, w);
            assert!((v.re - re.eval(w)).abs() < 1e-12 * (1.0 + v.norm()));
            assert!((v.im - im.eval(w)).abs() < 1e-12 * (1.0 + v.norm()));
        }
    }

    #[test]
    fn roots_across_decades() {
        // (ω − 0.01)(ω − 5)(ω − 3000)(ω² + 1)
        let p = Poly::from_roots(&[
            Complex::new(0.01, 0.0),
            Complex::new(5.0, 0.0),
            Complex::new(3000.0, 0.0),
            Complex::new(0.0, 1.0),
            Complex::new(0.0, -1.0),
        ]);
        let r = positive_real_roots(&p, 1e-6);
        assert_eq!(r.len(), 3);
        for (a, b) in r.iter().zip([0.01, 5.0, 3000.0]) {
            assert!((a - b).abs() < 1e-10 * b, "{a} vs {b}");
        }
        let f = |x: f64| p.eval(x);
        let x = polish(&f, r[1] * (1.0 + 1e-9), 1e-3).unwrap();
        assert!((x - 5.0).abs() <= 4.0 * f64::EPSILON * 5.0);
    }
}
