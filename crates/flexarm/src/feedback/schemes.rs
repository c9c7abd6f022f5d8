//! The compensator schemes: [`FeedbackScheme`], its transfer functions C(s), H(s) and its
//! factors of the open loop.

use crate::freq::LoopFactor;
use crate::lti::{Poly, Tf};
use crate::Error;

/// The compensator arrangement (`[feedback] scheme = …`).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FeedbackScheme {
    /// Unity feedback of the tip position: `u = G (y_c − y)`.
    None,
    /// Eq. 18: `(1 + a s)²` in the feedback path: `u = G (y_c − y − 2a ẏ − a² ÿ)`.
    DoubleLead {
        /// a (s).
        lead_s: f64,
    },
    /// Eqs. 19–20: `ERP = y_c − (y + a₂ ÿ)`, `u = G (1 + a₁ s) ERP`.
    PdForward {
        /// a₁ (s), the P-D term on the position error.
        pd_s: f64,
        /// a₂ (s²), the P-D² term in the feedback path.
        pd2_s2: f64,
    },
    /// Any forward compensator C(s) (on the error, before the gain G) and feedback H(s)
    /// (on the tip position): `u = G C(s) (y_c − H(s) y)`.
    Custom {
        /// C(s).
        forward: Tf,
        /// H(s).
        feedback: Tf,
    },
}

impl FeedbackScheme {
    /// The paper's double lead, `a = 0.2 s` (Eq. 18, Fig. 11).
    pub const PAPER_DOUBLE_LEAD: FeedbackScheme = FeedbackScheme::DoubleLead {
        lead_s: crate::paper::LEAD_S,
    };
    /// The paper's P-D forward + P-D² feedback, `a₁ = 0.2 s`, `a₂ = 0.04 s²` (Eqs. 19–20, Fig. 13).
    pub const PAPER_PD_FORWARD: FeedbackScheme = FeedbackScheme::PdForward {
        pd_s: crate::paper::PD_S,
        pd2_s2: crate::paper::PD2_S2,
    };

