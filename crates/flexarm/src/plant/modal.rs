//! The arm as a continuous beam: an Euler–Bernoulli beam clamped to the hub, with a tip mass M
//! and an optional rotary inertia J_t, in its first N bending modes (issue 12).
//!
//! ## The model
//! The hub angle `x(t)` is imposed by the servo (the paper's servo-position assumption: the beam
//! does not load the servo). With `w(s, t)` the deflection from the line through the hub at
//! angle x (s from the hub, 0 ≤ s ≤ L), the absolute transverse displacement is `s x + w`, and
//! ```text
//!   ρA (s ẍ + ẅ) + EI w'''' = 0,                 w(0) = w'(0) = 0,
//!   M (L ẍ + ẅ(L)) = EI w'''(L),                 J_t (ẍ + ẅ'(L)) = −EI w''(L).
//! ```
//! With `w = Σ φ_i(s) q_i(t)` in the modes of the beam with its tip body, mass-normalised,
//! `∫ρA φ_i φ_j ds + M φ_i(L) φ_j(L) + J_t φ_i'(L) φ_j'(L) = δ_ij`, each mode is a base-excited
//! oscillator, with modal damping ζ_i:
//! ```text
//!   q̈_i + 2ζ_iω_i q̇_i + ω_i² q_i = −Γ_i ẍ,    Γ_i = ∫ρA s φ_i ds + M L φ_i(L) + J_t φ_i'(L),
//! ```
//! `Γ_i` the participation factor of the hub's angular acceleration (the rigid rotation `s`,
//! slope 1, projected on mode i). The tip angle is `y = x + w(L)/L = x + Σ φ_i(L) q_i / L`.
//!
//! ## The frequency equation
//! With `ξ = s/L`, `β⁴ = ρAω²/EI`, `λ = βL`, `μ = M/(ρAL)`, `j = J_t/(ρAL³)`, a mode is
//! `W(ξ) = A(cosh λξ − cos λξ) + B(sinh λξ − sin λξ)` (clamped at ξ = 0). The tip conditions,
//! `W'' = jλ⁴ W'` and `W''' = −μλ⁴ W` at ξ = 1, give (divided by λ² and λ³)
//! ```text
//!   A[(ch + c) − jλ³(sh + s)] + B[(sh + s) − jλ³(ch − c)] = 0
//!   A[(sh − s) + μλ(ch − c)]  + B[(ch + c) + μλ(sh − s)]  = 0
//! ```
//! (c = cos λ, ch = cosh λ, …), whose determinant, halved, is the frequency equation
//! ```text
//!   1 + c·ch + μλ(c·sh − s·ch) − jλ³(s·ch + c·sh) + μjλ⁴(1 − c·ch) = 0.
//! ```
//! At `j = 0` it is the equation of issue 12 (Blevins, "Formulas for natural frequency and mode
//! shape", Table 8-1); its limits are right: μ → ∞ gives the clamped-pinned `tan λ = tanh λ`,
//! j → ∞ the clamped-sliding `tan λ = −tanh λ`, both the clamped-clamped `c·ch = 1`.
//! [`frequency_function`] is it divided by `cosh λ` (bounded by a polynomial in λ: no
//! overflow), and [`frequency_roots`] brackets every root by sign changes on a grid much finer
//! than the roots' spacing (π asymptotically) and refines each by bisection to full precision
//! — no initial guesses from a table.

use crate::error::{require_in, require_non_negative, require_positive, Number};
use crate::limits::{DAMPING_RATIO, PAYLOAD_INERTIA_KG_M2};
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// The most modes a [`ModalBeam`] may have (`[arm.beam] modes`, 1–8).
pub const MAX_MODES: usize = 8;

/// The grid step of the root scan in λ (well below the roots' spacing, which is never below
/// about 1 for roots above the first and tends to π; see [`frequency_roots`]).
const SCAN_STEP: f64 = 0.01;

/// The frequency equation of a clamped beam with a tip mass ratio `mu` = M/(ρAL) and rotary
/// inertia ratio `j` = J_t/(ρAL³), divided by `cosh λ` (module docs):
/// `[1 + c·ch + μλ(c·sh − s·ch) − jλ³(s·ch + c·sh) + μjλ⁴(1 − c·ch)] / ch`.
///
/// ```
/// // The bare clamped-free beam's first root, λ₁ = 1.8751 (Blevins).
/// let f = |l| flexarm::plant::frequency_function(l, 0.0, 0.0);
/// assert!(f(1.87) * f(1.88) < 0.0);
/// ```
pub fn frequency_function(lambda: f64, mu: f64, j: f64) -> f64 {
    let (s, c) = lambda.sin_cos();
    let ch = lambda.cosh();
    let th = lambda.tanh();
    let inv = 1.0 / ch;
    inv + c + mu * lambda * (c * th - s) - j * lambda.powi(3) * (s + c * th)
        + mu * j * lambda.powi(4) * (inv - c)
}

