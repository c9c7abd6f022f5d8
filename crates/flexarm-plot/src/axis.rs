//! Axis scales, automatic ranges, tick placement and tick-label formatting.

use crate::error::PlotError;

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear axis.
    #[default]
    Linear,
    /// Base-10 logarithmic axis. Non-positive samples are skipped (they
    /// leave a gap in the curve); explicit limits must be positive.
    Log,
}

impl Scale {
    /// Data value → axis ("transformed") space, `None` if not drawable.
    pub(crate) fn fwd(self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        match self {
            Scale::Linear => Some(v),
            Scale::Log => (v > 0.0).then(|| v.log10()),
        }
    }

    /// Axis space → data value.
    pub(crate) fn inv(self, t: f64) -> f64 {
        match self {
            Scale::Linear => t,
            Scale::Log => 10f64.powf(t),
        }
    }
}

/// Validate an explicit range and convert it to axis space.
pub(crate) fn explicit_range(
    scale: Scale,
    r: (f64, f64),
    axis: &str,
) -> Result<(f64, f64), PlotError> {
    let bad = |reason: &str| PlotError::InvalidRange {
        axis: axis.to_string(),
        reason: reason.to_string(),
    };
    if !(r.0.is_finite() && r.1.is_finite()) {
        return Err(bad("limits must be finite"));
    }
    if r.0 >= r.1 {
        return Err(bad("lower limit must be below upper limit"));
    }
    if scale == Scale::Log && r.0 <= 0.0 {
        return Err(bad("limits of a logarithmic axis must be positive"));
    }
    Ok((scale.fwd(r.0).unwrap_or(0.0), scale.fwd(r.1).unwrap_or(0.0)))
}

/// Extend `[lo, hi]` (axis space) by `frac` of its span on each side and
/// widen a degenerate range.
pub(crate) fn pad_range(scale: Scale, lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (lo, hi);
    if hi - lo <= f64::EPSILON * (lo.abs() + hi.abs()).max(1e-300) {
        let d = match scale {
            Scale::Log => 0.5,
            Scale::Linear => {
                if lo == 0.0 {
                    1.0
                } else {
                    0.1 * lo.abs()
                }
            }
        };
        lo -= d;
        hi += d;
    }
    let span = hi - lo;
    (lo - frac * span, hi + frac * span)
}

/// One tick on an axis, in axis space.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub t: f64,
    pub label: Option<String>,
    pub major: bool,
}

/// Compute ticks for an axis spanning `[lo, hi]` (axis space) over `px`
/// pixels, aiming at labels at least `spacing` pixels apart.
pub(crate) fn ticks(
    scale: Scale,
    lo: f64,
    hi: f64,
    px: f64,
    spacing: f64,
    step: Option<f64>,
) -> Vec<Tick> {
    let target = (px / spacing).clamp(2.0, 12.0);
    match scale {
        Scale::Linear => linear_ticks(lo, hi, target, step),
        Scale::Log => log_ticks(lo, hi, px, spacing, target),
    }
}

