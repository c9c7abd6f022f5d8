//! Where the fit starts: the servo's estimate and the arm's (module [`initial`]'s methods and a
//! coarse scan of the cost), taken on the part of the log that holds the motion.
//!
//! ## The motion window
//! A long log is mostly rest: the paper's 1.75 s move in a 600 s log. The starting values are
//! taken on a window of it — from the sample before the command first changes to
//! [`SCAN_MAX`] decimated samples later (at least 20 times the move's length: the move and
//! its free decay) — decimated by a step that keeps at least [`MOTION_POINTS`] samples on the
//! move, and no finer than [`SCAN_SAMPLES`] over the whole log. The model starts at rest, as
//! the rig is before the command first changes, so simulating from there is exact. (Decimating
//! the whole 600 s log to 400 samples, as before, read the move through two samples 1.5 s
//! apart: the scan's highest frequency fell to 0.2 rad/s, and the fit started — and ended —
//! at an arm of 0.0315 Hz with τ_d at its bound.)

use super::initial;
use super::log::{Channel, Log};
use super::model::{self, Active, Physical};
use super::InitialEstimates;
use crate::Error;

/// The most samples the arm scan simulates.
pub const SCAN_MAX: usize = 2000;
/// The decimation of the arm scan on a short log: at most this many samples over the log.
pub const SCAN_SAMPLES: usize = 400;
/// The fewest decimated samples the scan keeps on the move.
pub const MOTION_POINTS: usize = 100;
/// The most samples the spectral estimate of the arm evaluates (the window decimated).
pub const SPECTRUM_SAMPLES: usize = 8000;
/// The frequency ratio between points of the arm scan.
pub const SCAN_RATIO: f64 = 1.05;
/// The damping ratios of the arm scan.
pub const SCAN_ZETAS: [f64; 3] = [0.01, 0.05, 0.2];

/// The motion window: sample indices `[start, end)` and the decimation step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Window {
    pub start: usize,
    pub end: usize,
    pub step: usize,
}

/// The motion window of `log` (module docs).
pub(crate) fn window(log: &Log) -> Window {
    let u = log.command_rad();
    let n = u.len();
    let first = (1..n).find(|&k| u[k] != u[0]).unwrap_or(1);
    let last = (1..n).rev().find(|&k| u[k] != u[k - 1]).unwrap_or(n - 1);
    let start = first - 1;
    let motion = last + 1 - start;
    let step = (motion / MOTION_POINTS).clamp(1, n.div_ceil(SCAN_SAMPLES).max(1));
    let end = (start + SCAN_MAX * step).max(last + 1).min(n);
    Window { start, end, step }
}

/// The starting values and the notes about them.
pub(crate) fn starting_values(
    log: &Log,
    segs: &[(f64, f64)],
    channels: &[Channel],
    active: Active,
    notes: &mut Vec<String>,
) -> Result<(Physical, InitialEstimates), Error> {
    let win = window(log);
    let (a, b) = (win.start, win.end);
    let t = &log.t_s()[a..b];
    let mut start = Physical {
        offset: log
            .channel(Channel::Servo)
            .or(log.channel(Channel::Arm))
            .map_or(log.command_rad()[0], |x| x[0]),
        ..Physical::default()
    };
    let hub = log.channel(Channel::Servo).or(log.channel(Channel::Arm));
    let servo0 = hub.and_then(|x| {
        let shifted: Vec<f64> = x[a..b].iter().map(|v| v - start.offset).collect();
        let s: Vec<(f64, f64)> = segs[a..b - 1]
            .iter()
            .map(|(p, q)| (p - start.offset, q - start.offset))
            .collect();
        initial::servo(t, &s, &shifted)
    });
    match servo0 {
        Some((tau, g)) => {
            start.tau = tau;
            start.gain = g;
        }
        None => notes.push(
            "no hub or tip angle to start the servo's estimate from: started from the paper's servo"
                .into(),
        ),
    }
    let mut arm0 = None;
    if active.arm {
        let d = oscillating_signal(log, segs, start, win)?;
        let u = &log.command_rad()[a..b];
        // The spectrum is evaluated directly at the samples: at most SPECTRUM_SAMPLES of them.
        let every = t.len().div_ceil(SPECTRUM_SAMPLES);
        let pick = |v: &[f64]| v.iter().step_by(every).copied().collect::<Vec<f64>>();
        let spectral = d.and_then(|d| initial::arm(&pick(t), &pick(u), &pick(&d)));
        arm0 = scan_arm(log, channels, start, spectral, win);
        match arm0 {
            Some((w, z)) => {
                start.omega = w;
                start.zeta = z;
            }
            None => notes.push(
                "no oscillation found for the arm's starting values: started from the paper's arm"
                    .into(),
            ),
        }
    }
    let initial = InitialEstimates {
        time_constant_s: start.tau,
        gain_per_s: start.gain,
        omega_a_rad_s: arm0.map(|a| a.0).filter(|_| active.arm),
        damping_ratio: arm0.map(|a| a.1).filter(|_| active.arm),
    };
    Ok((start, initial))
}