/// The first `n` roots λ_1 < … < λ_n of [`frequency_function`] (λ = βL, dimensionless).
///
/// The scan: λ from a small start (below the first root for every mass and inertia ratio; the
/// first root is near `(3/(μ + 0.24 + 3j))^{1/4}`, so the start is a tenth of that) on a grid
/// of [`SCAN_STEP`] (and, below 1, a geometric grid of 1 %), a root at each sign change; each
/// bracket bisected until it is as narrow as f64 allows. The function has no root at λ = 0
/// (it is 2 there) and its roots are simple.
///
/// # Errors
/// [`Error::InvalidParameter`] for a negative or non-finite ratio (`tip_mass_ratio`,
/// `tip_inertia_ratio`) or `n` outside 1–[`MAX_MODES`] (`modes`).
pub fn frequency_roots(mu: f64, j: f64, n: usize) -> Result<Vec<f64>, Error> {
    let mu = require_non_negative("tip_mass_ratio", mu)?;
    let j = require_non_negative("tip_inertia_ratio", j)?;
    require_modes(n)?;
    let f = |l: f64| frequency_function(l, mu, j);
    let first_estimate = (3.0 / (mu + 0.24 + 3.0 * j)).powf(0.25);
    let mut lo = 0.1 * first_estimate.min(1.0);
    let mut f_lo = f(lo);
    let mut roots = Vec::with_capacity(n);
    // The scan ends long after the n-th root (the k-th root is below kπ + π for every ratio).
    let limit = (n as f64 + 2.0) * std::f64::consts::PI;
    while roots.len() < n && lo < limit {
        let hi = if lo < 1.0 {
            (lo * 1.01).min(lo + SCAN_STEP)
        } else {
            lo + SCAN_STEP
        };
        let f_hi = f(hi);
        if f_hi == 0.0 {
            roots.push(hi);
            // Step past the exact root so it is not bracketed twice.
            lo = hi + 0.5 * SCAN_STEP;
            f_lo = f(lo);
            continue;
        }
        if f_lo.signum() != f_hi.signum() {
            roots.push(bisect(&f, lo, hi, f_lo));
        }
        (lo, f_lo) = (hi, f_hi);
    }
    if roots.len() < n {
        return Err(Error::Degenerate {
            what: "the beam's frequency equation".into(),
            reason: format!(
                "only {} of {n} roots found below λ = {}",
                roots.len(),
                Number(limit)
            ),
        });
    }
    Ok(roots)
}

/// Bisection of `f` on `[lo, hi]` with `f(lo) = f_lo` of the other sign than `f(hi)`, until the
/// midpoint is one of the ends (the bracket is two adjacent floats).
fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return mid;
        }
        let fm = f(mid);
        if fm == 0.0 {
            return mid;
        }
        if fm.signum() == f_lo.signum() {
            (lo, f_lo) = (mid, fm);
        } else {
            hi = mid;
        }
    }
}

fn require_modes(n: usize) -> Result<usize, Error> {
    if (1..=MAX_MODES).contains(&n) {
        Ok(n)
    } else {
        Err(Error::invalid(
            "modes",
            format!("{n} is outside 1–{MAX_MODES}"),
        ))
    }
}

/// The plain numbers of a clamped beam with a tip body (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamSection {
    /// Length L (m).
    pub length_m: f64,
    /// Flexural rigidity EI (N·m²).
    pub flexural_rigidity_n_m2: f64,
    /// Mass per unit length ρA (kg/m).
    pub mass_per_length_kg_per_m: f64,
    /// Tip mass M (kg).
    pub tip_mass_kg: f64,
    /// Rotary inertia of the tip body about its centre, J_t (kg·m²).
    pub tip_inertia_kg_m2: f64,
}

/// One bending mode of a [`ModalBeam`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// λ_i = β_i L, the root of the frequency equation.
    pub lambda: f64,
    /// ω_i = λ_i² √(EI/(ρA L⁴)) (rad/s).
    pub omega_rad_s: f64,
    /// ζ_i.
    pub damping_ratio: f64,
    /// Γ_i = ∫ρA s φ_i ds + M L φ_i(L) + J_t φ_i'(L) (√kg·m): the participation of the hub's
    /// angular acceleration (module docs).
    pub participation: f64,
    /// φ_i(L), the mass-normalised shape at the tip (1/√kg).
    pub tip_shape: f64,
    /// φ_i'(L), its slope at the tip (1/(√kg·m)).
    pub tip_slope: f64,
    /// φ_i''(0), its curvature at the root (1/(√kg·m²)): the root bending moment, which a strain
    /// gauge at the hub reads, is `EI Σ φ_i''(0) q_i` ([`ModalBeam::strain_gauge_tip_angle_row`]).
    pub root_curvature: f64,
    /// The mode's share of the quasi-static tip deflection under a constant hub acceleration,
    /// `Γ_i φ_i(L)/ω_i²` (m per rad/s²; the deflection is minus the sum, see
    /// [`ModalBeam::static_tip_deflection_m`]).
    pub static_tip_m_per_rad_s2: f64,
}

