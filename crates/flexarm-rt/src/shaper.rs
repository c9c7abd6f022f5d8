//! Input shaping as a tick-by-tick command stage: [`Shaper`], a validated impulse sequence of
//! fixed capacity, applied by [`CommandGenerator::try_new_shaped`](crate::CommandGenerator::try_new_shaped).
//!
//! A shaper with impulses `A_i` at `t_i` turns the profile `y_c(t)` into
//! `y_s(t) = Σ A_i y_c(t − t_i)`: a sum of shifted profiles, so its derivatives are the same sums of
//! the profile's analytic derivatives, and its breakpoints are the profile's shifted by every
//! `t_i`. The corrections are linear and time-invariant, so the corrected shaped command is the
//! same sum of shifted corrected commands, `y_cor,s(t) = Σ A_i y_cor(t − t_i)`: the generator
//! evaluates each term exactly (the full correction's lag keeps one state per impulse, with its
//! jumps at the shifted breakpoints, split inside a tick). Nothing is delayed through a buffer,
//! so an impulse time need not be a multiple of the sample period.
//!
//! The sequences themselves (ZV, ZVD, EI, …) are designed by the `flexarm` library
//! (`flexarm::shaper`) and handed over as times and amplitudes; this module checks them with
//! the same rules.

use crate::error::Error;
use crate::real::Real;

/// The most impulses a [`Shaper`] holds (as the `flexarm` library's `shaper::MAX_IMPULSES`).
pub const MAX_IMPULSES: usize = 8;

/// How far the amplitudes may sum from 1 (as the library's `shaper::AMPLITUDE_SUM_TOLERANCE`).
pub const AMPLITUDE_SUM_TOLERANCE: Real = 1e-9;

/// An impulse sequence: amplitudes `A_i` at times `t_i`, `t_0 = 0 < t_1 < …`, `Σ A_i = 1`.
///
/// ```
/// use flexarm_rt::shaper::Shaper;
/// // The ZV shaper of an undamped 1 Hz mode: half at 0, half half a period later.
/// let zv = Shaper::try_new(&[0.0, 0.5], &[0.5, 0.5], false).unwrap();
/// assert_eq!(zv.len(), 2);
/// assert_eq!(zv.duration_s(), 0.5);
/// assert!(Shaper::try_new(&[0.0, 0.5], &[0.6, 0.5], false).is_err()); // sums to 1.1
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaper {
    times_s: [Real; MAX_IMPULSES],
    amplitudes: [Real; MAX_IMPULSES],
    len: usize,
}

impl Default for Shaper {
    fn default() -> Self {
        Self::NONE
    }
}

impl Shaper {
    /// No shaping: the unit impulse at 0.
    pub const NONE: Shaper = {
        let mut amplitudes = [0.0; MAX_IMPULSES];
        amplitudes[0] = 1.0;
        Shaper {
            times_s: [0.0; MAX_IMPULSES],
            amplitudes,
            len: 1,
        }
    };

    /// A validated sequence.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming `shaper_times_s` (none, more than [`MAX_IMPULSES`], a
    /// different count from the amplitudes, not starting at 0, not strictly increasing) or
    /// `shaper_amplitudes` (a negative one unless `allow_negative`, a sum other than 1 within
    /// [`AMPLITUDE_SUM_TOLERANCE`]); [`Error::NonFiniteEntry`] for a NaN or infinite entry.
    pub fn try_new(
        times_s: &[Real],
        amplitudes: &[Real],
        allow_negative: bool,
    ) -> Result<Self, Error> {
        let n = times_s.len();
        if n == 0 || n > MAX_IMPULSES {
            return Err(Error::OutOfRange {
                name: "shaper_times_s",
                expected: "1 to 8 impulse times",
            });
        }
        if amplitudes.len() != n {
            return Err(Error::OutOfRange {
                name: "shaper_amplitudes",
                expected: "one amplitude per impulse time",
            });
        }
        for (name, v) in [
            ("shaper_times_s", times_s),
            ("shaper_amplitudes", amplitudes),
        ] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFiniteEntry {
                    name,
                    row: 0,
                    col: i,
                });
            }
        }
        if times_s[0] != 0.0 {
            return Err(Error::OutOfRange {
                name: "shaper_times_s",
                expected: "a sequence whose first impulse is at 0 s",
            });
        }
        if times_s.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::OutOfRange {
                name: "shaper_times_s",
                expected: "strictly increasing",
            });
        }
        if !allow_negative && amplitudes.iter().any(|a| *a < 0.0) {
            return Err(Error::OutOfRange {
                name: "shaper_amplitudes",
                expected: "non-negative (unless negative impulses are allowed)",
            });
        }
        let sum: Real = amplitudes.iter().sum();
        if (sum - 1.0).abs() > AMPLITUDE_SUM_TOLERANCE {
            return Err(Error::OutOfRange {
                name: "shaper_amplitudes",
                expected: "amplitudes summing to 1 (within 1e-9)",
            });
        }
        let mut out = Self {
            times_s: [0.0; MAX_IMPULSES],
            amplitudes: [0.0; MAX_IMPULSES],
            len: n,
        };
        out.times_s[..n].copy_from_slice(times_s);
        out.amplitudes[..n].copy_from_slice(amplitudes);
        Ok(out)
    }

    /// The number of impulses (1 for [`Shaper::NONE`]).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never true: a shaper has at least one impulse.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The impulse times (s).
    pub fn times_s(&self) -> &[Real] {
        self.times_s.get(..self.len).unwrap_or(&[])
    }

    /// The amplitudes.
    pub fn amplitudes(&self) -> &[Real] {
        self.amplitudes.get(..self.len).unwrap_or(&[])
    }

    /// The time of the last impulse (s): how much the shaper lengthens the move.
    pub fn duration_s(&self) -> Real {
        self.times_s().last().copied().unwrap_or(0.0)
    }

    /// Whether this is the unit impulse at 0.
    pub fn is_identity(&self) -> bool {
        self.len == 1
    }

    /// The impulses as `(t_i, A_i)`, in storage of fixed size (for the tick path).
    pub(crate) fn pairs(&self) -> impl Iterator<Item = (Real, Real)> + '_ {
        self.times_s
            .iter()
            .zip(&self.amplitudes)
            .take(self.len)
            .map(|(t, a)| (*t, *a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bad_sequence_is_named() {
        let name = |r: Result<Shaper, Error>| match r {
            Err(Error::OutOfRange { name, .. }) | Err(Error::NonFiniteEntry { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(Shaper::try_new(&[], &[], false)), "shaper_times_s");
        assert_eq!(
            name(Shaper::try_new(&[0.0; 9], &[1.0 / 9.0; 9], false)),
            "shaper_times_s"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.0, 1.0], &[1.0], false)),
            "shaper_amplitudes"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.1, 1.0], &[0.5, 0.5], false)),
            "shaper_times_s"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.0, 1.0, 1.0], &[0.3, 0.3, 0.4], false)),
            "shaper_times_s"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.0, Real::NAN], &[0.5, 0.5], false)),
            "shaper_times_s"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.0, 1.0], &[1.5, -0.5], false)),
            "shaper_amplitudes"
        );
        assert_eq!(
            name(Shaper::try_new(&[0.0, 1.0], &[0.5, Real::NAN], true)),
            "shaper_amplitudes"
        );
        assert!(Shaper::try_new(&[0.0, 1.0], &[1.5, -0.5], true).is_ok());
    }
}
