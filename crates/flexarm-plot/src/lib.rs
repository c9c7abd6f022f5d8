//! # flexarm-plot
//!
//! Rendering of flexarm results to **SVG** and **PNG**: plain result structs
//! in, image bytes out. This crate does no numerics and does not depend on the
//! `flexarm` library crate; it defines its own small data structs (series of
//! `(x, y)` samples, Bode curves, Nyquist curves, heat-map grids) and the CLI
//! converts library results into them.
//!
//! ## Plot types
//!
//! * [`LinePlot`] — one panel of curves (time responses, metric-vs-parameter
//!   sweeps), with linear or logarithmic axes, reference lines, shaded bands,
//!   labelled point markers and a legend that avoids the data.
//! * [`Figure`] — several [`LinePlot`] panels in a grid under one title, with
//!   the plot areas of a column aligned.
//! * [`BodePlot`] — magnitude (log–log, as a ratio or in dB) over phase
//!   (semilog, degrees, drawn unwrapped exactly as given) versus frequency in
//!   rad/s, with crossover markers and the `|L| = 1` / `−180°` lines.
//! * [`NyquistPlot`] — curves in the complex plane with the critical point
//!   `−1`, the unit circle, arrows in the direction of increasing ω, an
//!   optional mirror image for negative frequencies, equal aspect ratio and
//!   explicit (clipping) limits, e.g. a zoom around `−1`.
//! * [`Heatmap`] — a `z[iy][ix]` grid over (optionally logarithmic) `x`/`y`
//!   axes with a colour bar; NaN cells get a distinct "no data" colour.
//!
//! Every plot type has `to_svg() -> Result<String, PlotError>` and
//! `to_png() -> Result<Vec<u8>, PlotError>`; nothing is written to disk, the
//! caller decides where (and how atomically) to store the bytes.
//!
//! ## Data policy
//!
//! * Empty series and mismatched `x`/`y` lengths are errors
//!   ([`PlotError::EmptyData`], [`PlotError::LengthMismatch`]).
//! * Non-finite samples (NaN, ±∞) are **skipped**; the curve is broken at
//!   that point (a gap), it is not joined across.
//! * On a logarithmic axis, samples `<= 0` are likewise skipped (gap).
//! * If after skipping nothing drawable remains in the whole plot, rendering
//!   fails with [`PlotError::NoDrawableData`].
//! * Curves are clipped to the axis limits, so explicit limits can be used to
//!   zoom into a part of a very large curve.
//!
//! ## Fonts
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary (crate
//! `dejavu`), registered with plotters' `ab_glyph` font backend on first use,
//! so PNG output works on machines without any system fonts. SVG output
//! names the `sans-serif` family and leaves font rendering to the viewer.
//!
//! ## Example
//!
//! ```
//! use flexarm_plot::{LinePlot, Series, RefLine};
//!
//! let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
//! let y: Vec<f64> = t.iter().map(|t| 45.0 * (1.0 - (-5.0 * t).exp())).collect();
//! let plot = LinePlot::new("Step response", "time [s]", "angle [deg]")
//!     .with_series(Series::new("arm", t, y))
//!     .with_h_line(RefLine::new(45.0).with_label("target 45°"));
//! let svg = plot.to_svg().unwrap();
//! assert!(svg.contains("Step response"));
//! let png = plot.to_png().unwrap();
//! assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
//! ```

mod axis;
mod bode;
mod color;
mod draw;
mod error;
mod figure;
mod heatmap;
mod line;
mod nyquist;
mod output;
mod style;

pub use axis::Scale;
pub use bode::{BodeCurve, BodeMarker, BodePlot, MagnitudeUnit};
pub use color::{Color, ColorMap, PALETTE};
pub use error::PlotError;
pub use figure::Figure;
pub use heatmap::Heatmap;
pub use line::{Band, LinePlot, Series};
pub use nyquist::{NyquistCurve, NyquistPlot};
pub use style::{LegendPosition, LineStyle, Marker, MarkerShape, RefLine};

/// Default image width in pixels for single-panel plots.
pub const DEFAULT_WIDTH: u32 = 1200;
/// Default image height in pixels for single-panel plots.
pub const DEFAULT_HEIGHT: u32 = 750;

#[cfg(test)]
mod module_graph {
    //! The crate's top-level modules must not import each other in a cycle. The graph is read
    //! from the source: every `crate::X` path (including `use crate::{X, Y::…}` groups) in a
    //! file under `src/` is an edge from the file's top-level module (`a.rs` and `a/…` are one
    //! node `a`) to `X`, if `X` is a top-level module. `lib.rs` is the root and not a node.
    //! A module naming itself through `crate::` counts too, so that no reading of "cycle"
    //! can fail.

    use std::collections::{BTreeMap, BTreeSet};
    use std::path::Path;

    type Graph = BTreeMap<String, BTreeSet<String>>;

    fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }

    fn ident(s: &str) -> &str {
        let end = s
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(s.len());
        &s[..end]
    }

    /// The names a `crate::` path starts with: one, or each of a `{…}` group.
    fn heads(after: &str) -> Vec<&str> {
        let Some(group) = after.strip_prefix('{') else {
            return vec![ident(after)];
        };
        let (mut depth, mut start, mut out) = (0usize, 0usize, Vec::new());
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    out.push(ident(group[start..].trim_start()));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    out.push(ident(group[start..].trim_start()));
                    start = i + 1;
                }
                _ => {}
            }
        }
        out
    }

    fn graph() -> Graph {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut all = Vec::new();
        files(&src, &mut all);
        let node = |p: &Path| -> Option<String> {
            let rel = p.strip_prefix(&src).unwrap();
            let first = rel.components().next()?.as_os_str().to_str()?.to_string();
            if rel.components().count() == 1 {
                let stem = first.strip_suffix(".rs")?.to_string();
                (stem != "lib").then_some(stem)
            } else {
                Some(first)
            }
        };
        let nodes: BTreeSet<String> = all.iter().filter_map(|p| node(p)).collect();
        let mut g: Graph = nodes.iter().map(|n| (n.clone(), BTreeSet::new())).collect();
        for p in &all {
            let Some(from) = node(p) else { continue };
            let text = std::fs::read_to_string(p).unwrap();
            for (i, _) in text.match_indices("crate::") {
                for to in heads(&text[i + "crate::".len()..]) {
                    if nodes.contains(to) {
                        g.get_mut(&from).unwrap().insert(to.to_string());
                    }
                }
            }
        }
        g
    }

    /// A cycle as a path `a → … → a`, if there is one.
    fn cycle(g: &Graph) -> Option<Vec<String>> {
        fn visit(
            g: &Graph,
            n: &str,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
        ) -> Option<Vec<String>> {
            state.insert(n.to_string(), 1);
            path.push(n.to_string());
            for m in &g[n] {
                match state.get(m.as_str()).copied().unwrap_or(0) {
                    1 => {
                        let at = path.iter().position(|x| x == m).unwrap();
                        let mut c = path[at..].to_vec();
                        c.push(m.clone());
                        return Some(c);
                    }
                    0 => {
                        if let Some(c) = visit(g, m, state, path) {
                            return Some(c);
                        }
                    }
                    _ => {}
                }
            }
            path.pop();
            state.insert(n.to_string(), 2);
            None
        }
        let mut state = BTreeMap::new();
        for n in g.keys() {
            if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
                if let Some(c) = visit(g, n, &mut state, &mut Vec::new()) {
                    return Some(c);
                }
            }
        }
        None
    }

    #[test]
    fn the_reader_sees_groups_and_nested_modules() {
        assert_eq!(heads("axis::{self, Scale};"), ["axis"]);
        assert_eq!(
            heads("{axis::Scale, color::{Color, palette}, error};"),
            ["axis", "color", "error"]
        );
        let g = graph();
        assert!(g.contains_key("draw") && !g.contains_key("lib"));
        assert!(g["line"].contains("draw") && g["draw"].contains("style"));
        // The search finds the cycle the crate had (draw → line → draw).
        let mut old: Graph = g.keys().map(|k| (k.clone(), BTreeSet::new())).collect();
        old.get_mut("draw").unwrap().insert("line".into());
        old.get_mut("line").unwrap().insert("draw".into());
        assert_eq!(cycle(&old).unwrap().len(), 3);
    }

    #[test]
    fn top_level_modules_form_no_cycle() {
        let g = graph();
        assert_eq!(cycle(&g), None, "module graph: {g:?}");
    }
}
