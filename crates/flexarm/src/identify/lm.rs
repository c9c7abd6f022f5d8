//! A small Levenberg–Marquardt on nalgebra (the `levenberg-marquardt` crate 0.15 is built on
//! nalgebra 0.34, ours is 0.35: its matrices are not ours).
//!
//! Minimises `½‖r(θ)‖²`. Each iteration solves `(JᵀJ + λ D) δ = −Jᵀr`, `D = diag(JᵀJ)`
//! (Marquardt's scaling, so the damping is invariant to the parameters' units), by Cholesky;
//! a step that lowers the cost is taken and λ divided by 3, otherwise λ is multiplied by 4 and
//! the step solved again. Steps are limited to [`MAX_STEP`] per component (the dynamic
//! parameters are logarithms: a factor e at most per iteration). It stops when the cost falls
//! by less than [`REL_COST_TOL`] of itself in an accepted step, when the step is below
//! [`REL_STEP_TOL`] of the parameters, when the gradient vanishes, when no step in
//! [`MAX_REJECTS`] lowers the cost (the minimum within rounding), or after the iteration limit.

use super::normal::Normal;
use crate::Error;
use nalgebra::DVector;

/// Largest change of one parameter in one step.
pub(crate) const MAX_STEP: f64 = 1.0;
/// Convergence: relative cost reduction of an accepted step.
pub(crate) const REL_COST_TOL: f64 = 1e-12;
/// Convergence: step relative to the parameters.
pub(crate) const REL_STEP_TOL: f64 = 1e-11;
/// Rejected steps in a row after which the minimum is taken as reached.
pub(crate) const MAX_REJECTS: usize = 24;

/// Why the iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Termination {
    /// The cost stopped falling (relative reduction below the tolerance).
    SmallCostReduction,
    /// The step became negligible against the parameters.
    SmallStep,
    /// The gradient is zero to rounding.
    SmallGradient,
    /// No step lowers the cost: the minimum within rounding.
    NoFurtherDecrease,
    /// The iteration limit was reached first (the fit may not have converged).
    MaxIterations,
}

impl Termination {
    /// Whether this counts as converged.
    pub fn converged(self) -> bool {
        self != Termination::MaxIterations
    }
}

/// The result of a minimisation.
#[derive(Clone, Debug)]
pub(crate) struct Minimum {
    pub theta: DVector<f64>,
    /// The normal equations at `theta`.
    pub normal: Normal,
    pub iterations: usize,
    pub termination: Termination,
}

/// Minimises `‖r(θ)‖²` from `theta`, `eval` giving the normal equations (`JᵀJ`, `Jᵀr`,
/// `‖r‖²`); an `eval` error at a trial point is a rejected step.
///
/// # Errors
/// `eval`'s error at the starting point.
pub(crate) fn minimise<F>(
    theta: DVector<f64>,
    max_iterations: usize,
    mut eval: F,
) -> Result<Minimum, Error>
where
    F: FnMut(&DVector<f64>) -> Result<Normal, Error>,
{
    let mut normal = eval(&theta)?;
    let mut theta = theta;
    let mut cost = normal.cost;
    let mut lambda = 1e-3;
    let mut termination = Termination::MaxIterations;
    let mut iterations = 0;
    'outer: while iterations < max_iterations {
        iterations += 1;
        let h = normal.jtj.clone();
        let g = normal.jtr.clone();
        if g.amax() <= 1e-300 || cost == 0.0 {
            termination = Termination::SmallGradient;
            break;
        }
        let dmax = h.diagonal().amax();
        for _ in 0..MAX_REJECTS {
            let mut a = h.clone();
            for i in 0..a.nrows() {
                a[(i, i)] += lambda * h[(i, i)].max(1e-12 * dmax);
            }
            let Some(ch) = a.cholesky() else {
                lambda *= 4.0;
                continue;
            };
            let mut delta = -ch.solve(&g);
            let big = delta.amax();
            if big > MAX_STEP {
                delta *= MAX_STEP / big;
            }
            let trial = &theta + &delta;
            if let Ok(n2) = eval(&trial) {
                let c2 = n2.cost;
                if c2.is_finite() && c2 < cost {
                    let reduction = (cost - c2) / cost;
                    let small_step = delta.norm() <= REL_STEP_TOL * (theta.norm() + REL_STEP_TOL);
                    theta = trial;
                    normal = n2;
                    cost = c2;
                    lambda = (lambda / 3.0).max(1e-12);
                    if reduction < REL_COST_TOL {
                        termination = Termination::SmallCostReduction;
                        break 'outer;
                    }
                    if small_step {
                        termination = Termination::SmallStep;
                        break 'outer;
                    }
                    continue 'outer;
                }
            }
            lambda *= 4.0;
        }
        termination = Termination::NoFurtherDecrease;
        break;
    }
    Ok(Minimum {
        theta,
        normal,
        iterations,
        termination,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Fits `y = a e^{b t}` to exact data from (2, −1.5), starting at (1, 0): converges to the
    /// truth within 1e-10 (Jacobian analytic).
    #[test]
    fn fits_an_exponential() {
        let t: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * (-1.5 * t).exp()).collect();
        let m = minimise(DVector::from_vec(vec![1.0, 0.0]), 100, |p| {
            let r = DVector::from_iterator(
                t.len(),
                t.iter().zip(&y).map(|(t, y)| p[0] * (p[1] * t).exp() - y),
            );
            let mut j = DMatrix::zeros(t.len(), 2);
            for (k, t) in t.iter().enumerate() {
                j[(k, 0)] = (p[1] * t).exp();
                j[(k, 1)] = p[0] * t * (p[1] * t).exp();
            }
            Ok(Normal {
                cost: r.norm_squared(),
                ss: vec![r.norm_squared()],
                jtj: j.transpose() * &j,
                jtr: j.transpose() * &r,
            })
        })
        .unwrap();
        assert!(m.termination.converged(), "{:?}", m.termination);
        assert!((m.theta[0] - 2.0).abs() < 1e-10 && (m.theta[1] + 1.5).abs() < 1e-10);
    }
}