/// The signal that oscillates with the arm, over the window: the deflection, arm − servo, the
/// acceleration, or the tip angle against the servo model at its starting values.
fn oscillating_signal(
    log: &Log,
    segs: &[(f64, f64)],
    start: Physical,
    win: Window,
) -> Result<Option<Vec<f64>>, Error> {
    let (a, b) = (win.start, win.end);
    Ok(if let Some(d) = log.channel(Channel::Deflection) {
        Some(d[a..b].to_vec())
    } else if let (Some(x), Some(y)) = (log.channel(Channel::Servo), log.channel(Channel::Arm)) {
        Some(y[a..b].iter().zip(&x[a..b]).map(|(y, x)| y - x).collect())
    } else if let Some(acc) = log.channel(Channel::Accel) {
        Some(acc[a..b].to_vec())
    } else {
        let p = model::predict(
            &log.t_s()[..b],
            &segs[..b - 1],
            &[Channel::Servo],
            start,
            Active {
                arm: false,
                offset: true,
            },
        )?;
        log.channel(Channel::Arm).map(|y| {
            y[a..b]
                .iter()
                .zip(&p.values[0][a..b])
                .map(|(y, x)| y - x)
                .collect()
        })
    })
}

/// The arm's starting values: the spectral estimate (peak and decay, [`initial::arm`]) or the
/// best point of a coarse scan of the output-error cost over `ω_a` (log-spaced, ratio
/// [`SCAN_RATIO`], from two cycles in the window to a tenth of the decimated Nyquist rate) and
/// `ζ_a` in [`SCAN_ZETAS`], whichever fits better — the spectrum alone is misled when the
/// command was designed not to excite the mode (the corrections) and the deflection is mostly
/// quasi-static. The scan runs on the motion window, decimated, read linearly, with the servo at
/// its starting values.
fn scan_arm(
    log: &Log,
    channels: &[Channel],
    start: Physical,
    spectral: Option<(f64, f64)>,
    win: Window,
) -> Option<(f64, f64)> {
    let t = log.t_s();
    let idx: Vec<usize> = (win.start..win.end).step_by(win.step).collect();
    if idx.len() < 4 {
        return spectral;
    }
    let td: Vec<f64> = idx.iter().map(|&k| t[k]).collect();
    let ud: Vec<f64> = idx.iter().map(|&k| log.command_rad()[k]).collect();
    let segs: Vec<(f64, f64)> = ud
        .windows(2)
        .map(|w| (w[0] - start.offset, w[1] - start.offset))
        .collect();
    let meas: Vec<Vec<f64>> = log
        .channels()
        .iter()
        .map(|(_, v)| idx.iter().map(|&k| v[k]).collect())
        .collect();
    let scale: Vec<f64> = meas
        .iter()
        .map(|v| v.iter().fold(0.0f64, |a, x| a.max(x.abs())))
        .collect();
    let fixed = Active {
        arm: false,
        offset: false,
    };
    let cost = |w: f64, z: f64| -> f64 {
        let phys = Physical {
            omega: w,
            zeta: z,
            ..start
        };
        // The offset is applied by hand: `predict` without the offset active starts at 0.
        match model::predict(&td, &segs, channels, phys, fixed) {
            Ok(p) => channels
                .iter()
                .enumerate()
                .filter(|(c, _)| scale[*c] > 0.0)
                .map(|(c, ch)| {
                    let off = if ch.is_position() { start.offset } else { 0.0 };
                    p.values[c]
                        .iter()
                        .zip(&meas[c])
                        .map(|(a, b)| ((a + off - b) / scale[c]).powi(2))
                        .sum::<f64>()
                })
                .sum(),
            Err(_) => f64::INFINITY,
        }
    };
    let m = td.len();
    let span = td[m - 1] - td[0];
    let (w_lo, w_hi) = (
        2.0 * std::f64::consts::PI * 2.0 / span,
        std::f64::consts::PI / (span / (m - 1) as f64) / 10.0,
    );
    let mut best: Option<(f64, f64, f64)> = spectral.map(|(w, z)| (cost(w, z), w, z));
    let mut w = w_lo;
    while w <= w_hi {
        for z in SCAN_ZETAS {
            let c = cost(w, z);
            if best.is_none_or(|b| c < b.0) {
                best = Some((c, w, z));
            }
        }
        w *= SCAN_RATIO;
    }
    best.filter(|b| b.0.is_finite()).map(|b| (b.1, b.2))
}
