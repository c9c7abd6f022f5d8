//! Many 4-state simulations advancing side by side (structure of arrays).
//!
//! A parameter sweep runs thousands of small exact simulations. Stepping one 4-state system is
//! latency-bound (each step waits for the previous one); stepping `L` independent systems in
//! lanes — every state component stored as `[f64; L]` — lets the compiler issue the `L` lanes'
//! multiply-adds as SIMD instructions and hides the latency. Each lane has its own discretised
//! matrices, so lanes may differ in every parameter; they share the step size and length.
//!
//! The recurrence per lane is the exact FOH interval form of [`crate::lti::Foh`]:
//! `x[k+1] = Φ x[k] + Γ_b u(t_k⁺) + Γ_e u(t_{k+1}⁻)`.

use crate::lti::Foh;
use crate::Error;

/// The discretised matrices of `L` 4-state single-input systems, lane-interleaved.
#[derive(Clone, Debug)]
pub struct Lanes4<const L: usize> {
    /// `phi[i][j][lane]` = Φ_ij of that lane.
    phi: [[[f64; L]; 4]; 4],
    /// `gb[i][lane]` = Γ_b,i.
    gb: [[f64; L]; 4],
    /// `ge[i][lane]` = Γ_e,i.
    ge: [[f64; L]; 4],
}

/// The state of `L` lanes: `x[i][lane]`.
pub type LaneState<const L: usize> = [[f64; L]; 4];

impl<const L: usize> Lanes4<L> {
    /// Packs `L` FOH discretisations (each 4 states, 1 input) into lanes.
    ///
    /// # Errors
    /// [`Error::Dimension`] when a system is not 4-state single-input or the count is not `L`.
    pub fn new(systems: &[Foh]) -> Result<Self, Error> {
        if systems.len() != L {
            return Err(Error::Dimension {
                what: "batch lanes".into(),
                expected: L,
                got: systems.len(),
            });
        }
        let mut phi = [[[0.0; L]; 4]; 4];
        let mut gb = [[0.0; L]; 4];
        let mut ge = [[0.0; L]; 4];
        for (lane, s) in systems.iter().enumerate() {
            if s.phi.nrows() != 4 || s.gamma_begin.ncols() != 1 {
                return Err(Error::Dimension {
                    what: "batch lane system states".into(),
                    expected: 4,
                    got: s.phi.nrows(),
                });
            }
            for i in 0..4 {
                for j in 0..4 {
                    phi[i][j][lane] = s.phi[(i, j)];
                }
                gb[i][lane] = s.gamma_begin[(i, 0)];
                ge[i][lane] = s.gamma_end[(i, 0)];
            }
        }
        Ok(Self { phi, gb, ge })
    }

    /// One interval for all lanes: `x ← Φ x + Γ_b u_b + Γ_e u_e`, lane by lane.
    #[inline(always)]
    pub fn step(&self, x: &mut LaneState<L>, u_begin: &[f64; L], u_end: &[f64; L]) {
        let mut next = [[0.0; L]; 4];
        for i in 0..4 {
            let (p, gb, ge) = (&self.phi[i], &self.gb[i], &self.ge[i]);
            let row = &mut next[i];
            for l in 0..L {
                row[l] = p[0][l] * x[0][l]
                    + p[1][l] * x[1][l]
                    + p[2][l] * x[2][l]
                    + p[3][l] * x[3][l]
                    + gb[l] * u_begin[l]
                    + ge[l] * u_end[l];
            }
        }
        *x = next;
    }

    /// Runs `n_intervals` steps from `x0`, with `input(k, &mut u_b, &mut u_e)` filling the lanes'
    /// interval limits, and `observe(k + 1, &x)` called after every step (e.g. a streaming metric
    /// accumulator). Nothing is allocated.
    pub fn run(
        &self,
        x0: LaneState<L>,
        n_intervals: usize,
        mut input: impl FnMut(usize, &mut [f64; L], &mut [f64; L]),
        mut observe: impl FnMut(usize, &LaneState<L>),
    ) -> LaneState<L> {
        let mut x = x0;
        let mut ub = [0.0; L];
        let mut ue = [0.0; L];
        for k in 0..n_intervals {
            input(k, &mut ub, &mut ue);
            self.step(&mut x, &ub, &ue);
            observe(k + 1, &x);
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn lanes_equal_scalar_simulations() {
        let h = 0.001;
        let mut systems = Vec::new();
        for lane in 0..4 {
            let mut app = samples::paper_apparatus();
            app.arm = crate::plant::Arm::new(0.3 + 0.2 * lane as f64, 33.0, 0.01).unwrap();
            let ss = app.servo_loop_ss();
            let full = crate::lti::StateSpace::<crate::lti::Continuous>::new(
                ss.a.clone(),
                ss.b.clone(),
                DMatrix::identity(4, 4),
                DMatrix::zeros(4, 1),
            )
            .unwrap();
            systems.push(full.discretize_foh(h).unwrap());
        }
        let lanes = Lanes4::<4>::new(&systems).unwrap();
        let n = 2000;
        let u = |k: usize| (k as f64 * h).min(1.0);
        let xl = lanes.run(
            [[0.0; 4]; 4],
            n,
            |k, ub, ue| {
                ub.fill(u(k));
                ue.fill(u(k + 1));
            },
            |_, _| {},
        );
        for (lane, s) in systems.iter().enumerate() {
            let xs = s
                .simulate_states(&DVector::zeros(4), n, |k| (u(k), u(k + 1)))
                .unwrap();
            for i in 0..4 {
                let a = xl[i][lane];
                let b = xs[(i, n)];
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "lane {lane} state {i}: {a} vs {b}");
            }
        }
        assert!(Lanes4::<3>::new(&systems).is_err());
    }
}
