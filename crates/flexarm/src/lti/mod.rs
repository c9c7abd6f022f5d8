//! The linear time-invariant core: polynomials, transfer functions, state space and exact
//! discretisation. No domain knowledge lives here.
//!
//! Conventions: polynomial coefficients are stored in **ascending** powers of `s`
//! (`c[0] + c[1] s + c[2] s² + …`), the order in which the scenario files write them.

pub mod discretize;
pub mod poly;
pub mod ss;
pub mod tf;

pub use discretize::{Discretization, Foh};
pub use poly::Poly;
pub use ss::{Continuous, Discrete, StateSpace};
pub use tf::Tf;

/// Complex numbers (re-exported from nalgebra).
pub type Complex = nalgebra::Complex<f64>;
