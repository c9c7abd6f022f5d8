//! System identification from a measured log: the servo's τ_d and G and the arm's ω_a and ζ_a
//! of the paper's model, fitted by output error (docs/identification.md).
//!
//! ```text
//! Log (t, command, channels) ──initial──► θ₀ (no guess: integrals, spectrum, envelope)
//!        │                                 │
//!        └──model::segments (the Hold)──► model::predict (exact, with sensitivities)
//!                                          │
//!                     lm::minimise (weighted residuals, 2 passes) ──► Identification
//! ```
//!
//! 1. The model is the servo-position arrangement (Eq. 11, [`Apparatus::servo_loop_matrices`]),
//!    started at rest at `p`, driven by the logged command read between samples as the
//!    [`Hold`] says, simulated exactly by the matrix exponential; every channel present is an
//!    output (`x`, `y`, `y − x`, `ÿ`).
//! 2. The residuals of channel `c` are weighted by `1/σ_c`: first `σ_c` = the channel's range,
//!    then, refitting from that minimum, `σ_c` = its RMS residual (the maximum-likelihood
//!    weights for white noise of unknown level per channel).
//! 3. [`lm`]: Levenberg–Marquardt in `θ = [ln τ_d, ln G, ln ω_a, ln ζ_a, p]`, the Jacobian by
//!    exact sensitivity simulation ([`model`]), no finite differences.
//! 4. Covariance `C = s² (JᵀJ)⁻¹`, `s²` the weighted residual variance `‖r‖²/(N − n_θ)`; the
//!    95 % interval of a parameter `q = e^{θ_i}` is `[q e^{−1.96 σ_i}, q e^{1.96 σ_i}]`
//!    (`σ_i = √C_ii`), symmetric in the logarithm.
//!
//! Parameters no channel determines — the arm's from a log of the hub angle alone — are
//! `None`, not invented.
//!
//! [`Apparatus::servo_loop_matrices`]: crate::plant::Apparatus::servo_loop_matrices

mod initial;
mod lm;
mod log;
mod model;

pub use initial::{half_power_bandwidth, log_decrement, ModalEstimate};
pub use lm::Termination;
pub use log::{Channel, Log, COMMAND_COLUMNS, MIN_SAMPLES};
pub use model::Hold;

use crate::Error;
use model::{Active, Physical};
use nalgebra::{DMatrix, DVector};

/// The two-sided 95 % quantile of the normal distribution.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Options of [`identify`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// How the command is read between samples.
    pub hold: Hold,
    /// The iteration limit of each Levenberg–Marquardt pass.
    pub max_iterations: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            hold: Hold::Auto,
            max_iterations: 200,
        }
    }
}

/// A fitted parameter with its 95 % confidence interval (`None` where the covariance is
/// singular).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// `[low, high]` (method in the module docs).
    pub ci95: Option<[f64; 2]>,
}

/// The log `log` with the tip accelerometer's channel added: `ÿ` of the servo-position model
/// for `plant` (at rest at 0), driven by the log's command read as `hold` says — the exact
/// prediction the fit makes, so for flexarm's own response.csv read with [`Hold::Auto`] the
/// accelerometer a rig on that plant would record — with seeded Gaussian noise of standard
/// deviation `noise_fraction` times its largest magnitude (stream `4·seed + 3`, beside
/// [`Log::synthetic`]'s three). For accuracy studies: what an accelerometer adds.
///
/// # Errors
/// Those of the plant's model ([`Error::NonFinite`] when a matrix exponential overflows).
pub fn with_synthetic_acceleration(
    log: &Log,
    plant: &crate::plant::Apparatus,
    hold: Hold,
    noise_fraction: f64,
    seed: u64,
) -> Result<Log, Error> {
    let (segs, _) = model::segments(log, hold);
    let phys = Physical {
        tau: plant.servo.time_constant_s(),
        gain: plant.servo.gain_per_s(),
        omega: plant.arm.omega_a_rad_s(),
        zeta: plant.arm.damping_ratio(),
        offset: 0.0,
    };
    let active = Active {
        arm: true,
        offset: false,
    };
    let pred = model::predict(log.t_s(), &segs, &[Channel::Accel], phys, active)?;
    let mut accel = pred.values[0].clone();
    let peak = accel.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let mut g = crate::sampled::GaussianNoise::new(
        seed.wrapping_mul(4).wrapping_add(3),
        noise_fraction * peak,
    );
    for x in accel.iter_mut() {
        *x += g.sample();
    }
    let mut channels = log.channels().to_vec();
    channels.push((Channel::Accel, accel));
    Log::new(log.t_s().to_vec(), log.command_rad().to_vec(), channels)
}