    /// The scenario-file name: `none`, `double_lead`, `pd_forward`, `custom`.
    pub fn name(&self) -> &'static str {
        match self {
            FeedbackScheme::None => "none",
            FeedbackScheme::DoubleLead { .. } => "double_lead",
            FeedbackScheme::PdForward { .. } => "pd_forward",
            FeedbackScheme::Custom { .. } => "custom",
        }
    }

    /// Checks the coefficients: signs, and the scale check of [`check_scale`] on every
    /// compensator polynomial, before any numerics runs on them.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a negative or non-finite `lead_s`, `pd_s`, `pd2_s2`, or
    /// one above its range ([`COMPENSATOR_TIME_CONSTANT_S`], [`TIME_CONSTANT_SQUARED_S2`]); a
    /// custom compensator with a coefficient outside [`COEFFICIENT`] (named by its list,
    /// `forward_den`), a leading coefficient more than [`MAX_LEADING_RATIO`] below the largest,
    /// a polynomial of degree above [`MAX_COMPENSATOR_DEGREE`], or a zero numerator; a
    /// compensator outside the numerically meaningful scale
    /// ([`check_scale`]), naming the key at fault.
    ///
    /// [`COMPENSATOR_TIME_CONSTANT_S`]: crate::limits::COMPENSATOR_TIME_CONSTANT_S
    /// [`TIME_CONSTANT_SQUARED_S2`]: crate::limits::TIME_CONSTANT_SQUARED_S2
    /// [`COEFFICIENT`]: crate::limits::COEFFICIENT
    /// [`MAX_LEADING_RATIO`]: crate::limits::MAX_LEADING_RATIO
    /// [`MAX_COMPENSATOR_DEGREE`]: crate::limits::MAX_COMPENSATOR_DEGREE
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::{require_in, require_non_negative};
        use crate::limits::{COMPENSATOR_TIME_CONSTANT_S, TIME_CONSTANT_SQUARED_S2};
        let ranged = |name: &str, v: f64, range| -> Result<f64, Error> {
            require_in(name, require_non_negative(name, v)?, range)
        };
        match self {
            FeedbackScheme::None => {}
            FeedbackScheme::DoubleLead { lead_s } => {
                ranged("lead_s", *lead_s, COMPENSATOR_TIME_CONSTANT_S)?;
            }
            FeedbackScheme::PdForward { pd_s, pd2_s2 } => {
                ranged("pd_s", *pd_s, COMPENSATOR_TIME_CONSTANT_S)?;
                ranged("pd2_s2", *pd2_s2, TIME_CONSTANT_SQUARED_S2)?;
            }
            FeedbackScheme::Custom { forward, feedback } => {
                coefficients("forward_num", forward.num().coeffs())?;
                coefficients("forward_den", forward.den().coeffs())?;
                coefficients("feedback_num", feedback.num().coeffs())?;
                coefficients("feedback_den", feedback.den().coeffs())?;
                if forward.num().is_zero() {
                    return Err(Error::invalid(
                        "forward_num",
                        "the forward compensator is zero: the loop would be open",
                    ));
                }
                if feedback.num().is_zero() {
                    return Err(Error::invalid(
                        "feedback_num",
                        "the feedback compensator is zero: there would be no feedback",
                    ));
                }
            }
        }
        let (forward_keys, feedback_keys) = match self {
            FeedbackScheme::None => return Ok(()),
            FeedbackScheme::DoubleLead { .. } => (["lead_s"; 2], ["lead_s"; 2]),
            FeedbackScheme::PdForward { .. } => (["pd_s"; 2], ["pd2_s2"; 2]),
            FeedbackScheme::Custom { .. } => (
                ["forward_num", "forward_den"],
                ["feedback_num", "feedback_den"],
            ),
        };
        check_scale(&self.forward_tf(), forward_keys)?;
        check_scale(&self.feedback_tf(), feedback_keys)
    }

    /// The forward compensator C(s) (acting on the error before G).
    pub fn forward_tf(&self) -> Tf {
        match self {
            FeedbackScheme::PdForward { pd_s, .. } => Tf::polynomial(Poly::new(vec![1.0, *pd_s])),
            FeedbackScheme::Custom { forward, .. } => forward.clone(),
            _ => Tf::gain(1.0),
        }
    }

    /// The feedback compensator H(s) (acting on the tip position y).
    pub fn feedback_tf(&self) -> Tf {
        match self {
            FeedbackScheme::DoubleLead { lead_s } => {
                Tf::polynomial(Poly::new(vec![1.0, *lead_s]).pow(2))
            }
            FeedbackScheme::PdForward { pd2_s2, .. } => {
                Tf::polynomial(Poly::new(vec![1.0, 0.0, *pd2_s2]))
            }
            FeedbackScheme::Custom { feedback, .. } => feedback.clone(),
            FeedbackScheme::None => Tf::gain(1.0),
        }
    }

    /// The compensator's factors of the open loop, labelled for plots (empty for `none`).
    pub fn loop_factors(&self) -> Vec<LoopFactor> {
        match self {
            FeedbackScheme::None => Vec::new(),
            FeedbackScheme::DoubleLead { lead_s } => vec![LoopFactor {
                label: format!("double lead (1 + {lead_s} s)²"),
                tf: self.feedback_tf(),
            }],
            FeedbackScheme::PdForward { pd_s, pd2_s2 } => vec![
                LoopFactor {
                    label: format!("P-D 1 + {pd_s} s (forward)"),
                    tf: self.forward_tf(),
                },
                LoopFactor {
                    label: format!("P-D² 1 + {pd2_s2} s² (feedback)"),
                    tf: self.feedback_tf(),
                },
            ],
            FeedbackScheme::Custom { forward, feedback } => vec![
                LoopFactor {
                    label: format!("C(s) = {forward} (forward)"),
                    tf: forward.clone(),
                },
                LoopFactor {
                    label: format!("H(s) = {feedback} (feedback)"),
                    tf: feedback.clone(),
                },
            ],
        }
    }
}

