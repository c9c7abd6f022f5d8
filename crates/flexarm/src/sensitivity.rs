//! How robust a scenario's input shaper is, and how robust the paper's corrections are on the
//! same plant (`flexarm shaper`): the residual vibration, in per cent of the unshaped,
//! uncorrected move, when the real arm's frequency or damping differs from the design model's.
//!
//! ## What is simulated
//! Every point is an exact simulation through [`crate::run::simulate`]: the plant's arm
//! stiffness is scaled by `r²`, so that its natural frequency is `ω_a = r·ω_design`
//! (`ω_design` the design model's arm, `ω_a = √(k/m)`), or its damping ratio is set to `ζ`;
//! the design model — and with it the shaper's impulses and the corrections — stays fixed. The
//! residual of a method at a point is
//! ```text
//!   R(r) = 100 % · residual_vibration_deg(method on plant(r)) / residual_vibration_deg(none on plant(r))
//! ```
//! with `residual_vibration_deg` the metric of [`crate::metrics`] (half the arm's peak-to-peak
//! in the last second of the run), and the reference the same plant driven by the bare
//! profile (no shaper, no correction). The methods are the scenario as stated (its shaper and
//! its correction) and, without the shaper, the simple and the full corrections (where the
//! profile admits them and the loop is servo-position feedback).
//!
//! The metric is the arm's spread in the window, drift included. Where the loop is still
//! converging in that window — arm-tip feedback with a long velocity lag, e.g. the double lead
//! of `examples/fig11-double-lead.toml` with a closed-loop ZVD, which reads 137 % at every
//! ratio — the number measures the delay the shaper adds to the convergence, not the ringing;
//! lengthen `[simulation] duration_s` until the unshaped run has settled.
//!
//! This differs from Singer & Seering's `V(ω, ζ)` ([`crate::shaper::Impulses::residual_vibration`])
//! in that the loop is the real one: the servo lag, the profile's own spectrum and the metric's
//! window are in it. For servo-position feedback the servo loop is linear and in series, so the
//! two agree closely near the design point.
//!
//! ## Bands
//! The band at level `L` is the interval `[r_lo, r_hi] ∋ 1` of `r` on which `R(r) ≤ L`,
//! found on the grid and refined by bisection (each step a pair of simulations) to
//! [`BAND_TOLERANCE`]; `None` when `R(1) > L`, and an end of the grid where the band reaches it.
//!
//! ## Duration and smoothing
//! The shaper delays the move by its last impulse time. Its smoothing is Klipper's
//! (`klippy/extras/shaper_calibrate.py`, `_get_shaper_smoothing`): with the shaper's centroid
//! `t_s = Σ A_i t_i` and an acceleration `a`,
//! ```text
//!   offset_180 = Σ A_i (a/2) (t_i − t_s)²
//!   offset_90  = √2 Σ_{t_i ≥ t_s} A_i (v_sc + (a/2)(t_i − t_s)) (t_i − t_s)
//!   smoothing  = max(offset_90, offset_180)
//! ```
//! `offset_180` is exactly how far a constant-acceleration motion, shaped, lags the same motion
//! delayed by `t_s` (`Σ A_i (a/2)(t − t_i)² − (a/2)(t − t_s)² = (a/2) Σ A_i (t_i − t_s)²`).
//! A single axis has no corner, so [`smoothing_rad`] reports it at the profile's acceleration
//! with no square-corner velocity (`v_sc = 0`, where `offset_180` is the larger of the two
//! whenever the impulses are symmetric about `t_s`); [`klipper_smoothing_mm`] is Klipper's own
//! number (a = 5000 mm/s², v_sc = 5 mm/s), to compare with its tables.

use crate::feedforward::Correction;
use crate::plant::{Apparatus, Arm};
use crate::scenario::Scenario;
use crate::shaper::Impulses;
use crate::Error;
use rayon::prelude::*;

