//! Command profiles (re-exported from `flexarm-rt`, so the controller generates the very same
//! commands tick by tick), and [`Motion`]: a profile or a command table
//! ([`crate::table::CommandTable`]), the desired motion the corrections and engines consume.

pub use flexarm_rt::profile::{Derivatives, Profile, ProfileKind};

use crate::table::CommandTable;
use std::sync::Arc;

/// The desired motion `y_c`: a rest-to-rest [`Profile`] (fixed size, `Copy`, what the
/// controller can generate) or a [`CommandTable`] (a spline through many knots, shared).
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// A closed-form profile.
    Profile(Profile),
    /// `[command] profile = "table"`: the septic spline through a table's knots.
    Table(Arc<CommandTable>),
}

impl From<Profile> for Motion {
    fn from(p: Profile) -> Self {
        Motion::Profile(p)
    }
}

impl Motion {
    /// Derivatives 0…7 at `t_s` (s), the right-hand limit at a breakpoint (rad/sⁿ).
    #[inline]
    pub fn eval_all(&self, t_s: f64) -> [f64; 8] {
        match self {
            Motion::Profile(p) => p.eval_all(t_s),
            Motion::Table(t) => t.eval_all(t_s),
        }
    }

    /// Derivatives 0…7 at `t_s` (s), the left-hand limit at a breakpoint (rad/sⁿ).
    #[inline]
    pub fn eval_all_left(&self, t_s: f64) -> [f64; 8] {
        match self {
            Motion::Profile(p) => p.eval_all_left(t_s),
            Motion::Table(t) => t.eval_all_left(t_s),
        }
    }

    /// The breakpoints (s), increasing (a profile's may repeat).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Motion::Profile(p) => {
                let (b, n) = p.breakpoints();
                b[..n].to_vec()
            }
            Motion::Table(t) => t.breakpoints().to_vec(),
        }
    }

    /// The highest derivative continuous everywhere (−1: the position jumps); 3 for a table.
    pub fn continuity(&self) -> i32 {
        match self {
            Motion::Profile(p) => p.kind().continuity(),
            Motion::Table(_) => 3,
        }
    }

    /// The scenario-file name (`"quintic"`, …, `"table"`).
    pub fn name(&self) -> &'static str {
        match self {
            Motion::Profile(p) => p.kind().name(),
            Motion::Table(_) => "table",
        }
    }

    /// The distance moved: the final value (rad).
    pub fn distance_rad(&self) -> f64 {
        match self {
            Motion::Profile(p) => p.distance_rad(),
            Motion::Table(t) => t.distance_rad(),
        }
    }

    /// Where the motion ends (s).
    pub fn duration_s(&self) -> f64 {
        match self {
            Motion::Profile(p) => p.duration_s(),
            Motion::Table(t) => t.duration_s(),
        }
    }

    /// The profile, if this is one.
    pub fn as_profile(&self) -> Option<&Profile> {
        match self {
            Motion::Profile(p) => Some(p),
            Motion::Table(_) => None,
        }
    }

    /// The table, if this is one.
    pub fn as_table(&self) -> Option<&CommandTable> {
        match self {
            Motion::Profile(_) => None,
            Motion::Table(t) => Some(t),
        }
    }
}
