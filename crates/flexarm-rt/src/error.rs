//! The one error type of `flexarm-rt`.

use crate::real::Real;
use core::fmt;

/// Why a controller component could not be built. Returned only by constructors; the per-tick
/// path never fails.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// The parameter's name (with its unit suffix).
        name: &'static str,
    },
    /// A parameter that must be strictly positive is not.
    NotPositive {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: Real,
    },
    /// A parameter that must be non-negative is negative.
    Negative {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: Real,
    },
    /// A quadratic spline whose acceleration cannot cover the distance in the duration:
    /// it needs `acceleration ≥ 4·|distance| / duration²`.
    SplineTooSlow {
        /// The acceleration given (rad/s²).
        acceleration_rad_s2: Real,
        /// The least acceleration that covers the distance in the duration (rad/s²).
        minimum_rad_s2: Real,
    },
    /// Any other parameter outside its valid range.
    OutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// What the valid range is.
        expected: &'static str,
    },
    /// An entry of a coefficient array or matrix is NaN or infinite.
    NonFiniteEntry {
        /// The array's name (`"a"`, `"b"`, `"num"`, …).
        name: &'static str,
        /// Row of the entry (0 for a vector).
        row: usize,
        /// Column of the entry (the index, for a vector).
        col: usize,
    },
    /// A transfer function whose numerator degree exceeds its denominator degree (not causal
    /// once discretised), or whose denominator is zero.
    Improper {
        /// The parameter's name.
        name: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { name } => write!(f, "`{name}` must be a finite number"),
            Error::NotPositive { name, value } => {
                write!(f, "`{name}` must be positive (got {value})")
            }
            Error::Negative { name, value } => {
                write!(f, "`{name}` must not be negative (got {value})")
            }
            Error::SplineTooSlow {
                acceleration_rad_s2,
                minimum_rad_s2,
            } => write!(
                f,
                "the spline's acceleration {acceleration_rad_s2} rad/s^2 cannot cover the distance in the duration; it needs at least {minimum_rad_s2} rad/s^2"
            ),
            Error::OutOfRange { name, expected } => write!(f, "`{name}` must be {expected}"),
            Error::NonFiniteEntry { name, row, col } => {
                write!(f, "`{name}[{row}][{col}]` must be a finite number")
            }
            Error::Improper { name } => write!(
                f,
                "`{name}` must be a proper transfer function (numerator degree at most the denominator degree, denominator not zero)"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite.
pub fn finite(name: &'static str, value: Real) -> Result<Real, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite { name })
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(name: &'static str, value: Real) -> Result<Real, Error> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotPositive { name, value })
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(name: &'static str, value: Real) -> Result<Real, Error> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::Negative { name, value })
    }
}

/// Checks that every entry of a vector is finite; the error names the first bad index.
pub fn finite_all(name: &'static str, values: &[Real]) -> Result<(), Error> {
    for (col, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFiniteEntry { name, row: 0, col });
        }
    }
    Ok(())
}

/// Checks that every entry of a row-major matrix is finite; the error names the first bad entry.
pub fn finite_matrix<const R: usize, const C: usize>(
    name: &'static str,
    m: &[[Real; C]; R],
) -> Result<(), Error> {
    for (row, r) in m.iter().enumerate() {
        for (col, v) in r.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NonFiniteEntry { name, row, col });
            }
        }
    }
    Ok(())
}
