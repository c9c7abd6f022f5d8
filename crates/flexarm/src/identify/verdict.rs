//! Identified or refused: the checks before the fit (a log that cannot determine the model)
//! and after it (a parameter the fit did not determine, a fit the model does not explain).
//! docs/identification.md, "Identified or refused", lists them with their thresholds.

use super::log::{Channel, Log};
use crate::error::Number;
use crate::limits::{Range, GAIN_PER_S, STIFFNESS_N_PER_M, TIME_CONSTANT_S};
use crate::Error;

/// A step more than this many times the log's median step is a gap: the command over it is
/// unknown.
pub const GAP_FACTOR: f64 = 100.0;
/// A parameter whose 95 % interval spans more than this factor (`e^{2·1.96σ}`) is not
/// identified.
pub const MAX_INTERVAL_FACTOR: f64 = 4.0;
/// A parameter within this distance of a bound in `ln` (1 %) is at the bound.
pub const BOUND_MARGIN: f64 = 0.01;
/// A channel's residual whose lag-one autocorrelation exceeds this is mostly model error:
/// the correlated part is then at least `√(0.9/0.1) = 3` times the white noise the log shows.
pub const MAX_RESIDUAL_CORRELATION: f64 = 0.9;
/// Residuals below this fraction of the channel's range are rounding, whatever their shape.
pub const ROUNDING_FRACTION: f64 = 1e-7;
/// A channel whose residual RMS exceeds this fraction of its standard deviation about its mean
/// is not explained by the model (the model explains less than 75 % of its variance).
pub const MAX_UNEXPLAINED: f64 = 0.5;

/// Checks that the log can determine the model at all; `Error::Log` at the row, or
/// `Error::NotIdentified`.
pub(crate) fn check_log(log: &Log) -> Result<(), Error> {
    let t = log.t_s();
    let n = t.len();
    let span = t[n - 1] - t[0];
    let (k_max, h_max) = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .enumerate()
        .fold((0, 0.0f64), |b, (k, h)| if h > b.1 { (k, h) } else { b });
    let h_med = median_step(t);
    let time_unit = "t_s must be in seconds";
    if span < TIME_CONSTANT_S.min || h_med > TIME_CONSTANT_S.max {
        return Err(Error::NotIdentified {
            reasons: vec![format!(
                "the log spans {} s with a median step of {} s: the model's time constants are \
                 {} s to {} s, and a log shorter than the shortest or sampled more coarsely than \
                 the longest determines none of them ({time_unit})",
                Number(round3(span)),
                Number(round3(h_med)),
                Number(TIME_CONSTANT_S.min),
                Number(TIME_CONSTANT_S.max),
            )],
        });
    }
    if h_max > GAP_FACTOR * h_med {
        let row = log.row(k_max + 1).unwrap_or(k_max + 3);
        return Err(Error::Log {
            row,
            column: 1,
            column_name: Some("t_s".into()),
            reason: format!(
                "a gap of {} s after {} s (row {}), more than {GAP_FACTOR} times the log's median \
                 step of {} s: the command over the gap is unknown; identify the part before or \
                 after it (split the log there)",
                Number(round3(h_max)),
                Number(round3(t[k_max])),
                log.row(k_max).unwrap_or(row - 1),
                Number(round3(h_med))
            ),
        });
    }
    for (c, v) in log.channels() {
        if v.iter().all(|&x| x == v[0]) {
            return Err(Error::NotIdentified {
                reasons: vec![format!(
                    "`{}` never changes (rows {} to {}) while the command moves: a channel that \
                     does not respond determines nothing; check that the sensor is connected and \
                     the log is of this run, or leave the column out",
                    c.column_name(),
                    log.row(0).unwrap_or(2),
                    log.row(n - 1).unwrap_or(n + 1)
                )],
            });
        }
    }
    Ok(())
}

/// The median of the log's steps (s).
pub(crate) fn median_step(t: &[f64]) -> f64 {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    *steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

/// Why a log sampled more coarsely than the fitted servo's time constant does not identify it:
/// the command between samples — read as the hold says, not measured — then decides the fit.
pub(crate) fn sampling(t: &[f64], tau: f64) -> Option<String> {
    let h = median_step(t);
    (h > tau).then(|| {
        format!(
            "the log's median step ({} s) is longer than the fitted servo time constant ({} s): \
             the command between samples, read as --command-hold says and not measured, decides \
             the fit; log at least every {} s",
            Number(round3(h)),
            Number(round3(tau)),
            Number(round3(tau))
        )
    })
}

/// What each parameter's verdict says, for the messages.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ParamInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub range: Range,
    pub advice: &'static str,
}

/// The dynamic parameters in θ's order.
pub(crate) fn params() -> [ParamInfo; 4] {
    let w_range = Range::new(STIFFNESS_N_PER_M.min.sqrt(), STIFFNESS_N_PER_M.max.sqrt());
    [
        ParamInfo {
            name: "time_constant_s",
            unit: " s",
            range: TIME_CONSTANT_S,
            advice: "record a faster move (sharper corners: a ramp or a step put energy near \
                     1/τ_d), log finer, or add the tip accelerometer (accel_deg_s2)",
        },
        ParamInfo {
            name: "gain_per_s",
            unit: " 1/s",
            range: GAIN_PER_S,
            advice: "record a longer or larger move with a hub or tip angle",
        },
        ParamInfo {
            name: "omega_a_rad_s",
            unit: " rad/s",
            range: w_range,
            advice: "record a longer log (several periods of the free decay after the move) \
                     with the deflection or the accelerometer",
        },
        ParamInfo {
            name: "damping_ratio",
            unit: "",
            range: Range::new(0.0, crate::limits::DAMPING_RATIO.max),
            advice: "record a longer free decay after the move, or a move that excites the arm \
                     (no correction), with the deflection or the accelerometer",
        },
    ]
}

