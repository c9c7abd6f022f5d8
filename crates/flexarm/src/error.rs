//! The one error type of the `flexarm` library. A leaf of the layers: it formats its own values
//! and uses no other module but the located diagnostic it carries ([`crate::diagnostic`]) and
//! the ranges of [`crate::limits`].

/// Everything that can go wrong in the library. Each variant names the parameter or object at
/// fault so the message can be shown to a user as it is.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter has an invalid value.
    #[error("invalid `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name, with its unit suffix (e.g. `mass_kg`).
        name: String,
        /// Why the value is invalid.
        reason: String,
    },
    /// A transfer function must be proper (deg num ≤ deg den) to be realised or simulated.
    #[error("{what} is improper (numerator degree {num_degree} > denominator degree {den_degree}); it can be analysed but not realised as a state-space system")]
    Improper {
        /// Which transfer function.
        what: String,
        /// Numerator degree.
        num_degree: usize,
        /// Denominator degree.
        den_degree: usize,
    },
    /// A polynomial or transfer function is degenerate (zero denominator, zero polynomial).
    #[error("degenerate {what}: {reason}")]
    Degenerate {
        /// Which object.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Matrix or signal dimensions do not agree.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// Where.
        what: String,
        /// Expected size.
        expected: usize,
        /// Size given.
        got: usize,
    },
    /// A scenario built in code is inconsistent
    /// ([`ScenarioBuilder::build`](crate::scenario::ScenarioBuilder::build)): the scenario
    /// parser's check and message for the same key, without a line and column.
    #[error("{message}{}", .help.as_ref().map(|h| format!(" ({h})")).unwrap_or_default())]
    InvalidScenario {
        /// The dotted key path at fault (`simulation.step_s`), as in a scenario file.
        key: String,
        /// What is wrong, as one sentence (the parser's message).
        message: String,
        /// A hint, if there is one.
        help: Option<String>,
    },
    /// A parameter of the real-time crate was rejected.
    #[error(transparent)]
    Rt(#[from] flexarm_rt::Error),
    /// A scenario text is invalid: file, line, column, key path, message and a rendered
    /// diagnostic (see [`crate::diagnostic::ScenarioError::rendered`]).
    #[error(transparent)]
    Scenario(crate::diagnostic::ScenarioError),
    /// A feedforward correction would put impulses (Dirac deltas) into the command sent to the
    /// servo, which no servo can follow; the message names the profiles that work.
    #[error("the {correction} correction of a `{profile}` command would need impulses: {reason}; use {alternatives}")]
    CorrectionNeedsImpulses {
        /// The correction (`simple`, `full`).
        correction: String,
        /// The profile's scenario name (`quadratic_spline`, …).
        profile: String,
        /// Which derivative is impulsive and why.
        reason: String,
        /// The profiles that work.
        alternatives: String,
    },
    /// A computation on valid but extreme values overflowed: its result (a matrix exponential,
    /// a simulated response) would not be finite. The message names the values involved.
    #[error("{what} is not finite: {reason}")]
    NonFinite {
        /// What was computed.
        what: String,
        /// Which values made it overflow, and what to change.
        reason: String,
    },
    /// A log that does not identify the plant (`identify`): each reason names the parameter or
    /// channel and what to record instead. `identify::Options::allow_poor_fit` returns the fit
    /// with the parameters marked unidentified instead.
    #[error("the log does not identify the plant: {}", .reasons.join("; "))]
    NotIdentified {
        /// What is wrong, one entry per finding.
        reasons: Vec<String>,
    },
    /// A measured log (CSV) is invalid at one cell. Row and column are 1-based as a
    /// spreadsheet shows them: the header is row 1, the first sample row 2.
    #[error("log row {row}, column {column}{}: {reason}", .column_name.as_ref().map(|n| format!(" (`{n}`)")).unwrap_or_default())]
    Log {
        /// The row (1-based; the header is row 1).
        row: usize,
        /// The column (1-based).
        column: usize,
        /// The column's header, when the header names it.
        column_name: Option<String>,
        /// What is wrong there.
        reason: String,
    },
    /// A feature is not available (yet) in this build.
    #[error("{what} is not supported: {reason}")]
    Unsupported {
        /// What was asked for.
        what: String,
        /// Why it is not available.
        reason: String,
    },
    /// An arm-tip feedback loop is unstable at its gain: simulating it would diverge.
    #[error("the arm-tip feedback loop (scheme `{scheme}`) is unstable at G = {gain_per_s} 1/s: closed-loop poles {poles} rad/s lie in the right half-plane; {stable_gains}{critical}", poles = format_poles(.unstable_poles), critical = match .critical_gain_per_s { Some(k) => format!(" (critical gain G_L = {k:.4} 1/s)"), None => String::new() })]
    UnstableLoop {
        /// The scheme's scenario name.
        scheme: String,
        /// The loop gain G (1/s).
        gain_per_s: f64,
        /// The closed-loop poles in the right half-plane, `[re, im]` (1/s, rad/s).
        unstable_poles: Vec<[f64; 2]>,
        /// The critical gain at the limit of stability (1/s), if there is one.
        critical_gain_per_s: Option<f64>,
        /// The stable gain range in words.
        stable_gains: String,
    },
    /// An arm-tip feedback loop is marginal at its gain: closed-loop poles on the imaginary
    /// axis (within the tolerance of `freq::stability::verdict`), none beyond it. Not stable, so
    /// it is not simulated, as `analyze` says.
    #[error("the arm-tip feedback loop (scheme `{scheme}`) is not stable at G = {gain_per_s} 1/s: closed-loop poles {poles} rad/s lie on the imaginary axis (|Re p| ≤ 1e-9·|p| + 1e-12·max|p|), so it is marginal — it would oscillate or drift, never settle; {stable_gains}{critical}", poles = format_poles(.axis_poles), critical = match .critical_gain_per_s { Some(k) => format!(" (critical gain G_L = {k:.4} 1/s)"), None => String::new() })]
    MarginalLoop {
        /// The scheme's scenario name.
        scheme: String,
        /// The loop gain G (1/s).
        gain_per_s: f64,
        /// The closed-loop poles on the imaginary axis, `[re, im]` (1/s, rad/s).
        axis_poles: Vec<[f64; 2]>,
        /// The critical gain at the limit of stability (1/s), if there is one.
        critical_gain_per_s: Option<f64>,
        /// The stable gain range in words.
        stable_gains: String,
    },
    /// The computation was cancelled before it finished ([`crate::cancel`]): its caller gave
    /// up or its deadline passed. Nothing it computed is returned.
    #[error("{0}")]
    Cancelled(#[from] crate::cancel::Cancelled),
}

impl From<crate::diagnostic::ScenarioError> for Error {
    fn from(e: crate::diagnostic::ScenarioError) -> Self {
        Error::Scenario(e)
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            reason: reason.into(),
        }
    }
}

