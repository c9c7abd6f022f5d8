//! The range of a spline piece, bounded rigorously: does the polynomial
//! `p(τ) = Σ a_k τ^k` on `τ ∈ [0, 1]` stay within `[lo, hi]`?
//!
//! On a sub-interval `[m − r, m + r]` every value lies within `D = Σ_{k≥1} |b_k| r^k` of
//! `p(m)`, where `b_k` are the Taylor coefficients of `p` about `m` (exact, from the
//! coefficients; no sampling). So a sub-interval with `p(m) ± D` inside `[lo, hi]` is inside;
//! one with `p(m)` outside is a certain violation; any other is halved. Near a value that
//! touches the bound `D` shrinks like `r²`, so only a few sub-intervals per level stay
//! undecided. At a half-width of 2⁻³⁰ the remaining doubt is below `|p'| 2⁻³⁰` and the
//! sub-interval is accepted; a piece still undecided after 4096 halvings is refused, with its
//! value nearest the bound.

/// The outcome for one piece: inside, or a value outside (or, past the search budget, the
/// value nearest the bound).
pub(super) enum Range {
    Inside,
    Outside { value: f64 },
}

/// `p(m)` and `D = Σ_{k≥1} |b_k| r^k`, `b` the Taylor coefficients of `p` about `m`.
fn centre_and_reach(a: &[f64; 8], m: f64, r: f64) -> (f64, f64) {
    // Repeated synthetic division by (τ − m) gives b_0, b_1, … in turn.
    let mut c = *a;
    let mut b = [0.0; 8];
    for (k, bk) in b.iter_mut().enumerate() {
        for j in (k + 1..8).rev() {
            c[j - 1] += m * c[j];
        }
        *bk = c[k];
    }
    let reach = b[1..].iter().rev().fold(0.0, |v, bk| (v + bk.abs()) * r);
    (b[0], reach)
}

/// Whether `p` (ascending coefficients in `τ`) stays within `[lo, hi]` on `[0, 1]`.
pub(super) fn check(a: &[f64; 8], lo: f64, hi: f64) -> Range {
    let mut work: Vec<(f64, f64)> = vec![(0.5, 0.5)];
    let mut budget = 4096;
    let mut nearest = f64::NAN;
    while let Some((m, r)) = work.pop() {
        let (pm, d) = centre_and_reach(a, m, r);
        if !(lo..=hi).contains(&pm) || !pm.is_finite() {
            return Range::Outside { value: pm };
        }
        if pm - d >= lo && pm + d <= hi {
            continue;
        }
        if r <= 1.0 / (1u64 << 30) as f64 {
            continue;
        }
        nearest = if (hi - pm) < (pm - lo) {
            pm.max(nearest)
        } else {
            pm.min(nearest)
        };
        budget -= 1;
        if budget == 0 {
            return Range::Outside { value: nearest };
        }
        work.push((m - r / 2.0, r / 2.0));
        work.push((m + r / 2.0, r / 2.0));
    }
    Range::Inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peak_between_the_samples_is_found() {
        // p = 64 τ (1 − τ) peaks at τ = 1/2 with 16.
        let a = [0.0, 64.0, -64.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert!(matches!(check(&a, -1.0, 16.0), Range::Inside));
        assert!(matches!(check(&a, -1.0, 15.9), Range::Outside { .. }));
        // τ⁷ reaches 1 only at τ = 1; 0.99 is exceeded just before it.
        let b = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        assert!(matches!(check(&b, 0.0, 1.0), Range::Inside));
        assert!(matches!(check(&b, 0.0, 0.99), Range::Outside { .. }));
    }
}