/// The raw bounds of one coefficient list of a custom compensator (ascending powers of s; a
/// polynomial's trailing zeros are already dropped, so the last is the leading coefficient):
/// each non-zero `|c|` in [`crate::limits::COEFFICIENT`], and the largest at most
/// [`crate::limits::MAX_LEADING_RATIO`] times the leading one. Scale-aware checks of the loop
/// they make belong to the numerics; these refuse what no compensator has.
fn coefficients(name: &str, c: &[f64]) -> Result<(), Error> {
    use crate::error::Number;
    use crate::limits::{COEFFICIENT, MAX_COMPENSATOR_DEGREE, MAX_LEADING_RATIO};
    if c.len() > MAX_COMPENSATOR_DEGREE + 1 {
        return Err(Error::invalid(
            name,
            format!(
                "must have degree at most {MAX_COMPENSATOR_DEGREE} ({} coefficients, ascending \
                 powers of s), but it has degree {} ({} coefficients after trailing zeros): give \
                 a compensator of lower order",
                MAX_COMPENSATOR_DEGREE + 1,
                c.len() - 1,
                c.len()
            ),
        ));
    }
    for (i, &x) in c.iter().enumerate() {
        if x != 0.0 && !COEFFICIENT.contains(x.abs()) {
            return Err(Error::invalid(
                name,
                format!(
                    "coefficient {i} (of s^{i}) must be 0 or of magnitude {} to {} (got {})",
                    Number(COEFFICIENT.min),
                    Number(COEFFICIENT.max),
                    Number(x)
                ),
            ));
        }
    }
    if let Some(&lead) = c.last() {
        let largest = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // A few ulps of slack, so that a bound met exactly ((1 + 10⁻⁶ s)⁴) is not refused by
        // the rounding of its product.
        if largest > MAX_LEADING_RATIO * lead.abs() * (1.0 + 4.0 * f64::EPSILON) {
            return Err(Error::invalid(
                name,
                format!(
                    "the leading coefficient (of s^{}) = {} is more than {} times smaller than \
                     the largest, {}: the polynomial's roots would lie beyond any frequency",
                    c.len() - 1,
                    Number(lead),
                    Number(MAX_LEADING_RATIO),
                    Number(largest)
                ),
            ));
        }
    }
    Ok(())
}

/// The band of characteristic frequencies a compensator polynomial may have (rad/s):
/// 10⁻⁸ … 10⁸. The apparatus' own frequencies are 1–1000 rad/s (ω_a ≈ 7.4 rad/s,
/// 1/τ_d = 200 rad/s); eight decades either side leaves every practical corner (the P-D²
/// term's `1 + 10⁶ s²` has its zeros at 10⁻³ rad/s) and keeps the loop's products of degree
/// up to ~12 within f64 with room to spare.
pub const CHARACTERISTIC_FREQUENCY_BAND_RAD_S: (f64, f64) = (1e-8, 1e8);

/// The largest ratio of a compensator polynomial's largest to its smallest non-zero
/// coefficient magnitude after normalising by powers of its characteristic frequency
/// (10¹²): beyond it the polynomial's roots spread over so many decades that the companion
/// matrix of the loop loses them to rounding.
pub const MAX_COEFFICIENT_SPREAD: f64 = 1e12;

/// The band of compensator gains `|C|` at its characteristic frequency: 10⁻¹² … 10¹².
pub const GAIN_BAND: (f64, f64) = (1e-12, 1e12);

/// `Σ |c_k| ω^k`: the size of `p` near `|s| = ω`, never zero for a non-zero `p` (unlike
/// `|p(jω)|`, which vanishes on an axis zero).
fn abs_size(p: &Poly, omega: f64) -> f64 {
    p.coeffs()
        .iter()
        .enumerate()
        .map(|(k, c)| c.abs() * omega.powi(k as i32))
        .sum()
}

/// The characteristic frequency of `p`, `ω_p = (|c_lo|/|c_hi|)^{1/(hi − lo)}` over its lowest
/// and highest non-zero coefficients: by Vieta's formulas the geometric mean of the moduli of
/// its non-zero roots. `None` for a monomial (no non-zero root).
fn characteristic_frequency(p: &Poly) -> Option<f64> {
    let lo = p.zero_roots();
    let hi = p.degree();
    if p.is_zero() || hi <= lo {
        return None;
    }
    // In log₂ so that nothing over- or underflows on the way.
    let l = (p.coeff(lo).abs().log2() - p.coeff(hi).abs().log2()) / (hi - lo) as f64;
    Some(l.exp2())
}

