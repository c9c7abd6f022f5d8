//! Continuous-time SISO transfer functions `N(s)/D(s)`.
//!
//! Improper transfer functions (the paper's lead terms `1 + 2as + a²s²`) are allowed for
//! analysis (frequency response, poles, zeros, products); realising one as a state-space system
//! returns [`Error::Improper`].

use super::{Complex, Poly};
use crate::Error;
use std::fmt;

/// A SISO transfer function `num(s)/den(s)`, coefficients ascending.
///
/// ```
/// use flexarm::lti::Tf;
/// // The servo's position loop, Eq. 2: G/(τ_d s² + s + G).
/// let t = Tf::new(vec![3.4], vec![3.4, 1.0, 0.005]).unwrap();
/// assert_eq!(t.dc_gain(), 1.0);
/// assert!(t.is_strictly_proper());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Tf {
    num: Poly,
    den: Poly,
}

impl Tf {
    /// A transfer function from ascending numerator and denominator coefficients.
    ///
    /// # Errors
    /// [`Error::Degenerate`] for a zero denominator or non-finite coefficients.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self, Error> {
        Self::from_polys(Poly::new(num), Poly::new(den))
    }

    /// A transfer function from polynomials.
    ///
    /// # Errors
    /// [`Error::Degenerate`] for a zero denominator or non-finite coefficients.
    pub fn from_polys(num: Poly, den: Poly) -> Result<Self, Error> {
        if den.is_zero() {
            return Err(Error::Degenerate {
                what: "transfer function".into(),
                reason: "the denominator is zero".into(),
            });
        }
        if !num.is_finite() || !den.is_finite() {
            return Err(Error::Degenerate {
                what: "transfer function".into(),
                reason: "a coefficient is not finite".into(),
            });
        }
        Ok(Self { num, den })
    }

    /// The constant gain `k`.
    pub fn gain(k: f64) -> Self {
        Self {
            num: Poly::constant(k),
            den: Poly::constant(1.0),
        }
    }

    /// The polynomial `p(s)` as a transfer function `p(s)/1` (improper when deg p > 0).
    pub fn polynomial(p: Poly) -> Self {
        Self {
            num: p,
            den: Poly::constant(1.0),
        }
    }

    /// The numerator.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// The denominator.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// `deg den − deg num` (negative for improper transfer functions).
    pub fn relative_degree(&self) -> i64 {
        if self.num.is_zero() {
            return self.den.degree() as i64;
        }
        self.den.degree() as i64 - self.num.degree() as i64
    }

    /// `deg num ≤ deg den`.
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }

    /// `deg num < deg den`.
    pub fn is_strictly_proper(&self) -> bool {
        self.relative_degree() > 0 || self.num.is_zero()
    }

    /// Returns `self` if proper.
    ///
    /// # Errors
    /// [`Error::Improper`] naming `what`.
    pub fn require_proper(&self, what: &str) -> Result<&Self, Error> {
        if self.is_proper() {
            Ok(self)
        } else {
            Err(Error::Improper {
                what: what.into(),
                num_degree: self.num.degree(),
                den_degree: self.den.degree(),
            })
        }
    }

    /// The series connection `self · other`.
    pub fn series(&self, other: &Tf) -> Tf {
        Tf {
            num: &self.num * &other.num,
            den: &self.den * &other.den,
        }
    }

    /// The parallel connection `self + other`.
    pub fn parallel(&self, other: &Tf) -> Tf {
        Tf {
            num: &(&self.num * &other.den) + &(&other.num * &self.den),
            den: &self.den * &other.den,
        }
    }

    /// Negative feedback with `h` in the feedback path: `G/(1 + G H)`
    /// `= N_g D_h / (D_g D_h + N_g N_h)`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the closed-loop denominator vanishes identically.
    pub fn feedback(&self, h: &Tf) -> Result<Tf, Error> {
        let num = &self.num * &h.den;
        let den = &(&self.den * &h.den) + &(&self.num * &h.num);
        Tf::from_polys(num, den)
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Tf {
        Tf {
            num: self.num.scale(k),
            den: self.den.clone(),
        }
    }

    /// The value at complex `s`.
    pub fn eval(&self, s: Complex) -> Complex {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// The frequency response `G(jω)` at `omega_rad_s`.
    pub fn freq_response(&self, omega_rad_s: f64) -> Complex {
        self.eval(Complex::new(0.0, omega_rad_s))
    }

    /// The steady-state gain `G(0)`: `±∞` when the denominator has a root at 0 and the
    /// numerator does not, NaN for 0/0 cancellations that were not simplified.
    pub fn dc_gain(&self) -> f64 {
        let n = self.num.coeff(0);
        let d = self.den.coeff(0);
        if d == 0.0 {
            if n == 0.0 {
                // Cancel common factors of s exactly.
                let k = self.num.zero_roots().min(self.den.zero_roots());
                let n2 = self.num.coeff(k);
                let d2 = self.den.coeff(k);
                if d2 == 0.0 {
                    return if n2 == 0.0 {
                        f64::NAN
                    } else {
                        n2.signum() * f64::INFINITY
                    };
                }
                return n2 / d2;
            }
            return n.signum() * f64::INFINITY;
        }
        n / d
    }

    /// The poles (roots of the denominator).
    pub fn poles(&self) -> Vec<Complex> {
        self.den.roots()
    }

    /// The zeros (roots of the numerator).
    pub fn zeros(&self) -> Vec<Complex> {
        self.num.roots()
    }

    /// The same transfer function with a monic denominator.
    pub fn normalized(&self) -> Tf {
        let l = self.den.leading();
        Tf {
            num: self.num.scale(1.0 / l),
            den: self.den.scale(1.0 / l),
        }
    }
}

impl fmt::Display for Tf {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}) / ({})", self.num, self.den)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feedback_of_integrator_is_first_order() {
        // 1/s with unity feedback → 1/(s + 1).
        let g = Tf::new(vec![1.0], vec![0.0, 1.0]).unwrap();
        let t = g.feedback(&Tf::gain(1.0)).unwrap();
        assert_eq!(t.num().coeffs(), &[1.0]);
        assert_eq!(t.den().coeffs(), &[1.0, 1.0]);
        assert_eq!(t.dc_gain(), 1.0);
        assert_eq!(g.dc_gain(), f64::INFINITY);
    }

    #[test]
    fn improper_is_detected() {
        let lead = Tf::polynomial(Poly::new(vec![1.0, 0.4, 0.04]));
        assert!(!lead.is_proper());
        assert!(matches!(
            lead.require_proper("lead"),
            Err(Error::Improper { .. })
        ));
        let z = lead.zeros();
        assert!(z
            .iter()
            .all(|z| (z.re + 5.0).abs() < 1e-6 && z.im.abs() < 1e-6));
    }

    #[test]
    fn frequency_response_of_first_order() {
        let g = Tf::new(vec![1.0], vec![1.0, 1.0]).unwrap();
        let r = g.freq_response(1.0);
        assert!((r.norm() - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((r.arg() + std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }
}