/// Mode shape coefficients of `W(ξ) = A(ch − c) + B(sh − s)` at the root λ, with `A + B`
/// (small, e^{−λ}-sized) computed without cancellation, so that
/// `A ch(λξ) + B sh(λξ) = ((A+B) e^{λξ} + (A−B) e^{−λξ})/2` is accurate at every ξ.
#[derive(Clone, Copy, Debug)]
struct Shape {
    lambda: f64,
    a: f64,
    b: f64,
    a_plus_b: f64,
}

impl Shape {
    /// From the second (shear) row of the tip conditions, divided by cosh λ: `(a₂, b₂)` with
    /// `b₂ = 1 + c/ch + μλ(th − s/ch) ≥ 1 − 1/ch > 0`, so the null vector `(A, B) = (b₂, −a₂)`
    /// is never zero.
    fn new(lambda: f64, mu: f64) -> Self {
        let (s, c) = lambda.sin_cos();
        let inv = 1.0 / lambda.cosh();
        let th = lambda.tanh();
        let one_minus_th = 2.0 / ((2.0 * lambda).exp() + 1.0);
        let a2 = th - s * inv + mu * lambda * (1.0 - c * inv);
        let b2 = 1.0 + c * inv + mu * lambda * (th - s * inv);
        // A + B = b₂ − a₂, term by term.
        let a_plus_b = one_minus_th + (c + s) * inv - mu * lambda * (one_minus_th + (s - c) * inv);
        Self {
            lambda,
            a: b2,
            b: -a2,
            a_plus_b,
        }
    }

    /// `W''(0)/λ² = A(ch 0 + c 0) + B(sh 0 + s 0) = 2A` (unnormalised).
    fn root_curvature_over_lambda2(&self) -> f64 {
        2.0 * self.a
    }

    /// `(W, W'/λ)` at ξ (unnormalised).
    fn eval(&self, xi: f64) -> (f64, f64) {
        let l = self.lambda * xi;
        let (ep, em) = ((l - self.lambda).exp(), (-l).exp());
        // (A+B) e^{λξ} = (A+B) e^{λ} · e^{λ(ξ−1)}; (A+B) e^{λ} is O(1).
        let grow = self.a_plus_b * self.lambda.exp() * ep;
        let a_minus_b = self.a - self.b;
        let (s, c) = l.sin_cos();
        let w = 0.5 * (grow + a_minus_b * em) - self.a * c - self.b * s;
        let slope = 0.5 * (grow - a_minus_b * em) + self.a * s - self.b * c;
        (w, slope)
    }
}

/// 5-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];
/// Panels of the composite quadrature over ξ ∈ [0, 1]: with λ ≤ 30 a panel spans under half a
/// wave, where 5-point Gauss–Legendre is exact to rounding.
const PANELS: usize = 64;