/// Why the fitted parameter `i` (value `value`, `ln`-space standard deviation `sd`, started
/// at `start`) is not identified, if it is not.
pub(crate) fn parameter(i: usize, value: f64, start: f64, sd: Option<f64>) -> Option<String> {
    let p = params()[i];
    let say = |why: String| Some(format!("{} {why}: {}", p.name, p.advice));
    let Some(sd) = sd.filter(|s| s.is_finite()) else {
        return say(format!(
            "= {}{} has an unbounded interval (the fit's covariance is singular or not finite): \
             the log does not determine it",
            Number(round3(value)),
            p.unit
        ));
    };
    for bound in [p.range.min, p.range.max] {
        if bound > 0.0 && (value / bound).ln().abs() < BOUND_MARGIN {
            return say(format!(
                "= {}{} lies at its bound {}{}: the fit ran into the model's limit instead of \
                 a minimum",
                Number(round3(value)),
                p.unit,
                Number(bound),
                p.unit
            ));
        }
    }
    if (value / start).ln().abs() <= 1e-12 {
        return say(format!(
            "= {}{} is its starting value: the log does not move it",
            Number(round3(value)),
            p.unit
        ));
    }
    let factor = (2.0 * super::Z95 * sd).exp();
    if factor > MAX_INTERVAL_FACTOR {
        let width = if factor.is_finite() {
            format!("spans a factor {}", Number(round3(factor)))
        } else {
            "is unbounded (its factor overflows)".to_string()
        };
        return say(format!(
            "= {}{} is barely determined: its 95 % interval {width} (more than a factor \
             {MAX_INTERVAL_FACTOR})",
            Number(round3(value)),
            p.unit,
        ));
    }
    None
}

/// `x` to three significant digits, for messages.
pub(crate) fn round3(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    let e = 10f64.powi(2 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}

/// Why channel `c`'s fit shows the model does not explain the log, if it does: its residual
/// (measured − fitted) is far above the white noise the log shows, or the model leaves most of
/// the channel's variation unexplained.
pub(crate) fn channel(c: Channel, measured: &[f64], fitted: &[f64]) -> Option<String> {
    let n = measured.len() as f64;
    let e: Vec<f64> = measured.iter().zip(fitted).map(|(m, f)| m - f).collect();
    let ss: f64 = e.iter().map(|x| x * x).sum();
    let rms = (ss / n).sqrt();
    let mean = measured.iter().sum::<f64>() / n;
    let sd = (measured.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let (lo, hi) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let unit = if c == Channel::Accel {
        "deg/s²"
    } else {
        "deg"
    };
    let deg = |x: f64| Number(round3(x * crate::DEG_PER_RAD));
    if rms <= ROUNDING_FRACTION * (hi - lo) {
        return None;
    }
    if rms > MAX_UNEXPLAINED * sd {
        return Some(format!(
            "the model leaves most of `{}` unexplained (residual RMS {} {unit} against a \
             variation of {} {unit}): the channel does not follow the command as the model \
             says (noise only, a wrong column, a sensor not connected)",
            c.column_name(),
            deg(rms),
            deg(sd)
        ));
    }
    let lag: f64 = e.windows(2).map(|w| w[0] * w[1]).sum();
    let rho = lag / ss;
    if rho > MAX_RESIDUAL_CORRELATION {
        let white = rms * (1.0 - rho).max(0.0).sqrt();
        return Some(format!(
            "`{}`'s residual (RMS {} {unit}) is mostly model error, about {} times the white \
             noise the log shows ({} {unit}; residual lag-one correlation {}): the model does \
             not explain the log (backlash, friction, a second mode, a mis-read command — try \
             another --command-hold), so its intervals would not hold",
            c.column_name(),
            deg(rms),
            Number(round3((rho / (1.0 - rho).max(1e-300)).sqrt())),
            deg(white),
            Number(round3(rho))
        ));
    }
    None
}

/// The variance inflation `(1 + ρ)/(1 − ρ)` (at least 1) of a residual `measured − fitted`
/// whose lag-one autocorrelation is ρ: an AR(1) residual of N samples carries as much as
/// `N (1 − ρ)/(1 + ρ)` independent ones.
pub(crate) fn ar1_inflation(measured: &[f64], fitted: &[f64]) -> f64 {
    let e: Vec<f64> = measured.iter().zip(fitted).map(|(m, f)| m - f).collect();
    let ss: f64 = e.iter().map(|x| x * x).sum();
    if ss <= 0.0 {
        return 1.0;
    }
    let rho = (e.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss).clamp(0.0, 1.0 - 1e-15);
    (1.0 + rho) / (1.0 - rho)
}
