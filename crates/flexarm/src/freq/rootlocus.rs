//! The root locus against the loop gain: the roots of `χ_K(s) = D₁(s) + K N₁(s)` for
//! `L = K L₁ = K N₁/D₁` (see [`super::stability`]), as continuous branches.
//!
//! The gains are log-spaced over `[K₀/10³, 10² K₀]` around the design gain K₀, with K₀ and
//! every boundary gain (where a root crosses the imaginary axis, [`super::gain_stability`])
//! inserted exactly. Between neighbouring gains the interval is bisected (in log K) while some
//! root moves by more than [`MAX_STEP`] (1 %) of its modulus plus the locus' scale, so the lightly damped
//! branch near ω_a stays smooth. Branches are continued by matching: the roots at each gain are
//! assigned to the branches' previous points by the permutation of least total squared
//! distance (exhaustive up to 7 roots, greedy nearest pair beyond), not by sorting, so a branch
//! never jumps to its neighbour where two cross in sorted order.

use super::jw;
use super::stability::{gain_stability, BoundaryGain};
use crate::lti::{Complex, Tf};

/// The largest step of a root between neighbouring locus points, relative to
/// `|p| + 0.01·scale` (scale: the largest open-loop root modulus).
pub const MAX_STEP: f64 = 0.01;
/// The most locus points.
pub const MAX_POINTS: usize = 20_000;

/// A root locus (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RootLocus {
    /// The gains, ascending (same unit as the design gain).
    pub gains: Vec<f64>,
    /// `branches[i][j]`: branch `i`'s root at `gains[j]`.
    pub branches: Vec<Vec<Complex>>,
    /// The design gain K₀.
    pub design_gain: f64,
    /// The imaginary-axis crossings: boundary gains with their frequency.
    pub crossings: Vec<BoundaryGain>,
    /// The open-loop poles (the locus' start, K → 0).
    pub open_loop_poles: Vec<Complex>,
    /// The open-loop zeros (where finite branches end, K → ∞).
    pub open_loop_zeros: Vec<Complex>,
}

/// Matches `roots` to `prev` (same length): the permutation of least total squared distance.
fn matched(prev: &[Complex], roots: Vec<Complex>) -> Vec<Complex> {
    let n = prev.len();
    if roots.len() != n {
        return roots;
    }
    if n <= 7 {
        let mut idx: Vec<usize> = (0..n).collect();
        let mut best = (f64::INFINITY, idx.clone());
        permute(&mut idx, 0, &mut |p| {
            let c: f64 = p
                .iter()
                .enumerate()
                .map(|(i, &j)| (prev[i] - roots[j]).norm_sqr())
                .sum();
            if c < best.0 {
                best = (c, p.to_vec());
            }
        });
        return best.1.iter().map(|&j| roots[j]).collect();
    }
    // Greedy: repeatedly take the closest remaining (branch, root) pair.
    let mut out = vec![Complex::new(f64::NAN, f64::NAN); n];
    let mut free: Vec<usize> = (0..n).collect();
    for _ in 0..n {
        let mut b = (f64::INFINITY, 0, 0);
        for i in (0..n).filter(|&i| out[i].re.is_nan()) {
            for (fj, &j) in free.iter().enumerate() {
                let d = (prev[i] - roots[j]).norm_sqr();
                if d < b.0 {
                    b = (d, i, fj);
                }
            }
        }
        out[b.1] = roots[free[b.2]];
        free.swap_remove(b.2);
    }
    out
}

fn permute(a: &mut [usize], k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == a.len() {
        f(a);
        return;
    }
    for i in k..a.len() {
        a.swap(k, i);
        permute(a, k + 1, f);
        a.swap(k, i);
    }
}

/// The root locus of `L = K L₁` around the design gain `design_gain` (module docs).
pub fn root_locus(l1: &Tf, design_gain: f64) -> RootLocus {
    root_locus_with_step(l1, design_gain, MAX_STEP)
}

