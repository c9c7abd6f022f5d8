//! State-space systems `ẋ = A x + B u, y = C x + D u` (continuous) and
//! `x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]` (discrete).
//!
//! The time domain is part of the type ([`Continuous`] or [`Discrete`]), so a continuous system
//! cannot be stepped as if it were discrete, nor two domains interconnected.

use super::{Complex, Tf};
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// Marker: continuous time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continuous;

/// Marker: discrete time with sample period `dt_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discrete {
    /// The sample period (s).
    pub dt_s: f64,
}

/// A time domain: [`Continuous`] or [`Discrete`].
pub trait Domain: Copy + std::fmt::Debug + PartialEq {}
impl Domain for Continuous {}
impl Domain for Discrete {}

/// A state-space system in time domain `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace<T: Domain> {
    /// State matrix (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix (n × m).
    pub b: DMatrix<f64>,
    /// Output matrix (p × n).
    pub c: DMatrix<f64>,
    /// Feedthrough (p × m).
    pub d: DMatrix<f64>,
    /// The time domain.
    pub domain: T,
}

fn check_dims(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<(), Error> {
    let n = a.nrows();
    let dim = |what: &str, expected: usize, got: usize| {
        if expected == got {
            Ok(())
        } else {
            Err(Error::Dimension {
                what: what.into(),
                expected,
                got,
            })
        }
    };
    dim("A columns", n, a.ncols())?;
    dim("B rows", n, b.nrows())?;
    dim("C columns", n, c.ncols())?;
    dim("D rows", c.nrows(), d.nrows())?;
    dim("D columns", b.ncols(), d.ncols())?;
    let finite = a.iter().chain(b.iter()).chain(c.iter()).chain(d.iter());
    if finite.into_iter().any(|v| !v.is_finite()) {
        return Err(Error::Degenerate {
            what: "state-space system".into(),
            reason: "a matrix entry is not finite".into(),
        });
    }
    Ok(())
}

impl<T: Domain> StateSpace<T> {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

    /// The eigenvalues of A (continuous: poles in s; discrete: poles in z).
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the QR iteration does not converge (see [`super::eigenvalues`]).
    pub fn poles(&self) -> Result<Vec<Complex>, Error> {
        super::eigenvalues(&self.a).ok_or_else(|| Error::Degenerate {
            what: "state matrix".into(),
            reason: "its eigenvalues did not converge".into(),
        })
    }

    /// Keeps only the outputs listed in `rows` (in that order).
    ///
    /// # Errors
    /// [`Error::Dimension`] when a row index is out of range.
    pub fn select_outputs(&self, rows: &[usize]) -> Result<Self, Error> {
        for &r in rows {
            if r >= self.n_outputs() {
                return Err(Error::Dimension {
                    what: "output index".into(),
                    expected: self.n_outputs(),
                    got: r,
                });
            }
        }
        Ok(Self {
            a: self.a.clone(),
            b: self.b.clone(),
            c: self.c.select_rows(rows),
            d: self.d.select_rows(rows),
            domain: self.domain,
        })
    }

    /// The transfer matrix entry from input `j` to output `i` evaluated at complex `z`
    /// (`s` for continuous, `z` for discrete): `C (zI − A)⁻¹ B + D`.
    ///
    /// Returns NaN when `z` is an eigenvalue of A.
    pub fn eval(&self, z: Complex, i: usize, j: usize) -> Complex {
        let n = self.n_states();
        let d = Complex::new(self.d[(i, j)], 0.0);
        if n == 0 {
            return d;
        }
        let m = DMatrix::<Complex>::from_fn(n, n, |r, c| {
            let diag = if r == c { z } else { Complex::new(0.0, 0.0) };
            diag - Complex::new(self.a[(r, c)], 0.0)
        });
        let b = DVector::<Complex>::from_fn(n, |r, _| Complex::new(self.b[(r, j)], 0.0));
        match m.lu().solve(&b) {
            Some(x) => (0..n).fold(d, |acc, k| acc + Complex::new(self.c[(i, k)], 0.0) * x[k]),
            None => Complex::new(f64::NAN, f64::NAN),
        }
    }
}

impl StateSpace<Continuous> {
    /// A continuous system from its matrices.
    ///
    /// # Errors
    /// [`Error::Dimension`] when the shapes do not agree, [`Error::Degenerate`] for non-finite entries.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, Error> {
        check_dims(&a, &b, &c, &d)?;
        Ok(Self {
            a,
            b,
            c,
            d,
            domain: Continuous,
        })
    }

    /// The controllable canonical realisation of a proper SISO transfer function.
    ///
    /// With the denominator made monic, `D(s) = sⁿ + d_{n−1}sⁿ⁻¹ + … + d_0` and
    /// `N(s) = b_n sⁿ + … + b_0`: the feedthrough is `b_n`, and the strictly proper remainder
    /// `N − b_n D` gives C. States are `x₁ = w, x₂ = ẇ, …` for `D(s) w = u`.
    ///
    /// # Errors
    /// [`Error::Improper`] when deg N > deg D.
    pub fn from_tf(tf: &Tf) -> Result<Self, Error> {
        tf.require_proper("transfer function")?;
        let t = tf.normalized();
        let n = t.den().degree();
        let dn = t.num().coeff(n);
        let d = DMatrix::from_element(1, 1, dn);
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        if n > 0 {
            for i in 0..n - 1 {
                a[(i, i + 1)] = 1.0;
            }
            for j in 0..n {
                a[(n - 1, j)] = -t.den().coeff(j);
                c[(0, j)] = t.num().coeff(j) - dn * t.den().coeff(j);
            }
            b[(n - 1, 0)] = 1.0;
        }
        Self::new(a, b, c, d)
    }

    /// The series connection `other ∘ self` (self's outputs feed other's inputs).
    ///
    /// State order: self's states, then other's.
    ///
    /// # Errors
    /// [`Error::Dimension`] when self's outputs do not match other's inputs.
    pub fn series(&self, other: &Self) -> Result<Self, Error> {
        if self.n_outputs() != other.n_inputs() {
            return Err(Error::Dimension {
                what: "series connection".into(),
                expected: other.n_inputs(),
                got: self.n_outputs(),
            });
        }
        let (n1, n2) = (self.n_states(), other.n_states());
        let m = self.n_inputs();
        let p = other.n_outputs();
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&other.b * &self.c));
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, m))
            .copy_from(&(&other.b * &self.d));
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&(&other.d * &self.c));
        c.view_mut((0, n1), (p, n2)).copy_from(&other.c);
        let d = &other.d * &self.d;
        Self::new(a, b, c, d)
    }

    /// Negative feedback `u = r − K y` around this system with the feedback system `k`
    /// (`k` takes this system's outputs and returns as many signals as this system has inputs).
    ///
    /// With `e = r − y_k`, `y = C x + D e`, `y_k = C_k x_k + D_k y`, the loop algebra needs
    /// `(I + D D_k)` to be invertible. State order: this system's states, then `k`'s. The
    /// outputs are this system's outputs.
    ///
    /// # Errors
    /// [`Error::Dimension`] on mismatched sizes, [`Error::Degenerate`] for an algebraic loop
    /// with singular `I + D D_k`.
    pub fn feedback(&self, k: &Self) -> Result<Self, Error> {
        if k.n_inputs() != self.n_outputs() || k.n_outputs() != self.n_inputs() {
            return Err(Error::Dimension {
                what: "feedback connection".into(),
                expected: self.n_inputs(),
                got: k.n_outputs(),
            });
        }
        let (n1, n2) = (self.n_states(), k.n_states());
        let m = self.n_inputs();
        let p = self.n_outputs();
        // e = r − C_k x_k − D_k (C x + D e)  ⇒  (I + D_k D) e = r − D_k C x − C_k x_k
        let s = DMatrix::<f64>::identity(m, m) + &k.d * &self.d;
        let s_inv = s.try_inverse().ok_or_else(|| Error::Degenerate {
            what: "feedback connection".into(),
            reason: "the algebraic loop I + D_k D is singular".into(),
        })?;
        // e = E_x x + E_k x_k + E_r r
        let e_x = -(&s_inv * &k.d * &self.c);
        let e_k = -(&s_inv * &k.c);
        let e_r = s_inv.clone();
        // y = C x + D e
        let y_x = &self.c + &self.d * &e_x;
        let y_k = &self.d * &e_k;
        let y_r = &self.d * &e_r;
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1))
            .copy_from(&(&self.a + &self.b * &e_x));
        a.view_mut((0, n1), (n1, n2)).copy_from(&(&self.b * &e_k));
        a.view_mut((n1, 0), (n2, n1)).copy_from(&(&k.b * &y_x));
        a.view_mut((n1, n1), (n2, n2))
            .copy_from(&(&k.a + &k.b * &y_k));
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&(&self.b * &e_r));
        b.view_mut((n1, 0), (n2, m)).copy_from(&(&k.b * &y_r));
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&y_x);
        c.view_mut((0, n1), (p, n2)).copy_from(&y_k);
        Self::new(a, b, c, y_r)
    }

    /// The frequency response from input `j` to output `i` at `omega_rad_s`.
    pub fn freq_response(&self, omega_rad_s: f64, i: usize, j: usize) -> Complex {
        self.eval(Complex::new(0.0, omega_rad_s), i, j)
    }

    /// The steady-state gain matrix `D − C A⁻¹ B`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when A is singular (a pole at the origin).
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, Error> {
        if self.n_states() == 0 {
            return Ok(self.d.clone());
        }
        let x = self
            .a
            .clone()
            .lu()
            .solve(&self.b)
            .ok_or_else(|| Error::Degenerate {
                what: "DC gain".into(),
                reason: "A is singular (a pole at s = 0)".into(),
            })?;
        Ok(&self.d - &self.c * x)
    }
}