/// The grid of `ω_a/ω_design`: 0.5 to 2.0 in steps of 0.01.
pub const RATIO_GRID: (f64, f64, usize) = (0.5, 2.0, 151);
/// The grid of the plant's damping ratio: 0 to 0.1 in steps of 0.005.
pub const DAMPING_GRID: (f64, f64, usize) = (0.0, 0.1, 21);
/// The bands' edges are found to this width of `ω/ω_design`.
pub const BAND_TOLERANCE: f64 = 1e-4;

/// A method compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The scenario as stated: its shaper and its correction.
    Scenario,
    /// No shaper, the paper's simple correction (Eq. 13).
    Simple,
    /// No shaper, the full correction (Eqs. 15–16).
    Full,
}

impl Method {
    /// Its name in CSV columns and JSON keys.
    pub fn name(self) -> &'static str {
        match self {
            Method::Scenario => "shaper",
            Method::Simple => "simple",
            Method::Full => "full",
        }
    }
}

/// One method's residual on both grids, and its bands.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodSensitivity {
    /// Which method.
    pub method: Method,
    /// A label for plots and tables.
    pub label: String,
    /// The residual (per cent of the unshaped move) at each [`Sensitivity::ratio`].
    pub vs_ratio_pct: Vec<f64>,
    /// The residual (per cent) at each [`Sensitivity::damping_ratio`], at `ω_a = ω_design`.
    pub vs_damping_pct: Vec<f64>,
    /// The band of `ω_a/ω_design` around 1 where the residual stays ≤ 5 %.
    pub band_5pct: Option<[f64; 2]>,
    /// The same at 10 %.
    pub band_10pct: Option<[f64; 2]>,
}

/// The sensitivity of a scenario (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivity {
    /// The design model's arm frequency (rad/s), the unit of the ratio axis.
    pub omega_design_rad_s: f64,
    /// The design model's arm damping ratio.
    pub damping_design: f64,
    /// The plant's arm damping ratio (the first panel's).
    pub damping_plant: f64,
    /// `ω_a/ω_design` of the first panel.
    pub ratio: Vec<f64>,
    /// The plant's damping ratios of the second panel.
    pub damping_ratio: Vec<f64>,
    /// The methods that apply to this scenario ([`Method::Scenario`] first).
    pub methods: Vec<MethodSensitivity>,
    /// The methods that do not, and why.
    pub skipped: Vec<(Method, String)>,
    /// The scenario's impulses (the unit impulse without a shaper).
    pub impulses: Impulses,
    /// The profile's acceleration (rad/s²) the smoothing is evaluated at.
    pub acceleration_rad_s2: f64,
}

impl Sensitivity {
    /// The shaper's duration (s): its last impulse time, what it adds to the move.
    pub fn duration_s(&self) -> f64 {
        self.impulses.duration_s()
    }
}

/// The shaper's centroid `t_s = Σ A_i t_i` (s), the delay of its low-frequency part.
pub fn centroid_s(impulses: &Impulses) -> f64 {
    impulses.iter().map(|(t, a)| a * t).sum()
}

/// Klipper's smoothing (module docs) at acceleration `a` and square-corner velocity `v_sc`, in
/// the units of `a` times s².
fn klipper_smoothing(impulses: &Impulses, a: f64, v_sc: f64) -> f64 {
    let ts = centroid_s(impulses);
    let (mut o90, mut o180) = (0.0, 0.0);
    for (t, amp) in impulses.iter() {
        let d = t - ts;
        if t >= ts {
            o90 += amp * (v_sc + 0.5 * a * d) * d;
        }
        o180 += amp * 0.5 * a * d * d;
    }
    (o90 * std::f64::consts::SQRT_2).max(o180)
}

/// The smoothing a shaper adds to a motion of acceleration `acceleration_rad_s2` (rad):
/// Klipper's definition with no square-corner velocity (module docs).
///
/// ```
/// use flexarm::sensitivity::smoothing_rad;
/// use flexarm::shaper::Impulses;
/// // Two halves 0.2 s apart: t_s = 0.1 s, offset_180 = (a/2)·0.01 s², offset_90 = √2·(a/2)·0.005 s².
/// let zv = Impulses::new(&[0.0, 0.2], &[0.5, 0.5], false).unwrap();
/// assert!((smoothing_rad(&zv, 2.0) - 0.01).abs() < 1e-15);
/// ```
pub fn smoothing_rad(impulses: &Impulses, acceleration_rad_s2: f64) -> f64 {
    klipper_smoothing(impulses, acceleration_rad_s2, 0.0)
}

