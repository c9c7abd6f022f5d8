//! Discretisation of continuous state-space systems.
//!
//! ## Which method when
//! - [`Discretization::Zoh`] is **exact** when the input is held constant over each sample
//!   (a D/A converter's output, a digital controller's command). It keeps the DC gain exactly.
//! - [`Foh`] (first-order hold) is **exact** when the input is linear between samples, and the
//!   right choice for simulating a smooth command sampled at `dt`: its error is that of linear
//!   interpolation of the input, `O(dt²·ü)`, with no error from the dynamics however stiff.
//!   Its interval form `x[k+1] = Φ x[k] + Γ_b u(t_k⁺) + Γ_e u(t_{k+1}⁻)` takes the input's
//!   limits from inside the interval, so a command that jumps at a sample instant is exact too.
//! - [`Discretization::Tustin`] (bilinear, optionally prewarped at one frequency) maps the
//!   frequency axis onto the unit circle with warping `ω_d = (2/dt) tan(ω dt/2)`; it is the
//!   usual choice for turning a continuous *compensator* into a difference equation when its
//!   frequency response matters more than its step response. Not exact for any input class.
//!
//! ZOH and FOH are computed from one matrix exponential of an augmented matrix (Van Loan):
//! ```text
//!        ⎡A  B  0⎤            ⎡Φ  Γ₀  Γ₁⎤
//! exp( h ⎢0  0  I⎥ / …) ,  =  ⎢0  I   hI⎥ ,   Φ = e^{Ah}, Γ₀ = ∫₀ʰ e^{Aσ} dσ B,
//!        ⎣0  0  0⎦            ⎣0  0   I ⎦     Γ₁ = ∫₀ʰ e^{Aσ} (h − σ) dσ B
//! ```
//! For `u(t_k + τ) = u_b + (u_e − u_b) τ/h`:
//! `x[k+1] = Φ x[k] + Γ₀ u_b + (Γ₁/h)(u_e − u_b)`, i.e. `Γ_b = Γ₀ − Γ₁/h`, `Γ_e = Γ₁/h`.

use super::ss::{Continuous, Discrete, StateSpace};
use crate::error::require_positive;
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// How to turn a continuous system into a discrete one.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Discretization {
    /// Zero-order hold: exact for piecewise-constant inputs.
    Zoh,
    /// Bilinear transform; with `prewarp_rad_s = Some(ω)` the response at ω is matched exactly.
    Tustin {
        /// Frequency (rad/s) at which the discrete response equals the continuous one.
        prewarp_rad_s: Option<f64>,
    },
}