impl StateSpace<Discrete> {
    /// A discrete system from its matrices and sample period.
    ///
    /// # Errors
    /// As [`StateSpace::<Continuous>::new`], and a non-positive sample period.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        dt_s: f64,
    ) -> Result<Self, Error> {
        crate::error::require_positive("dt_s", dt_s)?;
        check_dims(&a, &b, &c, &d)?;
        Ok(Self {
            a,
            b,
            c,
            d,
            domain: Discrete { dt_s },
        })
    }

    /// The sample period (s).
    pub fn dt_s(&self) -> f64 {
        self.domain.dt_s
    }

    /// The steady-state gain `D + C (I − A)⁻¹ B`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when `I − A` is singular (a pole at z = 1).
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, Error> {
        let n = self.n_states();
        if n == 0 {
            return Ok(self.d.clone());
        }
        let m = DMatrix::<f64>::identity(n, n) - &self.a;
        let x = m.lu().solve(&self.b).ok_or_else(|| Error::Degenerate {
            what: "DC gain".into(),
            reason: "I − A is singular (a pole at z = 1)".into(),
        })?;
        Ok(&self.d + &self.c * x)
    }

    /// Simulates from `x0` with the inputs held over each sample (`u` is m × N, one column per
    /// sample). Returns the outputs (p × N), `y[k] = C x[k] + D u[k]`.
    ///
    /// # Errors
    /// [`Error::Dimension`] when `x0` or `u` has the wrong number of rows.
    pub fn simulate(&self, x0: &DVector<f64>, u: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
        if x0.len() != self.n_states() {
            return Err(Error::Dimension {
                what: "initial state".into(),
                expected: self.n_states(),
                got: x0.len(),
            });
        }
        if u.nrows() != self.n_inputs() {
            return Err(Error::Dimension {
                what: "input rows".into(),
                expected: self.n_inputs(),
                got: u.nrows(),
            });
        }
        let n_samples = u.ncols();
        let mut y = DMatrix::zeros(self.n_outputs(), n_samples);
        let mut x = x0.clone();
        for k in 0..n_samples {
            let uk = u.column(k);
            y.set_column(k, &(&self.c * &x + &self.d * uk));
            x = &self.a * &x + &self.b * uk;
        }
        Ok(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realisation_matches_transfer_function() {
        let tf = Tf::new(vec![2.0, 1.0, 0.5], vec![6.0, 5.0, 1.0]).unwrap();
        let ss = StateSpace::<Continuous>::from_tf(&tf).unwrap();
        for w in [0.0, 0.3, 1.0, 7.0, 100.0] {
            let a = ss.freq_response(w, 0, 0);
            let b = tf.freq_response(w);
            assert!((a - b).norm() < 1e-12 * (1.0 + b.norm()));
        }
    }

    #[test]
    fn feedback_poles_are_characteristic_roots() {
        // G = 1/(s(s+1)), unity feedback: s² + s + 1.
        let g =
            StateSpace::<Continuous>::from_tf(&Tf::new(vec![1.0], vec![0.0, 1.0, 1.0]).unwrap())
                .unwrap();
        let k = StateSpace::<Continuous>::from_tf(&Tf::gain(1.0)).unwrap();
        let cl = g.feedback(&k).unwrap();
        let mut p = cl.poles().unwrap();
        p.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert!((p[1] - Complex::new(-0.5, 0.75f64.sqrt())).norm() < 1e-12);
        assert!((cl.dc_gain().unwrap()[(0, 0)] - 1.0).abs() < 1e-12);
    }
}