/// `∫₀¹ g(ξ) dξ` by composite Gauss–Legendre.
fn integrate(g: impl Fn(f64) -> f64) -> f64 {
    let h = 1.0 / PANELS as f64;
    let mut sum = 0.0;
    for p in 0..PANELS {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in GAUSS5 {
            sum += w * g(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// `[arm.beam] modes = N` with its options: the number of modes, the payload's rotary inertia
/// about its centre and the modal damping ratios (the rest: the arm's `damping_ratio`).
#[derive(Clone, Debug, PartialEq)]
pub struct BeamModes {
    /// N, 1–[`MAX_MODES`].
    pub modes: usize,
    /// J_t (kg·m²), 0 for a point mass.
    pub payload_inertia_kg_m2: f64,
    /// ζ_1, ζ_2, … (at most N; the modes beyond take the arm's damping ratio).
    pub damping_ratios: Vec<f64>,
}

impl BeamModes {
    /// The modal model of `beam` with these options, the modes not in `damping_ratios` damped
    /// by `damping_ratio`.
    ///
    /// # Errors
    /// As [`Beam::validate`](super::Beam::validate) and [`ModalBeam::new`].
    pub fn model(&self, beam: &super::Beam, damping_ratio: f64) -> Result<ModalBeam, Error> {
        beam.validate()?;
        ModalBeam::new(
            beam.section(self.payload_inertia_kg_m2),
            self.modes,
            &self.damping_ratios,
            damping_ratio,
        )
    }
}

/// A clamped beam with a tip body in its first N bending modes (module docs).
///
/// ```
/// use flexarm::plant::{BeamSection, ModalBeam};
/// // A bare beam (μ = 0): ω₁ = 1.8751² √(EI/(ρA L⁴)).
/// let b = BeamSection { length_m: 1.0, flexural_rigidity_n_m2: 1.0, mass_per_length_kg_per_m: 1.0,
///                       tip_mass_kg: 0.0, tip_inertia_kg_m2: 0.0 };
/// let m = ModalBeam::new(b, 2, &[], 0.01).unwrap();
/// assert!((m.modes()[0].omega_rad_s - 1.875_104_f64.powi(2)).abs() < 1e-5);
/// assert!((m.modes()[1].omega_rad_s / m.modes()[0].omega_rad_s - 6.267).abs() < 1e-3);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ModalBeam {
    section: BeamSection,
    modes: Vec<Mode>,
}

impl ModalBeam {
    /// The first `n_modes` modes of `section`, mode i damped by `damping_ratios[i]` where given,
    /// else by `default_damping_ratio`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive length, rigidity or mass per length, a
    /// negative tip mass or inertia (the inertia: above [`PAYLOAD_INERTIA_KG_M2`]), a damping ratio outside [`DAMPING_RATIO`]
    /// (`mode_damping_ratios`, `damping_ratio`), more ratios than modes, or `n_modes` outside
    /// 1–[`MAX_MODES`]; [`Error::Degenerate`] if a mode cannot be normalised.
    pub fn new(
        section: BeamSection,
        n_modes: usize,
        damping_ratios: &[f64],
        default_damping_ratio: f64,
    ) -> Result<Self, Error> {
        let l = require_positive("length_m", section.length_m)?;
        let ei = require_positive("flexural_rigidity_n_m2", section.flexural_rigidity_n_m2)?;
        let rho_a = require_positive("mass_per_length_kg_per_m", section.mass_per_length_kg_per_m)?;
        let m_tip = require_non_negative("tip_mass_kg", section.tip_mass_kg)?;
        let j_tip = require_in(
            "payload_inertia_kg_m2",
            require_non_negative("payload_inertia_kg_m2", section.tip_inertia_kg_m2)?,
            PAYLOAD_INERTIA_KG_M2,
        )?;
        require_modes(n_modes)?;
        if damping_ratios.len() > n_modes {
            return Err(Error::invalid(
                "mode_damping_ratios",
                format!(
                    "{} ratios are given for {n_modes} modes",
                    damping_ratios.len()
                ),
            ));
        }
        for &z in damping_ratios {
            require_in(
                "mode_damping_ratios",
                require_non_negative("mode_damping_ratios", z)?,
                DAMPING_RATIO,
            )?;
        }
        require_in(
            "damping_ratio",
            require_non_negative("damping_ratio", default_damping_ratio)?,
            DAMPING_RATIO,
        )?;
        let beam_mass = rho_a * l;
        let (mu, j) = (m_tip / beam_mass, j_tip / (beam_mass * l * l));
        let roots = frequency_roots(mu, j, n_modes)?;
        let omega_scale = (ei / (rho_a * l.powi(4))).sqrt();
        let mut modes = Vec::with_capacity(n_modes);
        for (i, &lambda) in roots.iter().enumerate() {
            let shape = Shape::new(lambda, mu);
            let (w1, s1) = shape.eval(1.0);
            // In ξ: φ(s) = κ W(s/L), φ'(L) = κ λ (W'/λ)(1)/L.
            let slope1 = lambda * s1 / l;
            // Mass: κ²[ρA L ∫W² dξ + M W(1)² + J (λ W'(1)/(λ L))²…] = 1.
            let mass = beam_mass * integrate(|x| shape.eval(x).0.powi(2))
                + m_tip * w1 * w1
                + j_tip * slope1 * slope1;
            if !(mass.is_finite() && mass > 0.0) {
                return Err(Error::Degenerate {
                    what: format!("mode {}", i + 1),
                    reason: "its modal mass is not positive and finite".into(),
                });
            }
            // Sign: the tip moves positively.
            let kappa = w1.signum() / mass.sqrt();
            let moment = beam_mass * l * integrate(|x| x * shape.eval(x).0);
            let participation = kappa * (moment + m_tip * l * w1 + j_tip * slope1);
            let omega = lambda * lambda * omega_scale;
            let tip_shape = kappa * w1;
            modes.push(Mode {
                lambda,
                omega_rad_s: omega,
                damping_ratio: damping_ratios
                    .get(i)
                    .copied()
                    .unwrap_or(default_damping_ratio),
                participation,
                tip_shape,
                tip_slope: kappa * slope1,
                // In ξ: φ''(s) = κ λ² (W''/λ²)(s/L) / L².
                root_curvature: kappa * lambda * lambda * shape.root_curvature_over_lambda2()
                    / (l * l),
                static_tip_m_per_rad_s2: participation * tip_shape / (omega * omega),
            });
        }
        super::require_rate(
            "beam",
            "the highest mode's ω",
            modes[n_modes - 1].omega_rad_s,
        )?;
        Ok(Self { section, modes })
    }

    /// The beam's numbers.
    pub fn section(&self) -> BeamSection {
        self.section
    }

    /// The modes, in ascending frequency.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// μ = M/(ρAL).
    pub fn tip_mass_ratio(&self) -> f64 {
        self.section.tip_mass_kg / (self.section.mass_per_length_kg_per_m * self.section.length_m)
    }

    /// The quasi-static tip deflection (m) under a constant hub acceleration `alpha_rad_s2`
    /// in these N modes: `w(L) = −α Σ Γ_i φ_i(L)/ω_i²` (each mode at rest at `q_i = −Γ_i α/ω_i²`).
    pub fn static_tip_deflection_m(&self, alpha_rad_s2: f64) -> f64 {
        -alpha_rad_s2
            * self
                .modes
                .iter()
                .map(|m| m.static_tip_m_per_rad_s2)
                .sum::<f64>()
    }

    /// The servo-position loop with this beam on the hub, `ż = A z + b u` with state
    /// `[x, ẋ, q₁, q̇₁, …, q_N, q̇_N]` and input the position command u (rad):
    /// `ẍ = (G(u − x) − ẋ)/τ_d`, `q̈_i = −ω_i² q_i − 2ζ_iω_i q̇_i − Γ_i ẍ`.
    pub fn servo_loop_matrices(&self, servo: &super::Servo) -> (DMatrix<f64>, DVector<f64>) {
        let n = 2 * self.modes.len() + 2;
        let t = servo.time_constant_s();
        let g = servo.gain_per_s();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DVector::zeros(n);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -g / t;
        a[(1, 1)] = -1.0 / t;
        b[1] = g / t;
        for (i, m) in self.modes.iter().enumerate() {
            let (q, qd) = (2 + 2 * i, 3 + 2 * i);
            a[(q, qd)] = 1.0;
            a[(qd, q)] = -m.omega_rad_s * m.omega_rad_s;
            a[(qd, qd)] = -2.0 * m.damping_ratio * m.omega_rad_s;
            // −Γ_i ẍ, with ẍ the hub's row.
            a[(qd, 0)] = -m.participation * a[(1, 0)];
            a[(qd, 1)] = -m.participation * a[(1, 1)];
            b[qd] = -m.participation * b[1];
        }
        (a, b)
    }

    /// The plant of arm-tip feedback with this beam on the hub, `ż = A z + b u` with state
    /// `[x, ẋ, q₁, q̇₁, …, q_N, q̇_N]` and input the velocity servo's drive u (rad/s), as the
    /// lumped [`Apparatus::velocity_plant_matrices`](super::Apparatus::velocity_plant_matrices):
    /// `ẍ = (u − ẋ)/τ_d`, `q̈_i = −ω_i² q_i − 2ζ_iω_i q̇_i − Γ_i ẍ`.
    pub fn velocity_plant_matrices(&self, servo: &super::Servo) -> (DMatrix<f64>, DVector<f64>) {
        let n = 2 * self.modes.len() + 2;
        let t = servo.time_constant_s();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DVector::zeros(n);
        a[(0, 1)] = 1.0;
        a[(1, 1)] = -1.0 / t;
        b[1] = 1.0 / t;
        for (i, m) in self.modes.iter().enumerate() {
            let (q, qd) = (2 + 2 * i, 3 + 2 * i);
            a[(q, qd)] = 1.0;
            a[(qd, q)] = -m.omega_rad_s * m.omega_rad_s;
            a[(qd, qd)] = -2.0 * m.damping_ratio * m.omega_rad_s;
            a[(qd, 1)] = -m.participation * a[(1, 1)];
            b[qd] = -m.participation * b[1];
        }
        (a, b)
    }

    /// The quasi-static root curvature `w''(0)` (1/m) under a constant hub acceleration
    /// `alpha_rad_s2` in these N modes: `−α Σ Γ_i φ_i''(0)/ω_i²`. The exact value is the root
    /// bending moment of the inertial load over EI, `−α (ρA L³/3 + M L² + J_t)/EI` (the
    /// distributed load `−ρA s α` with lever arm s, the tip force `−M L α` at L and the tip
    /// couple `−J_t α`); the modal sum converges to it as N grows, more slowly than the tip
    /// deflection (a test shows both).
    pub fn static_root_curvature_per_m(&self, alpha_rad_s2: f64) -> f64 {
        -alpha_rad_s2
            * self
                .modes
                .iter()
                .map(|m| m.participation * m.root_curvature / (m.omega_rad_s * m.omega_rad_s))
                .sum::<f64>()
    }

    /// The tip angle as the paper's rig measured it, as a row over the state: the hub angle plus
    /// the strain gauge at the root, scaled to a tip deflection by a static calibration with a
    /// load at the tip (under a tip force P, `w''(0) = PL/EI` and `w(L) = PL³/(3EI)`, so the
    /// deflection the gauge reports is `w''(0) L²/3`):
    /// `y_sg = x + (L/3) Σ φ_i''(0) q_i`. It equals the true tip angle for a beam bent like the
    /// static tip-load shape; a higher mode, whose tip barely moves under a heavy payload but
    /// whose root curvature is large, shows in `y_sg` many times larger than at the tip.
    pub fn strain_gauge_tip_angle_row(&self) -> DVector<f64> {
        let n = 2 * self.modes.len() + 2;
        let mut r = DVector::zeros(n);
        r[0] = 1.0;
        for (i, m) in self.modes.iter().enumerate() {
            r[2 + 2 * i] = m.root_curvature * self.section.length_m / 3.0;
        }
        r
    }

    /// Mode `i`'s (0-based) contribution to the tip angle, `φ_i(L) q_i / L`, as a row over the
    /// state ([`None`] beyond the modes); with `strain_gauge`, its contribution to
    /// [`Self::strain_gauge_tip_angle_row`] instead, `(L/3) φ_i''(0) q_i`.
    pub fn mode_row(&self, i: usize, strain_gauge: bool) -> Option<DVector<f64>> {
        let m = self.modes.get(i)?;
        let mut r = DVector::zeros(2 * self.modes.len() + 2);
        r[2 + 2 * i] = if strain_gauge {
            m.root_curvature * self.section.length_m / 3.0
        } else {
            m.tip_shape / self.section.length_m
        };
        Some(r)
    }

    /// The tip angle as a row over the state: `y = x + Σ φ_i(L) q_i / L`.
    pub fn tip_angle_row(&self) -> DVector<f64> {
        let n = 2 * self.modes.len() + 2;
        let mut r = DVector::zeros(n);
        r[0] = 1.0;
        for (i, m) in self.modes.iter().enumerate() {
            r[2 + 2 * i] = m.tip_shape / self.section.length_m;
        }
        r
    }
}

/// The beam's plant over one sample period with its input held (ZOH), and the sensors a
/// sampled controller reads from it ([`ModalBeam::tick_map`]), on the state
/// `s = [x, ẋ, q₁, q̇₁, …]`:
///
/// ```text
/// s[k+1] = Φ s[k] + Γ u[k]            (Φ = e^{AT}, Γ = ∫₀ᵀ e^{Aσ} dσ b: exact)
/// y_sg   = gauge_row · s              (hub + root strain gauge, scaled to a tip angle)
/// θ      = tip_row · s                (the true tip angle)
/// θ̈      = accel_row · s + accel_input_gain · u   (the tip accelerometer: relative degree 2,
///                                       the held input u reaches it directly)
/// ```
///
/// `u` is the drive's velocity command (rad/s) or, for the servo-position loop, the position
/// command (rad) with the drive's analog loop in `A` ([`ModalBeam::servo_loop_matrices`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalTickMap {
    /// `Φ = e^{AT}`.
    pub phi: DMatrix<f64>,
    /// `Γ = ∫₀ᵀ e^{Aσ} dσ · b`.
    pub gamma: DVector<f64>,
    /// [`ModalBeam::strain_gauge_tip_angle_row`].
    pub gauge_row: DVector<f64>,
    /// [`ModalBeam::tip_angle_row`].
    pub tip_row: DVector<f64>,
    /// `tip_row A²` (as a column): the tip acceleration's dependence on the state.
    pub accel_row: DVector<f64>,
    /// `tip_row A b`: the tip acceleration's dependence on the held input (`tip_row b = 0`).
    pub accel_input_gain: f64,
}

impl ModalBeam {
    /// The exact one-tick map of the beam on `servo` over `sample_s` (s), the drive's position
    /// loop closed (`servo_position`) or the velocity servo driven directly
    /// ([`ModalTickMap`]). One matrix exponential, `exp([[A, b], [0, 0]] T)`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `sample_s` for a non-positive or non-finite period;
    /// [`Error::NonFinite`] when the exponential overflows (a mode's rate times the period).
    pub fn tick_map(
        &self,
        servo: &super::Servo,
        servo_position: bool,
        sample_s: f64,
    ) -> Result<ModalTickMap, Error> {
        require_positive("sample_s", sample_s)?;
        let (a, b) = if servo_position {
            self.servo_loop_matrices(servo)
        } else {
            self.velocity_plant_matrices(servo)
        };
        let n = a.nrows();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&a * sample_s));
        m.view_mut((0, n), (n, 1)).copy_from(&(&b * sample_s));
        let e = crate::lti::expm(&m).ok_or_else(|| Error::NonFinite {
            what: format!("the beam's exact map over the sample period {sample_s:e} s"),
            reason: "the modes' rates (ω_i, 1/τ_d, G) times the period overflow f64".into(),
        })?;
        // θ = c s with c b = 0 (the tip angle is a position), so θ̇ = c A s and
        // θ̈ = (c A) A s + (c A) b u: the accelerometer's rows.
        let tip_row = self.tip_angle_row();
        let velocity_row = a.tr_mul(&tip_row);
        Ok(ModalTickMap {
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma: e.view((0, n), (n, 1)).column(0).into_owned(),
            gauge_row: self.strain_gauge_tip_angle_row(),
            accel_row: a.tr_mul(&velocity_row),
            accel_input_gain: velocity_row.dot(&b),
            tip_row,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(mu: f64, j: f64) -> BeamSection {
        BeamSection {
            length_m: 1.0,
            flexural_rigidity_n_m2: 1.0,
            mass_per_length_kg_per_m: 1.0,
            tip_mass_kg: mu,
            tip_inertia_kg_m2: j,
        }
    }

    /// Blevins, "Formulas for natural frequency and mode shape" (1979), Table 8-1, clamped-free:
    /// λ_i L = 1.87510407, 4.69409113, 7.85475744, 10.99554073, and (2i − 1)π/2 beyond.
    #[test]
    fn clamped_free_roots_are_blevins() {
        let r = frequency_roots(0.0, 0.0, 8).unwrap();
        for (got, want) in r
            .iter()
            .zip([1.875_104_07, 4.694_091_13, 7.854_757_44, 10.995_540_73])
        {
            assert!((got - want).abs() < 1e-8, "{got} vs {want}");
        }
        for (i, got) in r.iter().enumerate().skip(4) {
            let asymptote = (2 * i + 1) as f64 * std::f64::consts::FRAC_PI_2;
            // The asymptote's error is about 2e^{−λ} (cos λ cosh λ = −1 − …).
            assert!(
                (got - asymptote).abs() < 3.0 * (-asymptote).exp(),
                "root {}: {got}",
                i + 1
            );
        }
    }

    /// Every root found satisfies the unscaled frequency equation of issue 12 (j = 0) to
    /// rounding, for mass ratios from 0 to 100.
    #[test]
    fn roots_solve_the_tip_mass_equation() {
        for mu in [0.0, 0.1, 1.0, 3.46, 10.0, 100.0] {
            let roots = frequency_roots(mu, 0.0, MAX_MODES).unwrap();
            for w in roots.windows(2) {
                assert!(w[1] - w[0] > 1.0, "μ = {mu}: {roots:?}");
            }
            for l in roots {
                let (s, c) = l.sin_cos();
                let f = 1.0 + c * l.cosh() + mu * l * (c * l.sinh() - s * l.cosh());
                let scale = l.cosh() * (1.0 + mu * l);
                assert!(f.abs() < 1e-12 * scale, "μ = {mu}, λ = {l}: {f}");
            }
        }
    }

    /// f₂/f₁ = (λ₂/λ₁)²: 6.27 at μ = 0, about 10.4 at μ = 1, 28.6 at μ = 10 (issue 12's table;
    /// obtained 6.2669, 10.40, 28.65 — the table's last value is rounded down).
    #[test]
    fn frequency_ratio_rises_with_the_tip_mass() {
        for (mu, want, tol) in [(0.0, 6.27, 0.005), (1.0, 10.4, 0.05), (10.0, 28.6, 0.06)] {
            let r = frequency_roots(mu, 0.0, 2).unwrap();
            let ratio = (r[1] / r[0]).powi(2);
            assert!((ratio - want).abs() < tol, "μ = {mu}: {ratio}");
        }
    }

    /// The rotary inertia's limit: j → ∞ (μ = 0) approaches the clamped-sliding beam,
    /// `tan λ + tanh λ = 0`, λ₁ = 2.36502 (Blevins, Table 8-1).
    #[test]
    fn a_large_tip_inertia_tends_to_the_clamped_sliding_beam() {
        let r = frequency_roots(0.0, 1e9, 3).unwrap();
        // The first root is the rigid-body-like mode of the huge inertia; the next is sliding.
        assert!(r[0] < 0.1, "{r:?}");
        assert!((r[1] - 2.365_02).abs() < 1e-3, "{r:?}");
    }

    /// The modes are orthonormal in the mass operator (beam + tip mass + tip inertia): checked
    /// by quadrature of products of pairs.
    #[test]
    fn modes_are_mass_orthonormal() {
        let b = unit(0.7, 0.05);
        let m = ModalBeam::new(b, 4, &[], 0.0).unwrap();
        let shapes: Vec<(Shape, f64)> = m
            .modes()
            .iter()
            .map(|md| {
                let s = Shape::new(md.lambda, 0.7);
                let k = md.tip_shape / s.eval(1.0).0;
                (s, k)
            })
            .collect();
        for (i, (si, ki)) in shapes.iter().enumerate() {
            for (jx, (sj, kj)) in shapes.iter().enumerate() {
                let beam = integrate(|x| si.eval(x).0 * sj.eval(x).0) * ki * kj;
                let tip = 0.7 * m.modes[i].tip_shape * m.modes[jx].tip_shape
                    + 0.05 * m.modes[i].tip_slope * m.modes[jx].tip_slope;
                let want = if i == jx { 1.0 } else { 0.0 };
                assert!(
                    (beam + tip - want).abs() < 1e-9,
                    "({i}, {jx}): {}",
                    beam + tip
                );
            }
        }
    }

    /// The paper's strip (0.743 m, 25.4 × 3.175 mm 6061-T6: EI = 68.9 GPa · 6.775·10⁻¹¹ m⁴,
    /// ρA = 0.2177 kg/m) with a tip mass of `mu` times the beam's and a tip inertia of `j`
    /// times `ρA L³`.
    fn paper_strip(mu: f64, j: f64) -> BeamSection {
        BeamSection {
            length_m: 0.743,
            flexural_rigidity_n_m2: 68.9e9 * 6.775e-11,
            mass_per_length_kg_per_m: 0.2177,
            tip_mass_kg: mu * 0.2177 * 0.743,
            tip_inertia_kg_m2: j * 0.2177 * 0.743f64.powi(3),
        }
    }

    /// The quasi-static tip deflection under a constant hub acceleration α converges, as N
    /// grows, to the cantilever's under the inertial load. Derivation: in the hub's frame the
    /// beam carries the distributed load `q(s) = −ρA α s` (triangular, `q₀ = ρA L α` at the tip),
    /// the tip force `−M L α` and the tip moment `−J_t α`. A unit tip-directed load at s
    /// deflects the tip by `s²(3L − s)/(6EI)` (Maxwell), so the triangle gives
    /// `q₀/(6EI L) ∫₀^L s³(3L − s) ds = q₀ L⁴/(6EI)·(3/4 − 1/5) = 11 q₀ L⁴/(120 EI)`; the tip
    /// force `P L³/(3EI)`, the tip moment `M_t L²/(2EI)`. Altogether
    /// `w(L) = −α [11 ρA L⁵/(120 EI) + M L⁴/(3 EI) + J_t L²/(2 EI)]`.
    #[test]
    fn static_tip_deflection_converges_to_the_cantilever_formula() {
        for (mu, j) in [(0.0, 0.0), (3.46, 0.0), (1.0, 0.1)] {
            let b = paper_strip(mu, j);
            let (l, ei, ra) = (
                b.length_m,
                b.flexural_rigidity_n_m2,
                b.mass_per_length_kg_per_m,
            );
            let exact = -(11.0 * ra * l.powi(5) / (120.0 * ei)
                + b.tip_mass_kg * l.powi(4) / (3.0 * ei)
                + b.tip_inertia_kg_m2 * l * l / (2.0 * ei));
            let mut last = f64::INFINITY;
            for n in 1..=MAX_MODES {
                let m = ModalBeam::new(b, n, &[], 0.01).unwrap();
                let err = (m.static_tip_deflection_m(1.0) / exact - 1.0).abs();
                assert!(err <= last * 1.0001, "μ = {mu}, j = {j}, N = {n}: {err:e}");
                last = err;
                if n == 1 {
                    assert!(err < 0.05, "N = 1: {err:e}");
                }
            }
            // Obtained at N = 1, 8: 3.9e-3, 8.0e-8 (bare); 3.9e-5, 5.8e-11 (μ = 3.46, the
            // paper's payload); 2.6e-3, 1.4e-9 (μ = 1, j = 0.1).
            assert!(last < 1e-6, "μ = {mu}, j = {j}, N = 8: {last:e}");
        }
    }

    /// The quasi-static root curvature under a constant hub acceleration converges, as N grows,
    /// to the root bending moment of the inertial load over EI,
    /// `w''(0) = −α (ρA L³/3 + M L² + J_t)/EI` (the same loads as above, each times its lever
    /// arm about the root: `∫₀^L ρA α s · s ds`, `M L α · L`, and the couple `J_t α`). A
    /// curvature converges more slowly than a deflection (each mode's share falls as 1/λ_i²,
    /// not 1/λ_i⁴), so the bound at N = 8 is looser; the error falls with every added mode.
    /// With the static tip-load calibration of [`ModalBeam::strain_gauge_tip_angle_row`], the
    /// gauge's deflection `w''(0) L²/3` reads the paper's payload case within 2 % of the true
    /// tip deflection (the static shape is close to the tip-load shape when μ is large).
    #[test]
    fn static_root_curvature_converges_to_the_root_moment() {
        for (mu, j) in [(0.0, 0.0), (3.46, 0.0), (1.0, 0.1)] {
            let b = paper_strip(mu, j);
            let (l, ei, ra) = (
                b.length_m,
                b.flexural_rigidity_n_m2,
                b.mass_per_length_kg_per_m,
            );
            let exact = -(ra * l.powi(3) / 3.0 + b.tip_mass_kg * l * l + b.tip_inertia_kg_m2) / ei;
            let mut last = f64::INFINITY;
            let mut errs = Vec::new();
            for n in 1..=MAX_MODES {
                let m = ModalBeam::new(b, n, &[], 0.01).unwrap();
                let err = (m.static_root_curvature_per_m(1.0) / exact - 1.0).abs();
                assert!(err <= last * 1.0001, "μ = {mu}, j = {j}, N = {n}: {err:e}");
                last = err;
                errs.push(err);
            }
            eprintln!("μ = {mu}, j = {j}: {errs:?}");
            // Obtained at N = 1, 8: 2.9e-2, 8.0e-5 (bare); 4.8e-3, 7.7e-6 (μ = 3.46).
            assert!(last < 1e-3, "μ = {mu}, j = {j}, N = 8: {last:e}");
            if mu > 3.0 {
                let m = ModalBeam::new(b, MAX_MODES, &[], 0.01).unwrap();
                let gauge = m.static_root_curvature_per_m(1.0) * l * l / 3.0;
                let tip = m.static_tip_deflection_m(1.0);
                // Obtained: the gauge reads 1.56 % more than the true tip deflection.
                assert!((gauge / tip - 1.0).abs() < 0.02, "{gauge} vs {tip}");
            }
        }
    }
}
