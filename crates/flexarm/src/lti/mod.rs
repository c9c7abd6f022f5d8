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

/// The eigenvalues of a square matrix (balanced, Schur with an iteration limit); `None` when
/// the QR iteration does not converge.
pub fn eigenvalues(m: &nalgebra::DMatrix<f64>) -> Option<Vec<Complex>> {
    let n = m.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    let mut a = m.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a);
    nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 200 * n)
        .or_else(|| nalgebra::linalg::Schur::try_new(a, 1e-13, 400 * n))
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
}