/// Starting values of the fit (module [`initial`]'s methods).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialEstimates {
    /// τ_d (s).
    pub time_constant_s: f64,
    /// G (1/s).
    pub gain_per_s: f64,
    /// ω_a (rad/s), when a channel sees the arm.
    pub omega_a_rad_s: Option<f64>,
    /// ζ_a, when a channel sees the arm.
    pub damping_ratio: Option<f64>,
}

/// The result of [`identify`].
#[derive(Clone, Debug)]
pub struct Identification {
    /// τ_d (s).
    pub time_constant_s: Estimate,
    /// G (1/s).
    pub gain_per_s: Estimate,
    /// ω_a (rad/s); `None` when no channel sees the arm.
    pub omega_a_rad_s: Option<Estimate>,
    /// ζ_a; `None` when no channel sees the arm.
    pub damping_ratio: Option<Estimate>,
    /// The position the rig rests at when the log starts (rad): fitted when a channel is an
    /// absolute position, else the first command.
    pub rest_position_rad: f64,
    /// The hold used.
    pub hold: Hold,
    /// Intervals the [`Hold::Auto`] read as a jump: the times of the samples that show them (s).
    pub jumps_at_s: Vec<f64>,
    /// Samples in the log.
    pub samples: usize,
    /// The channels fitted, with the model at the samples and the RMS residual (rad, or
    /// rad/s² for [`Channel::Accel`]).
    pub channels: Vec<ChannelFit>,
    /// Where the fit started.
    pub initial: InitialEstimates,
    /// Iterations of the two passes.
    pub iterations: [usize; 2],
    /// Why the final pass stopped.
    pub termination: Termination,
    /// Remarks for the user (what was ignored, what could not be determined).
    pub notes: Vec<String>,
}

/// One channel's fit.
#[derive(Clone, Debug)]
pub struct ChannelFit {
    /// The channel.
    pub channel: Channel,
    /// The model at the samples (rad or rad/s²).
    pub fitted: Vec<f64>,
    /// RMS of measured − fitted.
    pub rms_residual: f64,
}