/// Klipper's own smoothing number (mm) at its defaults, accel 5000 mm/s² and square-corner
/// velocity 5 mm/s, to compare with its calibration output.
pub fn klipper_smoothing_mm(impulses: &Impulses) -> f64 {
    klipper_smoothing(impulses, 5000.0, 5.0)
}

/// `n` points from `lo` to `hi`.
fn grid((lo, hi, n): (f64, f64, usize)) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// The scenario `s` with the plant's arm at `ratio·ω_design` and damping `zeta`, driven by
/// `method` (the reference: `None`, bare profile), the design model kept.
fn variant(s: &Scenario, method: Option<Method>, ratio: f64, zeta: f64) -> Result<Scenario, Error> {
    let design = s.design_model();
    let arm = s.plant().arm;
    // ω_a = √(k/m): the stiffness that puts the plant's arm at ratio·ω_design.
    let k = design.arm.omega_a_rad_s().powi(2) * ratio * ratio * arm.mass_kg();
    let plant = Apparatus {
        arm: Arm::new(arm.mass_kg(), k, zeta)?,
        ..s.plant()
    };
    let b = s.to_builder().plant(plant).design_model(design);
    match method {
        None => b.shaper(None).correction(Correction::None),
        Some(Method::Scenario) => b,
        Some(Method::Simple) => b.shaper(None).correction(Correction::Simple),
        Some(Method::Full) => b.shaper(None).correction(Correction::Full),
    }
    .build()
}

fn residual_deg(s: &Scenario) -> Result<f64, Error> {
    let r = crate::run::simulate(s)?.into_response();
    Ok(crate::run::metrics(&r, s)?.residual_vibration_deg)
}

/// The residual of `method` on the plant at `(ratio, zeta)`, per cent of the reference.
fn residual_pct(s: &Scenario, method: Method, ratio: f64, zeta: f64) -> Result<f64, Error> {
    let reference = residual_deg(&variant(s, None, ratio, zeta)?)?;
    let ours = residual_deg(&variant(s, Some(method), ratio, zeta)?)?;
    Ok(100.0 * ours / reference)
}

/// The band at `level` (per cent) from the residuals `pct` on `ratio` (module docs).
fn band(
    s: &Scenario,
    method: Method,
    zeta: f64,
    ratio: &[f64],
    pct: &[f64],
    level: f64,
) -> Result<Option<[f64; 2]>, Error> {
    let i0 = ratio
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 1.0).abs().total_cmp(&(b.1 - 1.0).abs()))
        .map_or(0, |(i, _)| i);
    if pct[i0] > level {
        return Ok(None);
    }
    let edge = |step: isize| -> Result<f64, Error> {
        let mut i = i0;
        loop {
            let j = i as isize + step;
            if j < 0 || j as usize >= ratio.len() {
                return Ok(ratio[i]);
            }
            let j = j as usize;
            if pct[j] > level {
                let (mut inside, mut outside) = (ratio[i], ratio[j]);
                while (outside - inside).abs() > BAND_TOLERANCE {
                    let mid = 0.5 * (inside + outside);
                    if residual_pct(s, method, mid, zeta)? <= level {
                        inside = mid;
                    } else {
                        outside = mid;
                    }
                }
                return Ok(0.5 * (inside + outside));
            }
            i = j;
        }
    };
    Ok(Some([edge(-1)?, edge(1)?]))
}