/// [`root_locus`] with another largest step between neighbouring points than [`MAX_STEP`],
/// relative as there: a coarser locus for a view redrawn on every change (the designer's page
/// uses 0.05, about a fifth of the points for the paper's loops). The gains, the design gain
/// and the crossings are the same; only the points between them are fewer.
///
/// ```
/// use flexarm::freq::rootlocus::{root_locus, root_locus_with_step};
/// let l1 = flexarm::lti::Tf::new(vec![1.0], vec![0.0, 2.0, 1.0]).unwrap(); // 1/(s(s + 2))
/// let (fine, coarse) = (root_locus(&l1, 1.0), root_locus_with_step(&l1, 1.0, 0.05));
/// assert!(coarse.gains.len() < fine.gains.len());
/// assert_eq!(coarse.crossings, fine.crossings);
/// assert!(coarse.gains.contains(&1.0));
/// ```
pub fn root_locus_with_step(l1: &Tf, design_gain: f64, max_step: f64) -> RootLocus {
    let (n1, d1) = (l1.num(), l1.den());
    let roots_at = |k: f64| jw::roots(&(d1 + &n1.scale(k)));
    let gs = gain_stability(l1, design_gain);
    let open_loop_poles = jw::roots(d1);
    let scale = open_loop_poles
        .iter()
        .map(|p| p.norm())
        .fold(1e-9f64, f64::max);
    let (lo, hi) = (design_gain * 1e-3, design_gain * 1e2);
    // The special gains exactly; grid points next to one give way to it.
    let special: Vec<f64> = std::iter::once(design_gain)
        .chain(gs.boundaries.iter().map(|b| b.gain_per_s))
        .filter(|k| *k >= lo && *k <= hi)
        .collect();
    let mut base: Vec<f64> = (0..=100)
        .map(|i| lo * (hi / lo).powf(i as f64 / 100.0))
        .filter(|k| !special.iter().any(|s| (k - s).abs() <= 1e-9 * s))
        .chain(special.iter().copied())
        .collect();
    base.sort_by(f64::total_cmp);
    base.dedup();

    let far = |a: &[Complex], b: &[Complex]| {
        a.len() != b.len()
            || a.iter()
                .zip(b)
                .any(|(p, q)| (p - q).norm() > max_step * (p.norm() + 0.01 * scale))
    };
    let mut gains = vec![base[0]];
    let mut branches_t: Vec<Vec<Complex>> = vec![roots_at(base[0])];
    for &k in &base[1..] {
        // Stack of gains still to reach from the last accepted point.
        let mut todo = vec![k];
        while let Some(&target) = todo.last() {
            // Each point roots a polynomial: a cancelled locus stops (`crate::cancel`).
            if crate::cancel::requested() {
                break;
            }
            let last = *gains.last().unwrap();
            let prev = branches_t.last().unwrap().clone();
            let r = matched(&prev, roots_at(target));
            let ratio = target / last;
            if far(&prev, &r) && ratio > 1.0 + 1e-6 && gains.len() + todo.len() < MAX_POINTS {
                todo.push((last * target).sqrt());
            } else {
                gains.push(target);
                branches_t.push(r);
                todo.pop();
            }
        }
    }
    let n = branches_t[0].len();
    let branches = (0..n)
        .map(|i| {
            branches_t
                .iter()
                .map(|r| {
                    r.get(i)
                        .copied()
                        .unwrap_or(Complex::new(f64::NAN, f64::NAN))
                })
                .collect()
        })
        .collect();
    RootLocus {
        gains,
        branches,
        design_gain,
        crossings: gs
            .boundaries
            .iter()
            .filter(|b| b.omega_rad_s.is_some())
            .copied()
            .collect(),
        open_loop_poles,
        open_loop_zeros: jw::roots(n1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `K/(s(s + 2))`: the roots of `s² + 2s + K` meet at −1 for K = 1 and split into
    /// `−1 ± j√(K − 1)`; the branches stay continuous (each moves little per step) and the
    /// upper branch keeps a non-negative imaginary part after the split.
    #[test]
    fn second_order_locus_is_continuous() {
        let l1 = Tf::new(vec![1.0], vec![0.0, 2.0, 1.0]).unwrap();
        let rl = root_locus(&l1, 1.0);
        assert_eq!(rl.branches.len(), 2);
        for b in &rl.branches {
            for w in b.windows(2) {
                assert!((w[1] - w[0]).norm() < 0.2, "{w:?}");
            }
        }
        let j = rl.gains.iter().position(|&k| k >= 50.0).unwrap();
        let (a, b) = (rl.branches[0][j], rl.branches[1][j]);
        assert!((a.re + 1.0).abs() < 1e-6 && (b.re + 1.0).abs() < 1e-6);
        assert!((a.im.abs() - (rl.gains[j] - 1.0).sqrt()).abs() < 1e-6);
        assert!(rl.gains.contains(&1.0));
    }
}