/// Identifies the servo and arm of the paper's model from a log (module docs).
///
/// ```
/// use flexarm::identify::{identify, Channel, Log, Options};
/// // The paper's Fig. 4, simulated exactly, logged as the hub and tip angles.
/// let s = flexarm::scenario::Scenario::paper_default();
/// let r = flexarm::run::simulate(&s).unwrap().into_response();
/// let log = Log::new(
///     r.t_s().to_vec(),
///     r.corrected_command_rad().to_vec(),
///     vec![(Channel::Servo, r.servo_rad().to_vec()), (Channel::Arm, r.arm_rad().to_vec())],
/// ).unwrap();
/// let id = identify(&log, Options::default()).unwrap();
/// assert!((id.gain_per_s.value / 3.4 - 1.0).abs() < 1e-4);
/// let w = id.omega_a_rad_s.unwrap().value;
/// assert!((w / s.plant().arm.omega_a_rad_s() - 1.0).abs() < 1e-4);
/// ```
///
/// # Errors
/// [`Error::NonFinite`] or [`Error::InvalidParameter`] when the model cannot be simulated at
/// the starting values (a log whose time scale puts the rates beyond the plant's limits).
pub fn identify(log: &Log, options: Options) -> Result<Identification, Error> {
    let (segs, jumps) = model::segments(log, options.hold);
    let t = log.t_s();
    let n = t.len();
    let channels: Vec<Channel> = log.channels().iter().map(|(c, _)| *c).collect();
    let active = Active {
        arm: channels.iter().any(|c| c.sees_arm()),
        offset: channels.iter().any(|c| c.is_position()),
    };
    let mut notes = Vec::new();
    if !log.ignored_columns().is_empty() {
        notes.push(format!(
            "columns ignored: {}",
            log.ignored_columns().join(", ")
        ));
    }
    notes.push(format!("command read from `{}`", log.command_column()));
    if !active.arm {
        notes.push(
            "the arm's natural frequency and damping are undetermined: no channel sees the arm \
             (give arm_deg, deflection_deg or accel_deg_s2)"
                .into(),
        );
    }

    // Starting values.
    let mut start = Physical {
        offset: log
            .channel(Channel::Servo)
            .or(log.channel(Channel::Arm))
            .map_or(log.command_rad()[0], |x| x[0]),
        ..Physical::default()
    };
    let hub = log.channel(Channel::Servo).or(log.channel(Channel::Arm));
    let servo0 = hub.and_then(|x| {
        let shifted: Vec<f64> = x.iter().map(|v| v - start.offset).collect();
        let s: Vec<(f64, f64)> = segs
            .iter()
            .map(|(a, b)| (a - start.offset, b - start.offset))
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
        let d: Option<Vec<f64>> = if let Some(d) = log.channel(Channel::Deflection) {
            Some(d.to_vec())
        } else if let (Some(x), Some(y)) = (log.channel(Channel::Servo), log.channel(Channel::Arm))
        {
            Some(y.iter().zip(x).map(|(y, x)| y - x).collect())
        } else if let Some(a) = log.channel(Channel::Accel) {
            Some(a.to_vec())
        } else {
            // Tip angle only: against the servo model at its starting values.
            let p = model::predict(
                t,
                &segs,
                &[Channel::Servo],
                start,
                Active {
                    arm: false,
                    offset: true,
                },
            )?;
            log.channel(Channel::Arm)
                .map(|y| y.iter().zip(&p.values[0]).map(|(y, x)| y - x).collect())
        };
        let spectral = d.and_then(|d| initial::arm(t, log.command_rad(), &d));
        arm0 = scan_arm(log, &channels, start, spectral)?;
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

    // Two weighted passes.
    let measured: Vec<&[f64]> = log.channels().iter().map(|(_, v)| v.as_slice()).collect();
    let ranges: Vec<f64> = measured
        .iter()
        .map(|v| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            (hi - lo).max(1e-12)
        })
        .collect();
    let mut sigma = ranges.clone();
    let mut theta = DVector::from_vec(start.to_theta(active));
    let mut iterations = [0; 2];
    let mut last = None;
    for pass in 0..2 {
        let eval = |th: &DVector<f64>| -> Result<(DVector<f64>, DMatrix<f64>), Error> {
            let phys = start.with_theta(active, th.as_slice());
            let p = model::predict(t, &segs, &channels, phys, active)?;
            let mut r = DVector::zeros(channels.len() * n);
            let mut j = p.jacobian;
            for c in 0..channels.len() {
                let w = 1.0 / sigma[c];
                for k in 0..n {
                    r[c * n + k] = w * (p.values[c][k] - measured[c][k]);
                }
                j.rows_mut(c * n, n).scale_mut(w);
            }
            Ok((r, j))
        };
        let m = lm::minimise(theta.clone(), options.max_iterations, eval)?;
        iterations[pass] = m.iterations;
        theta = m.theta.clone();
        // Re-weight by the RMS residual of each channel (in its own units).
        for c in 0..channels.len() {
            let rms = (m.residuals.rows(c * n, n).norm_squared() / n as f64).sqrt() * sigma[c];
            sigma[c] = rms.max(1e-10 * ranges[c]);
        }
        last = Some(m);
    }
    let m = last.expect("two passes ran");
    let phys = start.with_theta(active, theta.as_slice());
    let pred = model::predict(t, &segs, &channels, phys, active)?;

    // Covariance of θ.
    let np = active.count();
    let dof = (channels.len() * n).saturating_sub(np).max(1) as f64;
    let s2 = m.residuals.norm_squared() / dof;
    let jtj = m.jacobian.transpose() * &m.jacobian;
    let cov = jtj.clone().cholesky().map(|c| c.inverse() * s2);
    let estimate = |i: usize, value: f64| -> Estimate {
        let ci95 = cov.as_ref().and_then(|c| {
            let sd = c[(i, i)].sqrt();
            sd.is_finite()
                .then(|| [value * (-Z95 * sd).exp(), value * (Z95 * sd).exp()])
        });
        Estimate { value, ci95 }
    };
    if cov.is_none() {
        notes.push("the fit's covariance is singular: no confidence intervals".into());
    }
    if !m.termination.converged() {
        notes.push(format!(
            "the fit stopped at the iteration limit ({}) before converging",
            options.max_iterations
        ));
    }
    if !jumps.is_empty() {
        notes.push(format!(
            "hold auto: {} command jump(s) read at the samples that show them",
            jumps.len()
        ));
    }
    let channel_fits = channels
        .iter()
        .enumerate()
        .map(|(c, &ch)| {
            let rms = (pred.values[c]
                .iter()
                .zip(measured[c])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt();
            ChannelFit {
                channel: ch,
                fitted: pred.values[c].clone(),
                rms_residual: rms,
            }
        })
        .collect();
    Ok(Identification {
        time_constant_s: estimate(0, phys.tau),
        gain_per_s: estimate(1, phys.gain),
        omega_a_rad_s: active.arm.then(|| estimate(2, phys.omega)),
        damping_ratio: active.arm.then(|| estimate(3, phys.zeta)),
        rest_position_rad: phys.offset,
        hold: options.hold,
        jumps_at_s: jumps.iter().map(|&k| t[k + 1]).collect(),
        samples: n,
        channels: channel_fits,
        initial,
        iterations,
        termination: m.termination,
        notes,
    })
}

/// The arm's starting values: the spectral estimate (peak and decay, [`initial::arm`]) or the
/// best point of a coarse scan of the output-error cost over `ω_a` (log-spaced, ratio
/// [`SCAN_RATIO`], from two cycles in the log to a tenth of the Nyquist rate) and `ζ_a` in
/// [`SCAN_ZETAS`], whichever fits better — the spectrum alone is misled when the command was
/// designed not to excite the mode (the corrections) and the deflection is mostly
/// quasi-static. The scan runs on the log decimated to at most [`SCAN_SAMPLES`] samples, read
/// linearly, with the servo at its starting values.
fn scan_arm(
    log: &Log,
    channels: &[Channel],
    start: Physical,
    spectral: Option<(f64, f64)>,
) -> Result<Option<(f64, f64)>, Error> {
    let t = log.t_s();
    let n = t.len();
    let step = n.div_ceil(SCAN_SAMPLES).max(1);
    let idx: Vec<usize> = (0..n).step_by(step).collect();
    let td: Vec<f64> = idx.iter().map(|&k| t[k]).collect();
    let ud: Vec<f64> = idx.iter().map(|&k| log.command_rad()[k]).collect();
    let segs: Vec<(f64, f64)> = ud.windows(2).map(|w| (w[0], w[1])).collect();
    let meas: Vec<Vec<f64>> = log
        .channels()
        .iter()
        .map(|(_, v)| idx.iter().map(|&k| v[k]).collect())
        .collect();
    let scale: Vec<f64> = meas
        .iter()
        .map(|v| v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-12))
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
        let shifted: Vec<(f64, f64)> = segs
            .iter()
            .map(|(a, b)| (a - start.offset, b - start.offset))
            .collect();
        match model::predict(&td, &shifted, channels, phys, fixed) {
            Ok(p) => channels
                .iter()
                .enumerate()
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
    let span = t[n - 1] - t[0];
    let (w_lo, w_hi) = (
        2.0 * std::f64::consts::PI * 2.0 / span,
        std::f64::consts::PI / ((td[1] - td[0]).max(span / n as f64)) / 10.0,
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
    Ok(best.filter(|b| b.0.is_finite()).map(|b| (b.1, b.2)))
}

/// The frequency ratio between points of the arm scan.
pub const SCAN_RATIO: f64 = 1.05;
/// The damping ratios of the arm scan.
pub const SCAN_ZETAS: [f64; 3] = [0.01, 0.05, 0.2];
/// The most samples the arm scan simulates.
pub const SCAN_SAMPLES: usize = 400;

#[cfg(test)]
mod tests;