/// The sensitivity of scenario `s` (module docs). The grids' simulations run in parallel.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `hardware` for a scenario with `[hardware]` (a shaper
/// cannot be combined with it yet); the errors of the simulations (a plant whose loop is
/// unstable at some ratio included).
pub fn sensitivity(s: &Scenario) -> Result<Sensitivity, Error> {
    if s.hardware().is_some() {
        return Err(Error::invalid(
            "hardware",
            "the shaper analysis simulates the continuous loop; remove [hardware]",
        ));
    }
    let ratio = grid(RATIO_GRID);
    let damping_ratio = grid(DAMPING_GRID);
    let zeta_design = s.design_model().arm.damping_ratio();
    let zeta_plant = s.plant().arm.damping_ratio();
    let mut methods = Vec::new();
    let mut skipped = Vec::new();
    for method in [Method::Scenario, Method::Simple, Method::Full] {
        if method != Method::Scenario {
            if let Err(e) = variant(s, Some(method), 1.0, zeta_plant) {
                skipped.push((method, e.to_string()));
                continue;
            }
        }
        let vs_ratio_pct = ratio
            .par_iter()
            .map(|&r| residual_pct(s, method, r, zeta_plant))
            .collect::<Result<Vec<_>, _>>()?;
        let vs_damping_pct = damping_ratio
            .par_iter()
            .map(|&z| residual_pct(s, method, 1.0, z))
            .collect::<Result<Vec<_>, _>>()?;
        let band_5pct = band(s, method, zeta_plant, &ratio, &vs_ratio_pct, 5.0)?;
        let band_10pct = band(s, method, zeta_plant, &ratio, &vs_ratio_pct, 10.0)?;
        let label = match method {
            Method::Scenario if s.shapers().is_empty() => {
                format!("no shaper, {}", correction_label(s.correction()))
            }
            Method::Scenario => {
                let kinds: Vec<String> = s
                    .shapers()
                    .iter()
                    .map(|sh| sh.spec.kind.name().to_uppercase())
                    .collect();
                format!(
                    "{} shaper, {}",
                    kinds.join(" * "),
                    correction_label(s.correction())
                )
            }
            Method::Simple => "simple correction".into(),
            Method::Full => "full correction".into(),
        };
        methods.push(MethodSensitivity {
            method,
            label,
            vs_ratio_pct,
            vs_damping_pct,
            band_5pct,
            band_10pct,
        });
    }
    Ok(Sensitivity {
        omega_design_rad_s: s.design_model().arm.omega_a_rad_s(),
        damping_design: zeta_design,
        damping_plant: zeta_plant,
        ratio,
        damping_ratio,
        methods,
        skipped,
        impulses: s.impulses(),
        acceleration_rad_s2: peak_acceleration(s),
    })
}

fn correction_label(c: Correction) -> String {
    match c {
        Correction::None => "no correction".into(),
        c => format!("{} correction", c.name()),
    }
}

/// The profile's largest acceleration (rad/s²): the spline's given one, or the polynomial's
/// maximum of `|ÿ|` over a fine grid of its duration.
fn peak_acceleration(s: &Scenario) -> f64 {
    let p = s.command();
    let n = 2000;
    (0..=n)
        .map(|i| p.eval_all(p.duration_s() * i as f64 / n as f64)[2].abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaper::{ShaperKind, ShaperSpec};

    #[test]
    fn smoothing_of_zv_is_its_variance() {
        let zv = crate::shaper::design(ShaperKind::Zv, 7.42, 0.0, 0.05).unwrap();
        let t = zv.duration_s();
        // Two halves: t_s = t/2, offset_180 = (a/2)·(t/2)², offset_90 = √2·(a/2)·(t/2)²/2.
        assert!((smoothing_rad(&zv, 3.0) - 1.5 * 0.25 * t * t).abs() < 1e-12);
        assert!((centroid_s(&zv) - 0.5 * t).abs() < 1e-15);
    }

    #[test]
    fn the_zv_shaper_cancels_the_design_mode_in_the_servo_loop() {
        let s = Scenario::builder()
            .command(crate::command::Profile::quintic(45f64.to_radians(), 1.75).unwrap())
            .shaper(ShaperSpec::new(ShaperKind::Zv))
            .build()
            .unwrap();
        let z = s.plant().arm.damping_ratio();
        let at1 = residual_pct(&s, Method::Scenario, 1.0, z).unwrap();
        let off = residual_pct(&s, Method::Scenario, 1.3, z).unwrap();
        assert!(at1 < 1.0, "{at1}");
        assert!(off > 20.0, "{off}");
    }
}
