//! Command profiles (re-exported from `flexarm-rt`, so the controller generates the very same
//! commands tick by tick).

pub use flexarm_rt::profile::{Derivatives, Profile, ProfileKind};
