//! Many 4-state simulations advancing side by side (structure of arrays).
//!
//! A parameter sweep runs thousands of small exact simulations. Stepping one 4-state system is
//! latency-bound (each step waits for the previous one); stepping `4·W` independent systems in
//! lanes — every state component stored as `W` SIMD vectors of 4 lanes ([`Lane`]) — lets the
//! CPU issue the lanes' multiply-adds as vector instructions and hides the latency. Each lane has
//! its own discretised matrices, so lanes may differ in every parameter; they share the step size
//! and length.
//!
//! The recurrence per lane is the exact FOH interval form of [`flexarm::lti::Foh`]:
//! `x[k+1] = Φ x[k] + Γ_b u(t_k⁺) + Γ_e u(t_{k+1}⁻)`.
//!
//! Why `wide`: written as plain `[f64; L]` loops, LLVM's SLP vectoriser packed this kernel across
//! the wrong dimension (strided gathers, 4.5 ns per lane-step against 2.1 ns here); explicit
//! 4-wide vectors give the same code as a hand-written C loop (see docs/performance.md).

use flexarm::lti::Foh;
use flexarm::Error;

/// Four f64 lanes (a SIMD vector where the target has one).
pub type Lane = wide::f64x4;

/// The state of `4·W` lanes: `x[i][w]` holds state component `i` of lanes `4w .. 4w+4`.
pub type LaneState<const W: usize> = [[Lane; W]; 4];

/// The discretised matrices of `4·W` 4-state single-input systems, lane-interleaved.
#[derive(Clone, Debug)]
pub struct Lanes4<const W: usize> {
    phi: [[[Lane; W]; 4]; 4],
    gb: [[Lane; W]; 4],
    ge: [[Lane; W]; 4],
}

impl<const W: usize> Lanes4<W> {
    /// The number of simulations advanced together, `4·W`.
    pub const LANES: usize = 4 * W;

    /// Packs `4·W` FOH discretisations (each 4 states, 1 input) into lanes.
    ///
    /// # Errors
    /// [`Error::Dimension`] when a system is not 4-state single-input or the count is not `4·W`.
    pub fn new(systems: &[Foh]) -> Result<Self, Error> {
        if systems.len() != Self::LANES {
            return Err(Error::Dimension {
                what: "batch lanes".into(),
                expected: Self::LANES,
                got: systems.len(),
            });
        }
        let mut phi = [[[[0.0; 4]; W]; 4]; 4];
        let mut gb = [[[0.0; 4]; W]; 4];
        let mut ge = [[[0.0; 4]; W]; 4];
        for (lane, s) in systems.iter().enumerate() {
            if s.phi.nrows() != 4 || s.gamma_begin.ncols() != 1 {
                return Err(Error::Dimension {
                    what: "batch lane system states".into(),
                    expected: 4,
                    got: s.phi.nrows(),
                });
            }
            let (w, l) = (lane / 4, lane % 4);
            for i in 0..4 {
                for j in 0..4 {
                    phi[i][j][w][l] = s.phi[(i, j)];
                }
                gb[i][w][l] = s.gamma_begin[(i, 0)];
                ge[i][w][l] = s.gamma_end[(i, 0)];
            }
        }
        let pack = |a: [[f64; 4]; W]| a.map(Lane::from);
        Ok(Self {
            phi: phi.map(|row| row.map(pack)),
            gb: gb.map(pack),
            ge: ge.map(pack),
        })
    }

    /// One interval for all lanes: `x ← Φ x + Γ_b u_b + Γ_e u_e`, lane by lane.
    #[inline(always)]
    pub fn step(&self, x: &mut LaneState<W>, u_begin: &[Lane; W], u_end: &[Lane; W]) {
        let [x0, x1, x2, x3] = *x;
        for (i, out) in x.iter_mut().enumerate() {
            let [p0, p1, p2, p3] = &self.phi[i];
            let (gb, ge) = (&self.gb[i], &self.ge[i]);
            for w in 0..W {
                out[w] = p0[w] * x0[w]
                    + p1[w] * x1[w]
                    + p2[w] * x2[w]
                    + p3[w] * x3[w]
                    + gb[w] * u_begin[w]
                    + ge[w] * u_end[w];
            }
        }
    }

    /// Runs `n_intervals` steps from `x0`, with `input(k, &mut u_b, &mut u_e)` filling the lanes'
    /// interval limits, and `observe(k + 1, &x)` called after every step (e.g. a streaming metric
    /// accumulator). Nothing is allocated.
    pub fn run(
        &self,
        x0: LaneState<W>,
        n_intervals: usize,
        mut input: impl FnMut(usize, &mut [Lane; W], &mut [Lane; W]),
        mut observe: impl FnMut(usize, &LaneState<W>),
    ) -> LaneState<W> {
        let mut x = x0;
        let mut ub = [Lane::ZERO; W];
        let mut ue = [Lane::ZERO; W];
        for k in 0..n_intervals {
            input(k, &mut ub, &mut ue);
            self.step(&mut x, &ub, &ue);
            observe(k + 1, &x);
        }
        x
    }
}

/// Lane `lane` of a vector array (for reading results).
pub fn lane<const W: usize>(v: &[Lane; W], lane: usize) -> f64 {
    v[lane / 4].to_array()[lane % 4]
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm::paper;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn lanes_equal_scalar_simulations() {
        let h = 0.001;
        let mut systems = Vec::new();
        for lane in 0..8 {
            let mut app = paper::apparatus();
            app.arm = flexarm::plant::Arm::new(0.3 + 0.1 * lane as f64, 33.0, 0.01).unwrap();
            let ss = app.servo_loop_ss();
            let full = flexarm::lti::StateSpace::<flexarm::lti::Continuous>::new(
                ss.a.clone(),
                ss.b.clone(),
                DMatrix::identity(4, 4),
                DMatrix::zeros(4, 1),
            )
            .unwrap();
            systems.push(full.discretize_foh(h).unwrap());
        }
        let lanes = Lanes4::<2>::new(&systems).unwrap();
        let n = 2000;
        let u = |k: usize| (k as f64 * h).min(1.0);
        let xl = lanes.run(
            [[Lane::ZERO; 2]; 4],
            n,
            |k, ub, ue| {
                ub.fill(Lane::splat(u(k)));
                ue.fill(Lane::splat(u(k + 1)));
            },
            |_, _| {},
        );
        for (l, s) in systems.iter().enumerate() {
            let xs = s
                .simulate_states(&DVector::zeros(4), n, |k| (u(k), u(k + 1)))
                .unwrap();
            for i in 0..4 {
                let a = lane(&xl[i], l);
                let b = xs[(i, n)];
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "lane {l} state {i}: {a} vs {b}"
                );
            }
        }
        assert!(Lanes4::<1>::new(&systems).is_err());
    }
}
