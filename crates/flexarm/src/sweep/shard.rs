//! Deterministic shards of a sweep: shard `K` of `N` is combinations `K, K+N, K+2N, …`
//! (0-based), so the `N` shards partition the sweep and their rows, put together and sorted by
//! their combination index, are exactly the whole sweep's rows. Interleaving (rather than
//! contiguous blocks) spreads the expensive corners of a grid over every shard.
//!
//! ```
//! use flexarm::sweep::Shard;
//! let s: Shard = "1/3".parse()?;
//! assert_eq!(s.combinations(8).collect::<Vec<_>>(), [1, 4, 7]);
//! assert_eq!(s.len(8), 3);
//! assert!("3/3".parse::<Shard>().is_err());
//! # Ok::<(), flexarm::Error>(())
//! ```

use super::{Sweep, SweepRow};
use crate::Error;
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count`: the combinations `i` with `i % count == index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole sweep as one shard (`0/1`).
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` (0-based) of `count`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `shard` when `count` is 0 or `index >= count`.
    pub fn new(index: usize, count: usize) -> Result<Self, Error> {
        if count == 0 {
            return Err(Error::invalid(
                "shard",
                "the number of shards N in K/N must be at least 1",
            ));
        }
        if index >= count {
            return Err(Error::invalid(
                "shard",
                format!(
                    "shard K = {index} of N = {count} does not exist: K is 0-based, 0 <= K < N \
                     (e.g. 0/{count} … {}/{count})",
                    count - 1
                ),
            ));
        }
        Ok(Self { index, count })
    }

    /// The shard's 0-based index `K`.
    pub fn index(self) -> usize {
        self.index
    }

    /// The number of shards `N`.
    pub fn count(self) -> usize {
        self.count
    }

    /// The combinations of a sweep of `total` that belong to this shard, ascending.
    pub fn combinations(self, total: usize) -> std::iter::StepBy<std::ops::Range<usize>> {
        (self.index.min(total)..total).step_by(self.count)
    }

    /// How many of a sweep's `total` combinations this shard has.
    pub fn len(self, total: usize) -> usize {
        total.saturating_sub(self.index).div_ceil(self.count)
    }

    /// Whether this shard of a sweep of `total` has no combination (`K >= total`).
    pub fn is_empty(self, total: usize) -> bool {
        self.len(total) == 0
    }

    /// Whether combination `i` is in this shard.
    pub fn contains(self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl Default for Shard {
    fn default() -> Self {
        Self::WHOLE
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = Error;

    /// `K/N`, two non-negative integers with `K < N` (`0/4`, `3/4`).
    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = || {
            Error::invalid(
                "shard",
                format!("`{s}` is not K/N: two whole numbers, 0-based K < N (e.g. 0/4)"),
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let parse = |t: &str| {
            // `usize::from_str` takes a leading `+`; K/N is digits only.
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            t.parse::<usize>().map_err(|_| bad())
        };
        Self::new(parse(k.trim())?, parse(n.trim())?)
    }
}

impl Sweep {
    /// Evaluates the combinations of `shard` ([`Sweep::evaluate`]) on all cores (rayon's
    /// global pool), returning their rows in ascending combination order; [`Shard::WHOLE`]
    /// runs the whole sweep. The rows are the same, bit for bit, whichever shard computes them.
    ///
    /// # Errors
    /// The error of the first combination (in combination order) that is invalid or fails to
    /// evaluate, located as [`Sweep::evaluate`] locates it; an unstable loop is a row.
    pub fn run(&self, shard: Shard) -> Result<Vec<SweepRow>, Error> {
        let combinations: Vec<usize> = shard.combinations(self.spec.len()).collect();
        // The caller's cancellation token (`crate::cancel`) in every rayon task: a cancelled
        // sweep evaluates no further combination and is refused.
        let token = crate::cancel::current();
        let rows: Vec<Result<SweepRow, Error>> = combinations
            .into_par_iter()
            .map(|i| {
                crate::cancel::within_opt(token.as_ref(), || self.evaluate(i))
                    .map_err(Error::from)
                    .and_then(|r| r)
            })
            .collect();
        rows.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_every_sweep() {
        for total in 0..40 {
            for count in 1..9 {
                let mut seen = vec![0u32; total];
                for k in 0..count {
                    let s = Shard::new(k, count).unwrap();
                    let c: Vec<usize> = s.combinations(total).collect();
                    assert_eq!(c.len(), s.len(total), "{s} of {total}");
                    assert!(c.windows(2).all(|w| w[1] - w[0] == count));
                    for i in c {
                        assert!(s.contains(i));
                        seen[i] += 1;
                    }
                }
                assert!(seen.iter().all(|&n| n == 1), "{count} shards of {total}");
            }
        }
    }

    #[test]
    fn parse_and_display() {
        let s: Shard = "2/5".parse().unwrap();
        assert_eq!((s.index(), s.count()), (2, 5));
        assert_eq!(s.to_string(), "2/5");
        assert_eq!(" 0 / 1 ".trim().parse::<Shard>().unwrap(), Shard::WHOLE);
        for bad in [
            "", "1", "/", "1/", "/2", "2/2", "3/2", "0/0", "-1/2", "+1/2", "a/b", "1/2/3", "1.0/2",
        ] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(
                matches!(&e, Error::InvalidParameter { name, .. } if name == "shard"),
                "{bad}: {e}"
            );
        }
        assert!(Shard::new(4, 4)
            .unwrap_err()
            .to_string()
            .contains("0 <= K < N"));
    }

    /// The shards' rows, put together, are the whole sweep's rows (index, metrics, verdict).
    #[test]
    fn shard_rows_are_the_whole_sweeps() {
        let base = "[command]\nprofile = \"quintic\"\ndistance_deg = 45.0\nduration_s = 1.75\n\
                    [simulation]\nduration_s = 2.5\nstep_s = 0.01\n";
        let spec = super::super::SweepSpec::from_toml_str(
            "base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.4, 0.6, 0.9]\n\
             \"feedforward.correction\" = [\"none\", \"simple\", \"full\"]\n",
            "s.toml",
        )
        .unwrap();
        let sweep = Sweep::new(spec, base, "b.toml").unwrap();
        let whole = sweep.run(Shard::WHOLE).unwrap();
        assert_eq!(whole.len(), 9);
        assert!(whole.iter().enumerate().all(|(i, r)| r.index == i));
        let mut union: Vec<SweepRow> = (0..4)
            .flat_map(|k| sweep.run(Shard::new(k, 4).unwrap()).unwrap())
            .collect();
        union.sort_by_key(|r| r.index);
        assert_eq!(union, whole);
    }

    #[test]
    fn a_shard_past_the_end_is_empty() {
        let s = Shard::new(5, 8).unwrap();
        assert!(s.is_empty(3));
        assert_eq!(s.combinations(3).count(), 0);
        assert_eq!(s.len(6), 1);
    }
}