/// `(Φ, Γ₀, Γ₁/h)`.
type VanLoanBlocks = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// The blocks `Φ`, `Γ₀`, `Γ₁` of the augmented exponential (see the module docs).
///
/// # Errors
/// [`Error::NonFinite`] when the exponential overflows (or `A h`, `B h` do).
fn van_loan(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Result<VanLoanBlocks, Error> {
    let (n, m) = (a.nrows(), b.ncols());
    let size = n + 2 * m;
    let mut big = DMatrix::<f64>::zeros(size, size);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    big.view_mut((0, n), (n, m)).copy_from(&(b * h));
    big.view_mut((n, n + m), (m, m))
        .copy_from(&DMatrix::<f64>::identity(m, m));
    let e = super::expm(&big).ok_or_else(|| exp_overflow(h))?;
    let phi = e.view((0, 0), (n, n)).into_owned();
    let g0 = e.view((0, n), (n, m)).into_owned();
    // The top-right block of exp(M) is ∫₀¹ e^{Ahσ}(1 − σ) dσ · Bh = Γ₁/h.
    let g1_over_h = e.view((0, n + m), (n, m)).into_owned();
    Ok((phi, g0, g1_over_h))
}

/// The error of an overflowing exponential over a step of `h` seconds.
fn exp_overflow(h: f64) -> Error {
    Error::NonFinite {
        what: format!("the matrix exponential over dt = {h:e} s"),
        reason: "the system's rates times the step overflow f64 (a time constant, gain or \
                 frequency far outside the physical range, or an extreme step)"
            .into(),
    }
}

impl StateSpace<Continuous> {
    /// Discretises with sample period `dt_s`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `dt_s` or prewarp frequency,
    /// [`Error::Degenerate`] when Tustin's `I − A dt/2` is singular, [`Error::NonFinite`] when
    /// the ZOH exponential overflows.
    pub fn discretize(
        &self,
        dt_s: f64,
        method: Discretization,
    ) -> Result<StateSpace<Discrete>, Error> {
        require_positive("dt_s", dt_s)?;
        match method {
            Discretization::Zoh => {
                let (phi, g0, _) = van_loan(&self.a, &self.b, dt_s)?;
                StateSpace::<Discrete>::new(phi, g0, self.c.clone(), self.d.clone(), dt_s)
            }
            Discretization::Tustin { prewarp_rad_s } => {
                // With prewarping, s = (ω / tan(ω dt/2)) (z − 1)/(z + 1); plain: s = (2/dt)(z−1)/(z+1).
                let k = match prewarp_rad_s {
                    None => 2.0 / dt_s,
                    Some(w) => {
                        require_positive("prewarp_rad_s", w)?;
                        if w * dt_s / 2.0 >= std::f64::consts::FRAC_PI_2 {
                            return Err(Error::invalid(
                                "prewarp_rad_s",
                                format!(
                                    "must be below the Nyquist frequency π/dt = {} rad/s",
                                    std::f64::consts::PI / dt_s
                                ),
                            ));
                        }
                        w / (w * dt_s / 2.0).tan()
                    }
                };
                // With T = 2/k: A_d = (I − A T/2)⁻¹(I + A T/2), B_d = (I − A T/2)⁻¹ B T,
                // C_d = C (I − A T/2)⁻¹, D_d = D + C (I − A T/2)⁻¹ B T/2.
                let n = self.n_states();
                let t = 2.0 / k;
                let i = DMatrix::<f64>::identity(n, n);
                let m = &i - &self.a * (t / 2.0);
                let m_inv = m.try_inverse().ok_or_else(|| Error::Degenerate {
                    what: "Tustin discretisation".into(),
                    reason: "I − A·dt/2 is singular (a pole at 2/dt)".into(),
                })?;
                let ad = &m_inv * (&i + &self.a * (t / 2.0));
                let bd = &m_inv * &self.b * t;
                let cd = &self.c * &m_inv;
                let dd = &self.d + &self.c * &m_inv * &self.b * (t / 2.0);
                // Balance the B/C scaling so that both carry √T (the usual symmetric form).
                let s = t.sqrt();
                StateSpace::<Discrete>::new(ad, bd / s, cd * s, dd, dt_s)
            }
        }
    }

    /// The first-order-hold discretisation with sample period `dt_s` (see [`Foh`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `dt_s`,
    /// [`Error::NonFinite`] when the exponential overflows.
    pub fn discretize_foh(&self, dt_s: f64) -> Result<Foh, Error> {
        require_positive("dt_s", dt_s)?;
        let (phi, g0, g1h) = van_loan(&self.a, &self.b, dt_s)?;
        Ok(Foh {
            gamma_begin: &g0 - &g1h,
            gamma_end: g1h,
            phi,
            c: self.c.clone(),
            d: self.d.clone(),
            dt_s,
        })
    }
}

impl StateSpace<Continuous> {
    /// The weight of an input that decays exponentially over the interval,
    /// `u(t_k + σ) = u_k e^{−p σ}`: `Γ_p = ∫₀ʰ e^{A(h−σ)} B e^{−pσ} dσ`, so that
    /// `x[k+1] = Φ x[k] + Γ_p u_k` (exact). It is the top-right block of
    /// `exp([[A h, B h], [0, −p h I]])` (Van Loan). Used with [`Foh`] for commands made of a
    /// polynomial part and a decaying transient (the full feedforward correction).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive `dt_s` or a non-finite `rate_rad_s`,
    /// [`Error::NonFinite`] when the exponential overflows.
    pub fn exponential_input_weight(
        &self,
        dt_s: f64,
        rate_rad_s: f64,
    ) -> Result<DMatrix<f64>, Error> {
        require_positive("dt_s", dt_s)?;
        crate::error::require_finite("rate_rad_s", rate_rad_s)?;
        let (n, m) = (self.n_states(), self.n_inputs());
        let mut big = DMatrix::<f64>::zeros(n + m, n + m);
        big.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt_s));
        big.view_mut((0, n), (n, m)).copy_from(&(&self.b * dt_s));
        big.view_mut((n, n), (m, m))
            .copy_from(&(DMatrix::<f64>::identity(m, m) * (-rate_rad_s * dt_s)));
        let e = super::expm(&big).ok_or_else(|| exp_overflow(dt_s))?;
        Ok(e.view((0, n), (n, m)).into_owned())
    }
}

/// A continuous system discretised exactly for inputs that are linear over each interval:
/// `x[k+1] = Φ x[k] + Γ_b u_b + Γ_e u_e` where `u_b = u(t_k⁺)` and `u_e = u(t_{k+1}⁻)`,
/// and `y[k] = C x[k] + D u(t_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Foh {
    /// `Φ = e^{A dt}`.
    pub phi: DMatrix<f64>,
    /// The weight of the input at the start of the interval.
    pub gamma_begin: DMatrix<f64>,
    /// The weight of the input at the end of the interval.
    pub gamma_end: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough.
    pub d: DMatrix<f64>,
    /// Sample period (s).
    pub dt_s: f64,
}