/// A number as messages show it: the shorter of the plain form (`{}`) and the exponent form
/// (`{:e}`), the plain one unless the other saves more than two characters. Both round-trip,
/// so the user reads back exactly the value at fault — `1e308`, not the 309 digits `{}` prints.
/// Every message of the library that shows a user's number goes through this.
///
/// ```
/// use flexarm::error::Number;
/// assert_eq!(Number(1e308).to_string(), "1e308");
/// assert_eq!(Number(-0.6).to_string(), "-0.6");
/// assert_eq!(Number(1000.0).to_string(), "1000");
/// assert_eq!(Number(2.5e-7).to_string(), "2.5e-7");
/// assert_eq!(Number(f64::INFINITY).to_string(), "inf");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number(pub f64);

impl std::fmt::Display for Number {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let plain = format!("{}", self.0);
        let exp = format!("{:e}", self.0);
        f.write_str(if exp.len() + 2 < plain.len() {
            &exp
        } else {
            &plain
        })
    }
}

/// Checks that `value` lies in `range` (inclusive; NaN never does).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name`: "must be at most …" or "must be at least …".
pub fn require_in(name: &str, value: f64, range: crate::limits::Range) -> Result<f64, Error> {
    if range.contains(value) {
        Ok(value)
    } else {
        Err(Error::invalid(name, range_reason(value, range)))
    }
}

/// Why `value` is outside `range`, as every range message words it.
pub(crate) fn range_reason(value: f64, range: crate::limits::Range) -> String {
    if !value.is_finite() {
        format!("must be a finite number (got {})", Number(value))
    } else if value > range.max {
        format!(
            "must be at most {} (got {})",
            Number(range.max),
            Number(value)
        )
    } else {
        format!(
            "must be at least {} (got {})",
            Number(range.min),
            Number(value)
        )
    }
}

/// Checks that `value` is finite and strictly positive.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name`.
pub fn require_positive(name: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        Err(Error::invalid(
            name,
            format!("must be a finite number (got {})", Number(value)),
        ))
    } else if value <= 0.0 {
        Err(Error::invalid(
            name,
            format!("must be positive (got {})", Number(value)),
        ))
    } else {
        Ok(value)
    }
}

/// Checks that `value` is finite and not negative.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name`.
pub fn require_non_negative(name: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        Err(Error::invalid(
            name,
            format!("must be a finite number (got {})", Number(value)),
        ))
    } else if value < 0.0 {
        Err(Error::invalid(
            name,
            format!("must not be negative (got {})", Number(value)),
        ))
    } else {
        Ok(value)
    }
}

/// Checks that `value` is finite.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name`.
pub fn require_finite(name: &str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            format!("must be a finite number (got {})", Number(value)),
        ))
    }
}

/// Formats poles as `re ± im j` (rad/s), conjugate pairs once.
pub fn format_poles(poles: &[[f64; 2]]) -> String {
    let mut parts: Vec<String> = Vec::new();
    for p in poles {
        if p[1] < 0.0
            && poles.iter().any(|q| {
                (q[0] - p[0]).abs() < 1e-9 * p[0].abs().max(1.0)
                    && (q[1] + p[1]).abs() < 1e-9 * p[1].abs()
            })
        {
            continue;
        }
        if p[1] == 0.0 {
            parts.push(format!("{:.4}", p[0]));
        } else {
            parts.push(format!("{:.4} ± {:.4}j", p[0], p[1].abs()));
        }
    }
    parts.join(", ")
}