/// The scale check every compensator `C = N/D` passes before the numerics, so that no root
/// finder, grid or contour is asked to resolve what f64 cannot. `keys` names the scenario
/// keys of `N` and `D` (the same key twice for a coefficient such as `lead_s`).
///
/// 1. Every coefficient is finite (the double lead's `(1 + a s)²` squares `a`).
/// 2. For each of `N` and `D` with a non-zero root, its characteristic frequency `ω_p` (the
///    geometric mean of its non-zero roots' moduli) lies in
///    [`CHARACTERISTIC_FREQUENCY_BAND_RAD_S`]. Far above it the **leading coefficient is
///    negligible** relative to the others (`forward_den = [1e-300, 1]` puts a pole at
///    10³⁰⁰ rad/s): that is an error, not a silent drop to a lower degree — the user wrote a
///    degree the numbers do not support, and only they know which they meant. Far below it
///    the lowest coefficient is negligible: a root at the origin is written as an exact 0.
/// 3. The coefficients normalised by powers of `ω_p`, `|c_k| ω_p^k`, span at most
///    [`MAX_COEFFICIENT_SPREAD`].
/// 4. The gain `Σ|n_k| ω^k / Σ|d_k| ω^k` at `ω` the geometric mean of the characteristic
///    frequencies (1 rad/s when neither has one) lies in [`GAIN_BAND`]
///    (`forward_num = [1e300, 1e300]` is a gain of 10³⁰⁰).
///
/// # Errors
/// [`Error::InvalidParameter`] naming the key of the polynomial at fault.
pub fn check_scale(tf: &Tf, keys: [&str; 2]) -> Result<(), Error> {
    let (band_lo, band_hi) = CHARACTERISTIC_FREQUENCY_BAND_RAD_S;
    let mut freqs = Vec::new();
    for (p, key) in [tf.num(), tf.den()].into_iter().zip(keys) {
        if !p.is_finite() {
            return Err(Error::invalid(
                key,
                "the compensator's coefficients overflow f64 (a coefficient, or its square in \
                 the double lead, is beyond 1.8e308)",
            ));
        }
        let Some(w) = characteristic_frequency(p) else {
            continue;
        };
        if w > band_hi {
            return Err(Error::invalid(
                key,
                format!(
                    "the leading coefficient {:e} is negligible against the others: the \
                     polynomial's roots lie near {w:.1e} rad/s, beyond the {band_hi:e} rad/s the \
                     analysis resolves; drop the highest power if it is not meant, or rescale it",
                    p.leading()
                ),
            ));
        }
        if w < band_lo {
            return Err(Error::invalid(
                key,
                format!(
                    "the lowest non-zero coefficient {:e} is negligible against the others: the \
                     polynomial's roots lie near {w:.1e} rad/s, below the {band_lo:e} rad/s the \
                     analysis resolves; write a root at the origin as an exact 0",
                    p.coeff(p.zero_roots())
                ),
            ));
        }
        let (mut big, mut small) = (0.0f64, f64::INFINITY);
        for (k, c) in p.coeffs().iter().enumerate() {
            if *c != 0.0 {
                let a = c.abs() * w.powi(k as i32);
                big = big.max(a);
                small = small.min(a);
            }
        }
        if big > MAX_COEFFICIENT_SPREAD * small {
            return Err(Error::invalid(
                key,
                format!(
                    "the coefficients, normalised by powers of the characteristic frequency \
                     {w:.1e} rad/s, span {:.1} decades, more than the {} decades the analysis resolves: the \
                     polynomial's roots are spread too far apart",
                    (big / small).log10(),
                    MAX_COEFFICIENT_SPREAD.log10()
                ),
            ));
        }
        freqs.push(w);
    }
    let omega = if freqs.is_empty() {
        1.0
    } else {
        (freqs.iter().map(|w| w.ln()).sum::<f64>() / freqs.len() as f64).exp()
    };
    let (n_size, d_size) = (abs_size(tf.num(), omega), abs_size(tf.den(), omega));
    let gain = n_size / d_size;
    let (g_lo, g_hi) = GAIN_BAND;
    if !(gain >= g_lo && gain <= g_hi) {
        // Name the polynomial further from unit size: `[1e300]` over `[1]`, or `[1]` over
        // `[0, 1e-300]`.
        let key = if n_size.ln().abs() >= d_size.ln().abs() {
            keys[0]
        } else {
            keys[1]
        };
        return Err(Error::invalid(
            key,
            format!(
                "the compensator's gain near {omega:.1e} rad/s is {gain:.1e}, outside the \
                 {g_lo:e} … {g_hi:e} the analysis resolves (the loop gain is `servo.gain_per_s`; \
                 a compensator scales it by a physically sensible factor)"
            ),
        ));
    }
    Ok(())
}
