//! A/D and D/A converters: mid-tread uniform quantisation with clipping at full scale.

use crate::Error;

/// A `bits`-bit bipolar converter with full scale `±range` (in the channel's units):
///
/// ```text
/// q = 2·range / 2^bits                                  (one LSB)
/// code = clamp(round(v / q), −2^(bits−1), 2^(bits−1) − 1)
/// value = code · q                                      (so 0 reads exactly 0)
/// ```
///
/// Inside the range (`−range − q/2 ≤ v < range − q/2`) the error is at most half an LSB; outside
/// it the reading is clipped to the end codes (`−range` or `range − q`) and flagged.
///
/// ```
/// use flexarm::sampled::Quantiser;
/// let q = Quantiser::try_new(12, 180.0).unwrap(); // 12 bits over ±180: q = 360/4096
/// assert!((q.lsb() - 0.087890625).abs() < 1e-15);
/// assert_eq!(q.quantise(0.0), (0.0, false));
/// assert_eq!(q.quantise(0.05), (0.087890625, false)); // rounds to one LSB
/// assert_eq!(q.quantise(500.0), (180.0 - 0.087890625, true));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantiser {
    lsb: f64,
    min_code: f64,
    max_code: f64,
    bits: u32,
}

pub use crate::limits::MAX_BITS;

impl Quantiser {
    /// # Errors
    /// [`Error::InvalidParameter`] for `bits` outside `1 ..= 32` or a non-positive `range`.
    pub fn try_new(bits: u32, range: f64) -> Result<Self, Error> {
        if !(1..=MAX_BITS).contains(&bits) {
            return Err(Error::invalid(
                "bits",
                format!("must be between 1 and {MAX_BITS} (got {bits})"),
            ));
        }
        crate::error::require_positive("range", range)?;
        let half = (1u64 << (bits - 1)) as f64;
        Ok(Self {
            lsb: range / half,
            min_code: -half,
            max_code: half - 1.0,
            bits,
        })
    }

    /// One LSB, `2·range/2^bits`.
    pub fn lsb(&self) -> f64 {
        self.lsb
    }

    /// The number of bits.
    pub fn bits(&self) -> u32 {
        self.bits
    }

    /// The converted value and whether it was clipped. NaN converts to 0, flagged.
    #[inline]
    pub fn quantise(&self, v: f64) -> (f64, bool) {
        if v.is_nan() {
            return (0.0, true);
        }
        let c = (v / self.lsb).round();
        if c > self.max_code {
            (self.max_code * self.lsb, true)
        } else if c < self.min_code {
            (self.min_code * self.lsb, true)
        } else {
            (c * self.lsb, false)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Inside the range the error is at most half an LSB (plus rounding of the product).
        #[test]
        fn error_is_at_most_half_an_lsb(bits in 1u32..=24, range in 1e-3f64..1e4, f in -1.0f64..1.0) {
            let q = Quantiser::try_new(bits, range).unwrap();
            let v = f * (range - q.lsb());
            let (out, clipped) = q.quantise(v);
            prop_assert!(!clipped);
            prop_assert!((out - v).abs() <= 0.5 * q.lsb() * (1.0 + 1e-12), "{v} -> {out}");
        }

        /// Beyond it the output is an end code and flagged; never beyond the range.
        #[test]
        fn clips_at_full_scale(bits in 1u32..=24, range in 1e-3f64..1e4, f in 1.01f64..100.0, sign in prop::bool::ANY) {
            let q = Quantiser::try_new(bits, range).unwrap();
            // Beyond the last code's rounding interval: |v| ≥ range + q.
            let v = if sign { f * (range + q.lsb()) } else { -f * (range + q.lsb()) };
            let (out, clipped) = q.quantise(v);
            prop_assert!(clipped);
            prop_assert!(out >= -range && out <= range - q.lsb() * (1.0 - 1e-12));
        }
    }

    #[test]
    fn rejects_bad_bits() {
        assert!(Quantiser::try_new(0, 1.0).is_err());
        assert!(Quantiser::try_new(33, 1.0).is_err());
        assert!(Quantiser::try_new(12, 0.0).is_err());
    }
}
