//! The root-locus figure: the branches of the closed-loop roots against the loop gain, the
//! open-loop poles × and zeros ○, the closed-loop poles at the design gain ■, the
//! imaginary-axis crossings ◆ with their gain and frequency, and rays of constant damping
//! ζ = 0.05, 0.2, 0.5 — the one builder of `flexarm rootlocus`, `flexarm report` and the
//! designer's page (`flexarm serve`).
//!
//! Plain data in (points `[re, im]` in rad/s, gains in 1/s, as the caller computed them); this
//! module only lays the figure out: the window around the slow part of the locus
//! ([`RootLocusView::Slow`]) or around all of it ([`RootLocusView::Whole`]).

use crate::color::Color;
use crate::line::{LinePlot, Series};
use crate::style::{LegendPosition, Marker, MarkerShape};

/// Which part of the locus the figure shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootLocusView {
    /// Around the slow part: the open-loop roots within ten times their median modulus (the
    /// servo's pole at 1/τ_d and the arm lead's zero at ω_a/(2ζ_a) lie far out and would
    /// squash the rest), the crossings, and the design poles in that range.
    Slow,
    /// All of the locus.
    Whole,
}

/// A root locus to draw (module docs).
///
/// ```
/// use flexarm_plot::{RootLocusPlot, RootLocusView};
/// // L = K/(s(s + 2)): poles 0 and −2 meet at −1 and leave vertically.
/// let k = [0.1, 1.0, 4.0];
/// let up: Vec<[f64; 2]> = k.iter().map(|&k: &f64| {
///     if k <= 1.0 { [-1.0 + (1.0 - k).sqrt(), 0.0] } else { [-1.0, (k - 1.0).sqrt()] }
/// }).collect();
/// let down: Vec<[f64; 2]> = up.iter().map(|p| if p[1] == 0.0 { [-2.0 - p[0], 0.0] } else { [p[0], -p[1]] }).collect();
/// let rl = RootLocusPlot::new("root locus")
///     .with_branch(up)
///     .with_branch(down)
///     .with_open_loop_poles(vec![[0.0, 0.0], [-2.0, 0.0]])
///     .with_design(1.0, vec![[-1.0, 0.0], [-1.0, 0.0]]);
/// assert!((rl.half_height(RootLocusView::Slow) - 1.3 * 2.0).abs() < 1e-12);
/// let svg = rl.to_line_plot(RootLocusView::Slow).to_svg().unwrap();
/// assert!(svg.contains("G = 1 1/s"));
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RootLocusPlot {
    title: String,
    branches: Vec<Vec<[f64; 2]>>,
    open_loop_poles: Vec<[f64; 2]>,
    open_loop_zeros: Vec<[f64; 2]>,
    design: Option<(f64, Vec<[f64; 2]>)>,
    crossings: Vec<(f64, f64)>,
    size: Option<(u32, u32)>,
    max_points: Option<usize>,
}

fn norm(p: &[f64; 2]) -> f64 {
    p[0].hypot(p[1])
}

/// `a+bj` with four significant figures.
fn complex(z: [f64; 2]) -> String {
    if z[1].abs() <= 1e-9 * norm(&z) {
        format!("{:.4}", z[0])
    } else {
        format!("{:.4}{:+.4}j", z[0], z[1])
    }
}