fn nice_step(raw: f64) -> f64 {
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    let m = raw / base;
    let nice = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 2.5 {
        2.5
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

fn linear_ticks(lo: f64, hi: f64, target: f64, step: Option<f64>) -> Vec<Tick> {
    let span = hi - lo;
    let mut step = match step {
        Some(s) if s > 0.0 && s.is_finite() => s,
        _ => nice_step(span / target),
    };
    // Never produce an absurd number of ticks, even with a tiny fixed step.
    if span / step > 50.0 {
        step = nice_step(span / target);
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let values: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let labels = format_linear(&values, step);
    values
        .into_iter()
        .zip(labels)
        .map(|(t, l)| Tick {
            t,
            label: Some(l),
            major: true,
        })
        .collect()
}

fn log_ticks(lo: f64, hi: f64, px: f64, spacing: f64, target: f64) -> Vec<Tick> {
    let decades = hi - lo;
    let px_per_decade = px / decades.max(1e-9);
    if decades < 0.7 {
        // Less than a decade: linear ticks in value space.
        let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
        return linear_ticks(a, b, target, None)
            .into_iter()
            .filter(|t| t.t > 0.0)
            .map(|mut t| {
                t.t = t.t.log10();
                t
            })
            .collect();
    }
    let d0 = lo.floor() as i32;
    let d1 = hi.ceil() as i32;
    // Label every `every`-th decade so labels don't collide.
    let every = ((spacing / px_per_decade).ceil() as i32).max(1);
    let label_125 = decades < 1.8 && px_per_decade > 2.5 * spacing;
    let labelled_decades: Vec<i32> = (d0..=d1)
        .filter(|d| {
            d.rem_euclid(every) == 0 && (*d as f64) >= lo - 1e-9 && (*d as f64) <= hi + 1e-9
        })
        .collect();
    let plain = labelled_decades.iter().all(|d| (-3..=4).contains(d));
    let mut out = Vec::new();
    for d in d0..=d1 {
        for m in 1..=9 {
            let t = d as f64 + (m as f64).log10();
            if t < lo - 1e-9 || t > hi + 1e-9 {
                continue;
            }
            if m == 1 {
                let label = (d.rem_euclid(every) == 0).then(|| {
                    if plain {
                        format_plain(10f64.powi(d))
                    } else {
                        format_pow10(d)
                    }
                });
                out.push(Tick {
                    t,
                    label,
                    major: true,
                });
            } else if every == 1 && px_per_decade > 25.0 {
                let label = (label_125 && (m == 2 || m == 5))
                    .then(|| format_plain(m as f64 * 10f64.powi(d)));
                out.push(Tick {
                    t,
                    label,
                    major: false,
                });
            }
        }
    }
    // Very narrow multi-decade spans with no decade inside: fall back.
    if out.iter().filter(|t| t.label.is_some()).count() < 2 {
        for t in out.iter_mut() {
            if t.label.is_none() {
                t.label = Some(format_plain(10f64.powf(t.t)));
            }
        }
        // Thin them so they don't collide.
        let min_dt = spacing / px_per_decade;
        let mut last = f64::NEG_INFINITY;
        for t in out.iter_mut() {
            if t.t - last < min_dt {
                t.label = None;
            } else {
                last = t.t;
            }
        }
    }
    out
}

/// Replace ASCII minus with the typographic minus sign.
fn minus(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) => format!("\u{2212}{rest}"),
        None => s,
    }
}

/// Format a set of equally spaced linear tick values consistently.
pub(crate) fn format_linear(values: &[f64], step: f64) -> Vec<String> {
    let amax = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = amax >= 1e6 || (amax > 0.0 && amax < 1e-3);
    values
        .iter()
        .map(|&v| {
            let v = if (v / step).abs() < 1e-9 { 0.0 } else { v };
            if sci {
                format_sci(v, step)
            } else {
                let dec = decimals_for(step);
                minus(format!("{:.*}", dec, v))
            }
        })
        .collect()
}

/// Number of decimals needed to show multiples of `step` exactly.
fn decimals_for(step: f64) -> usize {
    for d in 0..10 {
        let s = step * 10f64.powi(d as i32);
        if (s - s.round()).abs() < 1e-6 * s.abs().max(1.0) {
            return d;
        }
    }
    10
}

fn format_sci(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let e = v.abs().log10().floor() as i32;
    let mant = v / 10f64.powi(e);
    let dec = decimals_for(step / 10f64.powi(e)).min(4);
    minus(format!("{:.*}×10{}", dec, mant, superscript(e)))
}

/// Shortest plain rendering of a value (trailing zeros trimmed).
pub(crate) fn format_plain(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-4..1e7).contains(&a) {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        let ms = trim(format!("{:.3}", m));
        return if ms == "1" {
            format_pow10(e)
        } else {
            minus(format!("{ms}×10{}", superscript(e)))
        };
    }
    let sig = 4i32;
    let dec = (sig - 1 - a.log10().floor() as i32).max(0) as usize;
    minus(trim(format!("{:.*}", dec, v)))
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `10` followed by a superscript exponent, e.g. `10⁻³`.
pub(crate) fn format_pow10(e: i32) -> String {
    format!("10{}", superscript(e))
}

fn superscript(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(SUP[c as usize - '0' as usize]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &[Tick]) -> Vec<String> {
        t.iter().filter_map(|t| t.label.clone()).collect()
    }

    #[test]
    fn linear_nice() {
        let t = ticks(Scale::Linear, 0.0, 50.0, 600.0, 80.0, None);
        assert_eq!(labels(&t), ["0", "10", "20", "30", "40", "50"]);
        let t = ticks(Scale::Linear, -1.0, 1.0, 400.0, 80.0, None);
        assert_eq!(
            labels(&t),
            ["\u{2212}1.0", "\u{2212}0.5", "0.0", "0.5", "1.0"]
        );
        let t = ticks(Scale::Linear, -200.0, 0.0, 400.0, 60.0, Some(45.0));
        assert_eq!(t.len(), 5);
    }

    #[test]
    fn log_decades() {
        let t = ticks(Scale::Log, -1.0, 4.0, 1000.0, 80.0, None);
        assert_eq!(labels(&t), ["0.1", "1", "10", "100", "1000", "10000"]);
        let t = ticks(Scale::Log, -8.0, 2.0, 1000.0, 80.0, None);
        assert!(labels(&t).contains(&"10⁻⁸".to_string()));
    }

    #[test]
    fn plain_format() {
        assert_eq!(format_plain(0.5), "0.5");
        assert_eq!(format_plain(2000.0), "2000");
        assert_eq!(format_plain(-0.0025), "\u{2212}0.0025");
        assert_eq!(format_plain(1e-6), "10⁻⁶");
    }
}