impl Foh {
    /// One interval: the state at `t_{k+1}` from the state at `t_k` and the input's limits
    /// inside the interval.
    pub fn step(
        &self,
        x: &DVector<f64>,
        u_begin: &DVector<f64>,
        u_end: &DVector<f64>,
    ) -> DVector<f64> {
        &self.phi * x + &self.gamma_begin * u_begin + &self.gamma_end * u_end
    }

    /// Simulates a single-input system over `n_intervals` intervals from `x0`; `input(k)` gives
    /// `(u(t_k⁺), u(t_{k+1}⁻))` for interval k. Returns the states at `t_0 … t_N` as columns
    /// (n × (N + 1)).
    ///
    /// # Errors
    /// [`Error::Dimension`] when the system is not single-input or `x0` has the wrong size.
    pub fn simulate_states(
        &self,
        x0: &DVector<f64>,
        n_intervals: usize,
        mut input: impl FnMut(usize) -> (f64, f64),
    ) -> Result<DMatrix<f64>, Error> {
        let n = self.phi.nrows();
        if self.gamma_begin.ncols() != 1 {
            return Err(Error::Dimension {
                what: "FOH simulation inputs".into(),
                expected: 1,
                got: self.gamma_begin.ncols(),
            });
        }
        if x0.len() != n {
            return Err(Error::Dimension {
                what: "initial state".into(),
                expected: n,
                got: x0.len(),
            });
        }
        let mut out = DMatrix::zeros(n, n_intervals + 1);
        out.set_column(0, x0);
        let mut x = x0.clone();
        let gb = self.gamma_begin.column(0);
        let ge = self.gamma_end.column(0);
        for k in 0..n_intervals {
            let (ub, ue) = input(k);
            x = &self.phi * &x + gb * ub + ge * ue;
            out.set_column(k + 1, &x);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Tf;

    fn first_order() -> StateSpace<Continuous> {
        StateSpace::<Continuous>::from_tf(&Tf::new(vec![2.0], vec![1.0, 0.5]).unwrap()).unwrap()
    }

    #[test]
    fn zoh_of_first_order_is_closed_form() {
        // 2/(1 + 0.5 s): pole −2, Φ = e^{−2h}, Γ₀ = (1 − e^{−2h})·(b/2).
        let h = 0.1;
        let d = first_order().discretize(h, Discretization::Zoh).unwrap();
        assert!((d.a[(0, 0)] - (-2.0 * h).exp()).abs() < 1e-15);
        assert!((d.dc_gain().unwrap()[(0, 0)] - 2.0).abs() < 1e-13);
    }

    #[test]
    fn foh_is_exact_for_a_ramp() {
        // u = t into 2/(1+0.5s): y(t) = 2(t − 0.5) + e^{−2t}.
        let sys = first_order();
        let h = 0.05;
        let foh = sys.discretize_foh(h).unwrap();
        let x0 = DVector::zeros(1);
        let xs = foh
            .simulate_states(&x0, 40, |k| (k as f64 * h, (k + 1) as f64 * h))
            .unwrap();
        for k in 0..=40 {
            let t = k as f64 * h;
            let y = (sys.c.clone() * xs.column(k))[(0, 0)];
            let exact = 2.0 * (t - 0.5) + (-2.0 * t).exp();
            assert!((y - exact).abs() < 1e-13, "t={t}: {y} vs {exact}");
        }
    }

    #[test]
    fn exponential_input_weight_is_closed_form() {
        // ẋ = −2x + b u with u = e^{−pσ}, x(0) = 0: x(h) = b (e^{−ph} − e^{−2h})/(2 − p).
        let sys = first_order();
        let (h, p) = (0.1, 5.0);
        let g = sys.exponential_input_weight(h, p).unwrap();
        let b = sys.b[(0, 0)];
        let expected = b * ((-p * h).exp() - (-2.0 * h).exp()) / (2.0 - p);
        assert!(
            (g[(0, 0)] - expected).abs() < 1e-15,
            "{} vs {expected}",
            g[(0, 0)]
        );
    }

    #[test]
    fn tustin_prewarp_matches_at_the_frequency() {
        let sys =
            StateSpace::<Continuous>::from_tf(&Tf::new(vec![1.0], vec![1.0, 0.2, 0.01]).unwrap())
                .unwrap();
        let (h, w) = (0.05, 8.0);
        let d = sys
            .discretize(
                h,
                Discretization::Tustin {
                    prewarp_rad_s: Some(w),
                },
            )
            .unwrap();
        let z = crate::lti::Complex::new(0.0, w * h).exp();
        let a = d.eval(z, 0, 0);
        let b = sys.freq_response(w, 0, 0);
        assert!((a - b).norm() < 1e-12 * b.norm());
    }
}