impl RootLocusPlot {
    /// An empty locus under `title`.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Self::default()
        }
    }

    /// Adds a branch: its roots `[re, im]` (rad/s) in order of increasing gain.
    pub fn with_branch(mut self, points: Vec<[f64; 2]>) -> Self {
        self.branches.push(points);
        self
    }

    /// The open-loop poles (where the branches start, K → 0).
    pub fn with_open_loop_poles(mut self, poles: Vec<[f64; 2]>) -> Self {
        self.open_loop_poles = poles;
        self
    }

    /// The open-loop zeros (where finite branches end, K → ∞).
    pub fn with_open_loop_zeros(mut self, zeros: Vec<[f64; 2]>) -> Self {
        self.open_loop_zeros = zeros;
        self
    }

    /// The design gain (1/s) and the closed-loop poles at it, marked ■ and labelled
    /// `G = … 1/s` at the one with the largest imaginary part in the window.
    pub fn with_design(mut self, gain_per_s: f64, poles: Vec<[f64; 2]>) -> Self {
        self.design = Some((gain_per_s, poles));
        self
    }

    /// An imaginary-axis crossing: at gain `gain_per_s` a pair crosses at `±j omega_rad_s`.
    pub fn with_crossing(mut self, gain_per_s: f64, omega_rad_s: f64) -> Self {
        self.crossings.push((gain_per_s, omega_rad_s));
        self
    }

    /// The image size in pixels (the plot crate's default otherwise).
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    /// Draws at most about `n` points of each branch (every k-th, the first and the last; the
    /// marks are drawn where they are): for a page redrawn on every slider move. Unset: all.
    pub fn with_max_points(mut self, n: usize) -> Self {
        self.max_points = Some(n.max(2));
        self
    }

    /// The window's half-height (rad/s) for `view` (see [`RootLocusView`]); the window spans
    /// `[−1.6 r, 0.6 r]` × `[−r, r]`.
    pub fn half_height(&self, view: RootLocusView) -> f64 {
        match view {
            RootLocusView::Slow => self.slow_window(),
            RootLocusView::Whole => self.full_window(),
        }
    }

    fn slow_window(&self) -> f64 {
        let mut mods: Vec<f64> = self
            .open_loop_poles
            .iter()
            .chain(&self.open_loop_zeros)
            .map(norm)
            .filter(|m| *m > 0.0)
            .collect();
        mods.sort_by(f64::total_cmp);
        let median = mods
            .get(mods.len().saturating_sub(1) / 2)
            .copied()
            .unwrap_or(1.0);
        let slow = 10.0 * median;
        let design: Vec<f64> = self
            .design
            .iter()
            .flat_map(|(_, p)| p.iter().map(norm))
            .collect();
        let r = mods
            .iter()
            .chain(&design)
            .copied()
            .filter(|m| *m <= slow)
            .chain(self.crossings.iter().map(|c| c.1))
            .filter(|m| m.is_finite())
            .fold(1.0f64, f64::max);
        1.3 * r
    }

    fn full_window(&self) -> f64 {
        self.branches
            .iter()
            .flatten()
            .chain(&self.open_loop_zeros)
            .map(|z| z[0].abs().max(z[1].abs()))
            .filter(|m| m.is_finite())
            .fold(1.0f64, f64::max)
            * 1.1
    }

    fn thinned(&self, b: &[[f64; 2]]) -> Vec<[f64; 2]> {
        match self.max_points {
            Some(n) if b.len() > n => {
                let stride = b.len().div_ceil(n);
                let mut out: Vec<[f64; 2]> = b.iter().step_by(stride).copied().collect();
                if !(b.len() - 1).is_multiple_of(stride) {
                    out.push(b[b.len() - 1]);
                }
                out
            }
            _ => b.to_vec(),
        }
    }

    /// The figure (module docs) of `view` as a [`LinePlot`], to render or adjust.
    pub fn to_line_plot(&self, view: RootLocusView) -> LinePlot {
        let r = self.half_height(view);
        let title = match view {
            RootLocusView::Slow => self.title.clone(),
            RootLocusView::Whole => format!("{} (whole locus)", self.title),
        };
        let mut p = LinePlot::new(title, "Re s [1/s]", "Im s [rad/s]")
            .with_x_range(-1.6 * r, 0.6 * r)
            .with_y_range(-r, r)
            .with_legend(LegendPosition::OutsideRight);
        if let Some((w, h)) = self.size {
            p = p.with_size(w, h);
        }
        let (x_lo, y_hi) = (-1.6 * r, r);
        for (n, zeta) in [0.05f64, 0.2, 0.5].into_iter().enumerate() {
            let (c, s) = (zeta, (1.0 - zeta * zeta).sqrt());
            let len = 3.0 * r;
            for sign in [1.0, -1.0] {
                // One legend entry for all the rays; each ray is labelled where it leaves the
                // window's upper half (the top edge, or the left edge for the steep ones).
                let label = if sign > 0.0 && n == 0 {
                    "ζ = const (0.05, 0.2, 0.5)".to_string()
                } else {
                    String::new()
                };
                p = p.with_series(
                    Series::new(label, vec![0.0, -c * len], vec![0.0, sign * s * len])
                        .dotted()
                        .with_color(Color::GREY)
                        .with_width(0.8),
                );
            }
            let t = (y_hi / s).min(x_lo.abs() / c) * 0.88;
            p = p.with_marker(
                Marker::new(-c * t, s * t, format!("ζ = {zeta}"))
                    .with_shape(MarkerShape::Plus)
                    .with_color(Color::GREY),
            );
        }
        for (i, b) in self.branches.iter().enumerate() {
            let start = b.first().copied().unwrap_or_default();
            let b = self.thinned(b);
            p = p.with_series(Series::new(
                format!("branch {} from {}", i + 1, complex(start)),
                b.iter().map(|z| z[0]).collect(),
                b.iter().map(|z| z[1]).collect(),
            ));
        }
        // The symbols are explained in the legend, which sits outside the plot area (framed,
        // never over a branch).
        let key = [
            (MarkerShape::Cross, Color::BLACK, "open-loop poles (K → 0)"),
            (MarkerShape::Circle, Color::BLACK, "open-loop zeros (K → ∞)"),
            (
                MarkerShape::Square,
                Color::hex(0x1F618D),
                "closed-loop poles at the scenario's G",
            ),
            (
                MarkerShape::Diamond,
                Color::RED,
                "imaginary-axis crossings (critical gains)",
            ),
            (
                MarkerShape::Plus,
                Color::GREY,
                "where a ζ ray leaves the view",
            ),
        ];
        for (shape, color, text) in key {
            p = p.with_legend_symbol(shape, color, text);
        }
        for z in &self.open_loop_poles {
            p = p.with_marker(Marker::new(z[0], z[1], "").with_shape(MarkerShape::Cross));
        }
        for z in &self.open_loop_zeros {
            p = p.with_marker(Marker::new(z[0], z[1], "").with_shape(MarkerShape::Circle));
        }
        if let Some((gain, poles)) = &self.design {
            // The label goes on the design pole with the largest imaginary part (in the window).
            let top = (0..poles.len())
                .filter(|&i| norm(&poles[i]) <= 1.5 * r)
                .max_by(|&a, &b| poles[a][1].total_cmp(&poles[b][1]));
            for (i, q) in poles.iter().enumerate() {
                let label = if Some(i) == top {
                    format!("G = {gain} 1/s")
                } else {
                    String::new()
                };
                p = p.with_marker(
                    Marker::new(q[0], q[1], label)
                        .with_shape(MarkerShape::Square)
                        .with_color(Color::hex(0x1F618D)),
                );
            }
        }
        for &(gain, w) in &self.crossings {
            p = p.with_marker(
                Marker::new(0.0, w, format!("G = {gain:.4} 1/s, ±{w:.3}j"))
                    .with_shape(MarkerShape::Diamond)
                    .with_color(Color::RED),
            );
            p = p.with_marker(
                Marker::new(0.0, -w, "")
                    .with_shape(MarkerShape::Diamond)
                    .with_color(Color::RED),
            );
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_ends_and_bounds_the_count() {
        let b: Vec<[f64; 2]> = (0..1001).map(|i| [-(i as f64), 0.5]).collect();
        let rl = RootLocusPlot::new("t").with_max_points(100);
        let t = rl.thinned(&b);
        assert!(t.len() <= 101, "{}", t.len());
        assert_eq!(t.first(), b.first());
        assert_eq!(t.last(), b.last());
        assert_eq!(RootLocusPlot::new("t").thinned(&b).len(), 1001);
    }

    #[test]
    fn the_slow_window_leaves_out_a_far_pole_and_the_whole_one_holds_it() {
        // Poles at 0, −1, −2 (median 1) and −200: the slow window ignores −200.
        let rl = RootLocusPlot::new("t")
            .with_branch(vec![[-200.0, 0.0], [-250.0, 0.0]])
            .with_open_loop_poles(vec![[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0], [-200.0, 0.0]])
            .with_crossing(3.0, 4.0);
        assert!((rl.half_height(RootLocusView::Slow) - 1.3 * 4.0).abs() < 1e-12);
        assert!((rl.half_height(RootLocusView::Whole) - 1.1 * 250.0).abs() < 1e-9);
    }
}
