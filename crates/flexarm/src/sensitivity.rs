//! How robust a scenario's input shaper is, and how robust the paper's corrections are on the
//! same plant (`flexarm shaper`): the residual vibration, in per cent of the unshaped,
//! uncorrected move, when the real arm's frequency or damping differs from the design model's.
//!
//! ## What is computed
//! Every point is the scenario with its plant's arm stiffness scaled by `r²`, so that its
//! natural frequency is `ω_a = r·ω_ref`, or its damping ratio set to `ζ`; the design model —
//! and with it the shaper's impulses and the corrections — stays fixed. `ω_ref` ([`reference`])
//! is the frequency a single designed shaper was given (`[shaper] frequency_hz`), otherwise the
//! design model's arm `√(k/m)`; `shaper.json` names it (`omega_ref_rad_s`, `omega_ref`). The
//! residual of a method at a point is
//! ```text
//!   R(r) = 100 % · A(method on plant(r)) / A(none on plant(r))
//! ```
//! with `A` the **exact** amplitude of the free ringing at the end of each move
//! ([`crate::residual::residual_vibration`]: the state at the end of the move projected
//! on the loop's lightly damped modes), and the reference the same plant driven by the bare
//! profile (no shaper, no correction). On the servo-position loop, where the arm's mode is a
//! pole of the loop and the servo is in series with it, `R(r)` is exactly Singer & Seering's
//! `V(r·ω_ref, ζ)` of the impulses ([`crate::shaper::Impulses::residual_vibration`]), whatever
//! the profile and the run length (tested). The methods are the scenario as stated (its shaper
//! and its correction) and, without the shaper, the simple and the full corrections (where the
//! profile admits them and the loop is servo-position feedback).
//!
//! Beside it, [`Measure::Window`]: the same ratio of `residual_vibration_deg` (half the arm's
//! peak-to-peak over the run's last second) from exact simulations ([`crate::run::simulate`]) —
//! what a 1 s window on a rig's plot sees. It holds the servo's slow creep towards the target
//! and depends on the profile and the run's length; where the loop is still converging in
//! that window (arm-tip feedback with a long velocity lag, e.g. the double lead of
//! `examples/fig11-double-lead.toml`) it measures the delay the shaper adds to the
//! convergence, not the ringing.
//!
//! ## Bands
//! The band at level `L` is the interval `[r_lo, r_hi] ∋ 1` of `r` on which `R(r) ≤ L`,
//! found on the grid and refined by bisection (each step a pair of exact evaluations, or of
//! simulations for the window's band) to [`BAND_TOLERANCE`]; `None` when `R(1) > L`, and an end
//! of the grid where the band reaches it.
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

/// The grid of `ω_a/ω_ref`: 0.5 to 2.0 in steps of 0.01.
pub const RATIO_GRID: (f64, f64, usize) = (0.5, 2.0, 151);
/// The grid of the plant's damping ratio: 0 to 0.1 in steps of 0.005.
pub const DAMPING_GRID: (f64, f64, usize) = (0.0, 0.1, 21);
/// The bands' edges are found to this width of `ω/ω_ref`.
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

/// Which residual a curve or band is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// The exact amplitude of the free ringing at the end of the move
    /// ([`crate::residual::residual_vibration`]).
    Exact,
    /// Half the arm's peak-to-peak over the run's last second (`residual_vibration_deg`): what
    /// a 1 s window sees, creep and run length included.
    Window,
}

/// One method's residual on both grids, and its bands.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodSensitivity {
    /// Which method.
    pub method: Method,
    /// A label for plots and tables.
    pub label: String,
    /// The exact residual (per cent of the unshaped move's) at each [`Sensitivity::ratio`];
    /// `None` where the plant's loop is unstable (arm-tip feedback on a mistuned arm).
    pub vs_ratio_pct: Vec<Option<f64>>,
    /// The exact residual (per cent) at each [`Sensitivity::damping_ratio`], at `ω_a = ω_ref`.
    pub vs_damping_pct: Vec<Option<f64>>,
    /// The band of `ω_a/ω_ref` around 1 where the exact residual stays ≤ 5 %.
    pub band_5pct: Option<[f64; 2]>,
    /// The same at 10 %.
    pub band_10pct: Option<[f64; 2]>,
    /// The window metric's residual (per cent) at each ratio: what a 1 s window sees.
    pub window_vs_ratio_pct: Vec<Option<f64>>,
    /// The window metric's residual at each damping ratio.
    pub window_vs_damping_pct: Vec<Option<f64>>,
    /// The window metric's 5 % band.
    pub window_band_5pct: Option<[f64; 2]>,
}

/// The unit of the ratio axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// `ω_ref` (rad/s).
    pub omega_rad_s: f64,
    /// Which frequency it is: `"design_arm"` (the design model's arm, `√(k/m)`) or
    /// `"shaper_frequency_hz"` (the `[shaper] frequency_hz` the shaper was designed at).
    pub which: &'static str,
}

/// The sensitivity of a scenario (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivity {
    /// The unit of the ratio axis (module docs).
    pub reference: Reference,
    /// The design model's arm frequency (rad/s).
    pub omega_design_rad_s: f64,
    /// The design model's arm damping ratio.
    pub damping_design: f64,
    /// The plant's arm damping ratio (the first panel's).
    pub damping_plant: f64,
    /// `ω_a/ω_ref` of the first panel.
    pub ratio: Vec<f64>,
    /// The plant's damping ratios of the second panel.
    pub damping_ratio: Vec<f64>,
    /// The methods that apply to this scenario ([`Method::Scenario`] first).
    pub methods: Vec<MethodSensitivity>,
    /// The methods that do not, and why.
    pub skipped: Vec<(Method, String)>,
    /// The scenario's impulses (the unit impulse without a shaper).
    pub impulses: Impulses,
    /// The profile's acceleration (rad/s²) the smoothing is evaluated at; `None` for a step
    /// (no finite acceleration).
    pub acceleration_rad_s2: Option<f64>,
}

impl Sensitivity {
    /// The shaper's duration (s): its last impulse time, what it adds to the move.
    pub fn duration_s(&self) -> f64 {
        self.impulses.duration_s()
    }

    /// The smoothing at the profile's acceleration (rad); `None` without a finite one.
    pub fn smoothing_rad(&self) -> Option<f64> {
        self.acceleration_rad_s2
            .map(|a| smoothing_rad(&self.impulses, a))
            .filter(|x| x.is_finite())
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

/// The unit of the ratio axis of scenario `s`: the frequency a single designed shaper was
/// given (`frequency_hz`), otherwise the design model's arm.
pub fn reference(s: &Scenario) -> Reference {
    use crate::shaper::DesignPoint;
    match s.shapers() {
        [one]
            if matches!(one.spec.design, DesignPoint::Given { .. })
                && one.spec.kind != crate::shaper::ShaperKind::Custom =>
        {
            Reference {
                omega_rad_s: one.omega_rad_s,
                which: "shaper_frequency_hz",
            }
        }
        _ => Reference {
            omega_rad_s: s.design_model().arm.omega_a_rad_s(),
            which: "design_arm",
        },
    }
}

/// The scenario `s` with the plant's arm at `ratio·ω_ref` and damping `zeta`, driven by
/// `method` (the reference: `None`, bare profile), the design model kept.
fn variant(s: &Scenario, method: Option<Method>, ratio: f64, zeta: f64) -> Result<Scenario, Error> {
    let design = s.design_model();
    let arm = s.plant().arm;
    // ω_a = √(k/m): the stiffness that puts the plant's arm at ratio·ω_ref.
    let k = reference(s).omega_rad_s.powi(2) * ratio * ratio * arm.mass_kg();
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

/// The residual of one run by `measure`; `None` when the loop is unstable or marginal there.
fn residual_deg(s: &Scenario, measure: Measure) -> Result<Option<f64>, Error> {
    let unstable = |e: &Error| {
        matches!(
            e,
            Error::UnstableLoop { .. } | Error::MarginalLoop { .. } | Error::Unsupported { .. }
        )
    };
    let r = match measure {
        Measure::Exact => crate::residual::residual_vibration(s)
            .map(|r| r.map_or(f64::NAN, |r| r.amplitude_rad())),
        Measure::Window => crate::run::simulate(s)
            .and_then(|r| Ok(crate::run::metrics(r.response(), s)?.residual_vibration_deg)),
    };
    match r {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        Ok(_) => Ok(None),
        Err(e) if unstable(&e) => Ok(None),
        Err(e) => Err(e),
    }
}

/// The residual of `method` on the plant at `(ratio, zeta)` by `measure`, per cent of the
/// reference; `None` when the plant's loop is unstable or marginal there (or the reference has
/// no vibration to compare with).
fn residual_pct(
    s: &Scenario,
    method: Method,
    ratio: f64,
    zeta: f64,
    measure: Measure,
) -> Result<Option<f64>, Error> {
    let run = |m: Option<Method>| residual_deg(&variant(s, m, ratio, zeta)?, measure);
    let (Some(reference), Some(ours)) = (run(None)?, run(Some(method))?) else {
        return Ok(None);
    };
    Ok((reference > 0.0).then(|| 100.0 * ours / reference))
}

/// The band at `level` (per cent) from the residuals `pct` on `ratio` (module docs).
fn band(
    s: &Scenario,
    (method, measure): (Method, Measure),
    zeta: f64,
    ratio: &[f64],
    pct: &[Option<f64>],
    level: f64,
) -> Result<Option<[f64; 2]>, Error> {
    // An unstable point is outside every band. The level is met to rounding (an EI shaper's
    // hump touches its tolerance exactly).
    let above = |v: Option<f64>| v.is_none_or(|v| v > level * (1.0 + 1e-9));
    let i0 = ratio
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 1.0).abs().total_cmp(&(b.1 - 1.0).abs()))
        .map_or(0, |(i, _)| i);
    if above(pct[i0]) {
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
            if above(pct[j]) {
                let (mut inside, mut outside) = (ratio[i], ratio[j]);
                while (outside - inside).abs() > BAND_TOLERANCE {
                    let mid = 0.5 * (inside + outside);
                    if !above(residual_pct(s, method, mid, zeta, measure)?) {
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

/// A curve: per cent at each grid point, `None` where the loop is unstable.
type Curve = Vec<Option<f64>>;

/// The curves of `method` by `measure` on both grids.
fn curves(
    s: &Scenario,
    method: Method,
    measure: Measure,
    ratio: &[f64],
    damping_ratio: &[f64],
) -> Result<(Curve, Curve), Error> {
    let zeta_plant = s.plant().arm.damping_ratio();
    let vs_ratio = ratio
        .par_iter()
        .map(|&r| residual_pct(s, method, r, zeta_plant, measure))
        .collect::<Result<Vec<_>, _>>()?;
    let vs_damping = damping_ratio
        .par_iter()
        .map(|&z| residual_pct(s, method, 1.0, z, measure))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((vs_ratio, vs_damping))
}

/// The sensitivity of scenario `s` (module docs). The grids' simulations run in parallel.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `hardware` for a scenario with `[hardware]` (the analysis
/// simulates the continuous loop); the errors of the simulations, except an unstable loop at a
/// grid point, which is that point's `None`.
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
        let (vs_ratio_pct, vs_damping_pct) =
            curves(s, method, Measure::Exact, &ratio, &damping_ratio)?;
        let (window_vs_ratio_pct, window_vs_damping_pct) =
            curves(s, method, Measure::Window, &ratio, &damping_ratio)?;
        let exact = (method, Measure::Exact);
        let band_5pct = band(s, exact, zeta_plant, &ratio, &vs_ratio_pct, 5.0)?;
        let band_10pct = band(s, exact, zeta_plant, &ratio, &vs_ratio_pct, 10.0)?;
        let window = (method, Measure::Window);
        let window_band_5pct = band(s, window, zeta_plant, &ratio, &window_vs_ratio_pct, 5.0)?;
        methods.push(MethodSensitivity {
            method,
            label: method_label(s, method),
            vs_ratio_pct,
            vs_damping_pct,
            band_5pct,
            band_10pct,
            window_vs_ratio_pct,
            window_vs_damping_pct,
            window_band_5pct,
        });
    }
    Ok(Sensitivity {
        reference: reference(s),
        omega_design_rad_s: s.design_model().arm.omega_a_rad_s(),
        damping_design: zeta_design,
        damping_plant: zeta_plant,
        ratio,
        damping_ratio,
        methods,
        skipped,
        impulses: s.impulses(),
        acceleration_rad_s2: Some(peak_acceleration(s)).filter(|a| a.is_finite()),
    })
}

fn method_label(s: &Scenario, method: Method) -> String {
    match method {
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
    }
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
    if let Some(t) = s.table() {
        return t.peak_derivative(2);
    }
    let p = s.command();
    let n = 2000;
    (0..=n)
        .map(|i| p.eval_all(p.duration_s() * i as f64 / n as f64)[2].abs())
        .fold(0.0, f64::max)
}

/// A closed-loop pole pair is "lightly damped", and shown by [`loop_modes`], below this damping
/// ratio.
pub const LIGHT_DAMPING: f64 = crate::residual::LIGHT_DAMPING;
/// The grid of the plant's loop gain, in units of the nominal `G`: 0.5 to 1.5 in steps of 0.01.
pub const GAIN_GRID: (f64, f64, usize) = (0.5, 1.5, 101);

/// What an input shaper leaves of a closed-loop mode's vibration: `|Σ A_i e^{−p t_i}|`, the
/// shaper's transfer function at the pole `p` (as a fraction; multiply by 100 for per cent).
///
/// For a linear loop driven by a command that comes to rest, every mode's free vibration after
/// the move is `c_k e^{p_k t}` with `c_k ∝ ∫ ẏ_c(τ) e^{−p_k τ} dτ`; shaping makes the command
/// velocity `Σ A_i ẏ_c(τ − t_i)`, which multiplies that integral by `Σ A_i e^{−p_k t_i}`
/// exactly. So this is the ratio of the shaped to the unshaped move's vibration in mode `k` at
/// the same time after both have ended. Singer & Seering's `V(ω, ζ)`
/// ([`Impulses::residual_vibration`]) is the same times `e^{−ζω t_N}`: it compares with an
/// unshaped move delayed to the shaper's last impulse.
///
/// ```
/// use flexarm::lti::Complex;
/// use flexarm::shaper::{design, ShaperKind};
/// let (w, z) = (5.9_f64, 0.079);
/// let zv = design(ShaperKind::Zv, w, z, 0.05).unwrap();
/// let p = Complex::new(-z * w, w * (1.0 - z * z).sqrt());
/// assert!(flexarm::sensitivity::residual_at_pole(&zv, p) < 1e-14);
/// ```
pub fn residual_at_pole(impulses: &Impulses, pole: crate::lti::Complex) -> f64 {
    impulses
        .iter()
        .map(|(t, a)| (-pole * t).exp() * a)
        .sum::<crate::lti::Complex>()
        .norm()
}

/// One shaper design compared by [`loop_modes`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoopDesign {
    /// What it is: `"as stated"`, `"ZV on the arm"`, `"ZV on the closed loop"`, ….
    pub label: String,
    /// The mode it was designed for: (rad/s, ζ); `None` for a custom or convolved shaper.
    pub design_point: Option<(f64, f64)>,
    /// Its impulses.
    pub impulses: Impulses,
}

/// A lightly damped pole pair of the loop at the nominal gain and what each design leaves of it.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopPair {
    /// Natural frequency `|p|` (rad/s).
    pub omega_n_rad_s: f64,
    /// Damping ratio `−Re p/|p|`.
    pub damping_ratio: f64,
    /// Per design (in [`LoopModes::designs`] order): [`residual_at_pole`] in per cent.
    pub residual_pct: Vec<f64>,
    /// Per design: the same measured on the exact simulations, by fitting the tip's deviation
    /// after the move with the loop's own modes (module docs of [`loop_modes`]).
    pub simulated_pct: Vec<f64>,
    /// Per design: Singer & Seering's convention, [`LoopPair::residual_pct`] times
    /// `e^{−ζω_n t_N}` (`t_N` the design's last impulse): against an unshaped move delayed to
    /// the shaper's end, so the shaper's own delay is not counted against it.
    pub delay_aligned_pct: Vec<f64>,
}

/// The residual each shaper design leaves on a tip-feedback loop's lightly damped modes
/// ([`loop_modes`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopModes {
    /// The scenario's shaper as stated, then its type designed on the design model's arm and on
    /// the design model's closed loop (ZV when the scenario has no shaper or a custom one).
    pub designs: Vec<LoopDesign>,
    /// The plant's loop gain G (1/s), the unit of [`LoopModes::gain_ratio`].
    pub nominal_gain_per_s: f64,
    /// Every complex pole pair with `ζ <` [`LIGHT_DAMPING`] at the nominal gain, least damped
    /// first.
    pub pairs: Vec<LoopPair>,
    /// `G/G_nominal` ([`GAIN_GRID`]): the plant's gain changed, the design model (and so every
    /// shaper) kept.
    pub gain_ratio: Vec<f64>,
    /// At each gain, the least-damped complex pole pair `(ω_n rad/s, ζ)`; `None` where the loop
    /// is not stable or has no complex pair.
    pub least_damped: Vec<Option<(f64, f64)>>,
    /// Per design, per gain: the residual of that pair in per cent (`None` as above).
    pub vs_gain_pct: Vec<Vec<Option<f64>>>,
}

/// The least-damped complex pole pair among `poles` (upper half-plane), if any.
fn least_damped_pair(poles: &[crate::lti::Complex]) -> Option<crate::lti::Complex> {
    poles
        .iter()
        .filter(|p| p.im > 1e-9 * p.norm().max(1.0))
        .min_by(|a, b| (-a.re / a.norm()).total_cmp(&(-b.re / b.norm())))
        .copied()
}

/// The amplitude at `t[0]` of the free vibration of each pole pair `pairs` in the signal
/// `e(t)`, by linear least squares on the loop's modes: `e(t) = Σ_k a_k e^{σ_k τ} cos ω_k τ +
/// b_k e^{σ_k τ} sin ω_k τ (+ c_j e^{p_j τ} for the real poles)`, `τ = t − t[0]`, every pole
/// of `poles` a basis function except those decayed below 10⁻¹² over the window. A fit of a
/// known model, not a differentiation of the signal.
pub(crate) fn modal_amplitudes(
    t: &[f64],
    e: &[f64],
    poles: &[crate::lti::Complex],
    pairs: &[crate::lti::Complex],
) -> Result<Vec<f64>, Error> {
    let t0 = t[0];
    let span = t[t.len() - 1] - t0;
    let mut basis: Vec<Box<dyn Fn(f64) -> f64>> = Vec::new();
    let mut pair_columns = vec![usize::MAX; pairs.len()];
    for &p in poles {
        if p.im < -1e-9 * p.norm().max(1.0) {
            continue; // the conjugate's columns carry it
        }
        // Decayed to nothing after the first 1 % of the window: not identifiable, omitted.
        if p.re * 0.01 * span < -27.6 {
            continue;
        }
        let (sig, w) = (p.re, p.im);
        if w.abs() <= 1e-9 * p.norm().max(1.0) {
            basis.push(Box::new(move |tau: f64| (sig * tau).exp()));
        } else {
            if let Some(k) = pairs.iter().position(|q| (q - p).norm() <= 1e-9 * p.norm()) {
                pair_columns[k] = basis.len();
            }
            basis.push(Box::new(move |tau: f64| {
                (sig * tau).exp() * (w * tau).cos()
            }));
            basis.push(Box::new(move |tau: f64| {
                (sig * tau).exp() * (w * tau).sin()
            }));
        }
    }
    let m = nalgebra::DMatrix::from_fn(t.len(), basis.len(), |i, j| basis[j](t[i] - t0));
    let rhs = nalgebra::DVector::from_column_slice(e);
    let coef = m
        .svd(true, true)
        .solve(&rhs, 1e-13)
        .map_err(|why| Error::Degenerate {
            what: "the modal fit of the tip's vibration".into(),
            reason: why.into(),
        })?;
    pair_columns
        .iter()
        .map(|&j| {
            if j == usize::MAX {
                return Err(Error::Degenerate {
                    what: "the modal fit of the tip's vibration".into(),
                    reason: "a lightly damped pair is not among the loop's poles".into(),
                });
            }
            Ok(coef[j].hypot(coef[j + 1]))
        })
        .collect()
}

/// The residual each shaper design leaves on the lightly damped modes of an arm-tip feedback
/// loop: the analysis `flexarm shaper` adds for a `[feedback]` scenario (issue 16: "show the
/// residual each design leaves on the paper's P-D/P-D² loop and on the double lead").
///
/// The metric of [`sensitivity`] (the arm's spread in the last second) counts the loop's slow
/// convergence as vibration; here each mode is separated. The closed form is
/// [`residual_at_pole`] at the plant's closed-loop poles. The check: the scenario is simulated
/// exactly for each design and unshaped, the tip's deviation from the target `y − D` is taken
/// on a window of 3 s that starts 0.2 s after the longest shaped move has ended, and fitted
/// with the loop's own modes ([`modal_amplitudes`]); the ratio of a pair's amplitude in the
/// shaped and the unshaped run is [`LoopPair::simulated_pct`].
///
/// `Ok(None)` for a scenario without arm-tip feedback (there the closed loop's mode is the
/// arm's, and [`sensitivity`] is the analysis).
///
/// # Errors
/// As [`sensitivity`]; an unstable loop at the nominal gain is [`Error::UnstableLoop`] from
/// the simulation.
pub fn loop_modes(s: &Scenario) -> Result<Option<LoopModes>, Error> {
    use crate::feedback::TipFeedback;
    use crate::shaper::{DesignPoint, ShaperKind, ShaperSpec};
    let Some(scheme) = s.feedback().cloned() else {
        return Ok(None);
    };
    if s.hardware().is_some() {
        return Err(Error::invalid(
            "hardware",
            "the shaper analysis simulates the continuous loop; remove [hardware]",
        ));
    }
    let first = s.shapers().first().map(|sh| sh.spec);
    let spec = match first {
        Some(sp) if sp.kind != ShaperKind::Custom => sp,
        _ => ShaperSpec::new(ShaperKind::Zv),
    };
    let kind = spec.kind.name().to_uppercase();
    let with_design = |design: DesignPoint| -> Result<Scenario, Error> {
        s.to_builder().shaper(ShaperSpec { design, ..spec }).build()
    };
    // Without a designed [shaper] the comparison's ZV is ours, not the user's: say so, and do
    // not speak of a `shaper.design` the file does not have.
    let ours = !matches!(first, Some(sp) if sp.kind != ShaperKind::Custom);
    let compared = |design: DesignPoint, on: &str| {
        with_design(design).map_err(|e| {
            if !ours {
                return e;
            }
            Error::Unsupported {
                what: format!("the comparison of a ZV shaper designed on {on}"),
                reason: format!(
                    "the scenario has no designed [shaper], so `flexarm shaper` compares a ZV on \
                     the design model's arm and on its closed loop, and that design fails ({}); \
                     add a [shaper] (type and frequency_hz) to compare your own design",
                    e.to_string()
                        .replace("`shaper.design` = \"closed_loop\": ", "")
                ),
            }
        })
    };
    let arm = compared(DesignPoint::Arm, "the arm")?;
    let closed = compared(DesignPoint::ClosedLoop, "the closed loop")?;
    let point = |x: &Scenario| x.shaper().map(|sh| (sh.omega_rad_s, sh.damping_ratio));
    let mut designs = vec![LoopDesign {
        label: if s.shapers().is_empty() {
            "as stated (no shaper)".into()
        } else {
            "as stated".into()
        },
        design_point: if s.shapers().len() == 1
            && first.is_some_and(|f| f.kind != ShaperKind::Custom)
        {
            point(s)
        } else {
            None
        },
        impulses: s.impulses(),
    }];
    for (x, on) in [(&arm, "the arm"), (&closed, "the closed loop")] {
        let label = format!("{kind} on {on}");
        if designs[0].impulses == x.impulses() {
            designs[0].label = format!("as stated (= {label})");
        }
        designs.push(LoopDesign {
            label,
            design_point: point(x),
            impulses: x.impulses(),
        });
    }
    let plant = s.plant();
    let g0 = plant.servo.gain_per_s();
    // A scan gain outside the servo model's range (`limits`: the scan runs 0.5–1.5 × the
    // scenario's G, which may sit at a bound) is no point of the curve, not an error about a
    // value the user never wrote.
    let poles_at = |g: f64| -> Result<Option<Vec<crate::lti::Complex>>, Error> {
        let Ok(servo) = plant.servo.with_gain(g) else {
            return Ok(None);
        };
        let tip = TipFeedback::new(crate::plant::Apparatus { servo, ..plant }, scheme.clone())?;
        let poles = tip.finite_closed_loop_poles()?;
        Ok(
            (crate::freq::stability::verdict(&poles) == crate::freq::Verdict::Stable)
                .then_some(poles),
        )
    };
    let gain_ratio = grid(GAIN_GRID);
    let mut least_damped = Vec::with_capacity(gain_ratio.len());
    let mut vs_gain_pct = vec![Vec::with_capacity(gain_ratio.len()); designs.len()];
    for &r in &gain_ratio {
        let pair = poles_at(r * g0)?.and_then(|p| least_damped_pair(&p));
        least_damped.push(pair.map(|p| (p.norm(), -p.re / p.norm())));
        for (d, col) in designs.iter().zip(vs_gain_pct.iter_mut()) {
            col.push(pair.map(|p| 100.0 * residual_at_pole(&d.impulses, p)));
        }
    }
    // The nominal loop's light pairs, closed form and simulated.
    let poles = TipFeedback::new(plant, scheme)?.finite_closed_loop_poles()?;
    let mut light: Vec<crate::lti::Complex> = poles
        .iter()
        .filter(|p| p.im > 1e-9 * p.norm().max(1.0) && -p.re / p.norm() < LIGHT_DAMPING)
        .copied()
        .collect();
    light.sort_by(|a, b| (-a.re / a.norm()).total_cmp(&(-b.re / b.norm())));
    let longest = designs
        .iter()
        .map(|d| d.impulses.duration_s())
        .fold(0.0, f64::max);
    let t_start = s.command().duration_s() + longest + 0.2;
    let window_s = 3.0;
    let run = |impulses: Option<&Scenario>| -> Result<Vec<f64>, Error> {
        let base = match impulses {
            Some(x) => x.to_builder(),
            None => s.to_builder().shaper(None),
        };
        let x = base.duration_s(t_start + window_s).build()?;
        let r = crate::run::simulate(&x)?.into_response();
        let k0 = (t_start / x.simulation().step_s).ceil() as usize;
        let d = x.command().distance_rad();
        let e: Vec<f64> = r.arm_rad()[k0..].iter().map(|y| y - d).collect();
        let amps = modal_amplitudes(&r.t_s()[k0..], &e, &poles, &light)?;
        Ok(amps)
    };
    let reference = if light.is_empty() {
        Vec::new()
    } else {
        run(None)?
    };
    let mut simulated: Vec<Vec<f64>> = Vec::with_capacity(designs.len());
    if !light.is_empty() {
        for x in [s, &arm, &closed] {
            simulated.push(run(Some(x))?);
        }
    }
    let pairs = light
        .iter()
        .enumerate()
        .map(|(k, p)| LoopPair {
            omega_n_rad_s: p.norm(),
            damping_ratio: -p.re / p.norm(),
            residual_pct: designs
                .iter()
                .map(|d| 100.0 * residual_at_pole(&d.impulses, *p))
                .collect(),
            simulated_pct: simulated
                .iter()
                .map(|amps| 100.0 * amps[k] / reference[k])
                .collect(),
            delay_aligned_pct: designs
                .iter()
                .map(|d| {
                    100.0
                        * residual_at_pole(&d.impulses, *p)
                        * (p.re * d.impulses.duration_s()).exp()
                })
                .collect(),
        })
        .collect();
    Ok(Some(LoopModes {
        designs,
        nominal_gain_per_s: g0,
        pairs,
        gain_ratio,
        least_damped,
        vs_gain_pct,
    }))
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

    /// A mistuned arm that destabilises the tip loop is a missing point, not an error: Fig. 13's
    /// P-D forward loop is unstable with the arm at half its frequency.
    #[test]
    fn an_unstable_point_is_none() {
        let s = Scenario::builder()
            .command(crate::command::Profile::quintic(45f64.to_radians(), 1.75).unwrap())
            .feedback(crate::feedback::FeedbackScheme::PAPER_PD_FORWARD)
            .shaper(ShaperSpec::new(ShaperKind::Zv))
            .build()
            .unwrap();
        let z = s.plant().arm.damping_ratio();
        assert_eq!(
            residual_pct(&s, Method::Scenario, 0.5, z, Measure::Window).unwrap(),
            None
        );
        assert!(residual_pct(&s, Method::Scenario, 1.0, z, Measure::Window)
            .unwrap()
            .is_some());
    }

    #[test]
    fn the_zv_shaper_cancels_the_design_mode_in_the_servo_loop() {
        let s = Scenario::builder()
            .command(crate::command::Profile::quintic(45f64.to_radians(), 1.75).unwrap())
            .shaper(ShaperSpec::new(ShaperKind::Zv))
            .build()
            .unwrap();
        let z = s.plant().arm.damping_ratio();
        let at1 = residual_pct(&s, Method::Scenario, 1.0, z, Measure::Exact)
            .unwrap()
            .unwrap();
        let off = residual_pct(&s, Method::Scenario, 1.3, z, Measure::Exact)
            .unwrap()
            .unwrap();
        assert!(at1 < 1.0, "{at1}");
        assert!(off > 20.0, "{off}");
    }

    /// The band of the impulses' own `V(r·ω_ref, ζ)` at `level` (a fraction), by bisection to
    /// 1e-13 from the design point: the independent reference of the exact bands.
    fn impulse_band(imp: &Impulses, w: f64, z: f64, level: f64) -> [f64; 2] {
        let edge = |dir: f64| {
            let mut inside = 1.0;
            // Step out on the grid's spacing until the residual is above the level.
            let mut outside = 1.0;
            while imp.residual_vibration(w * outside, z) <= level {
                inside = outside;
                outside += dir * 0.01;
            }
            while (outside - inside).abs() > 1e-13 {
                let mid = 0.5 * (inside + outside);
                if imp.residual_vibration(w * mid, z) <= level {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            inside
        };
        [edge(-1.0), edge(1.0)]
    }

    /// `flexarm shaper`'s bands are the impulses' exact residual bands, to the bisection's
    /// resolution, on the servo loop (where the arm's mode is a pole of the loop): ZV, ZVD, ZVDD,
    /// MZV at ζ = 0 and 0.01, on a quintic and a spline. And the widths at ζ = 0 are the
    /// literature's: ZV 0.06 and ZVD 0.29 (Singhose, Derezinski & Singer 1996, Table 1; Vaughan,
    /// Yano & Singhose, J. Sound Vib. 315 (2008) 797–815); ZVDD `(4/π)·asin(0.05^{1/3})` = 0.480
    /// (its residual is `|cos(πr/2)|³` undamped, Singer & Seering 1990); MZV 0.1035 (no
    /// published undamped width is known to us: this is its closed form `|Σ A_i e^{2πi r f_i}|`,
    /// `A ∝ (1 − 1/√2, √2 − 1, 1 − 1/√2)`, `f = (0, 3/8, 3/4)`, bisected in Python 3 by hand:
    /// [0.95144, 1.05493]).
    #[test]
    fn exact_bands_are_the_impulses_bands() {
        let deg = std::f64::consts::PI / 180.0;
        for zeta in [0.0, 0.01] {
            let app = crate::paper::apparatus();
            let arm = Arm::new(app.arm.mass_kg(), app.arm.stiffness_n_per_m(), zeta).unwrap();
            let app = Apparatus { arm, ..app };
            for profile in [
                crate::command::Profile::quintic(45.0 * deg, 1.75).unwrap(),
                crate::command::Profile::quadratic_spline(30.0 * deg, 1.2, 120.0 * deg).unwrap(),
            ] {
                for kind in [
                    ShaperKind::Zv,
                    ShaperKind::Zvd,
                    ShaperKind::Zvdd,
                    ShaperKind::Mzv,
                ] {
                    let s = Scenario::builder()
                        .command(profile)
                        .plant(app)
                        .shaper(ShaperSpec::new(kind))
                        .build()
                        .unwrap();
                    let w = reference(&s).omega_rad_s;
                    // The grid's points within 0.7…1.3 (every band here lies inside).
                    let ratio: Vec<f64> = grid(RATIO_GRID)
                        .into_iter()
                        .filter(|r| (0.695..1.305).contains(r))
                        .collect();
                    let pct: Vec<Option<f64>> = ratio
                        .iter()
                        .map(|&r| {
                            residual_pct(&s, Method::Scenario, r, zeta, Measure::Exact).unwrap()
                        })
                        .collect();
                    let m = (Method::Scenario, Measure::Exact);
                    let got = band(&s, m, zeta, &ratio, &pct, 5.0).unwrap().unwrap();
                    let want = impulse_band(&s.impulses(), w, zeta, 0.05);
                    for k in 0..2 {
                        assert!(
                            (got[k] - want[k]).abs() <= BAND_TOLERANCE,
                            "{kind:?} ζ={zeta}: {got:?} vs {want:?}"
                        );
                    }
                    if zeta == 0.0 {
                        let published = match kind {
                            ShaperKind::Zv => 0.06,
                            ShaperKind::Zvd => 0.29,
                            ShaperKind::Zvdd => 4.0 / std::f64::consts::PI * 0.05f64.cbrt().asin(),
                            _ => 0.1035,
                        };
                        let width = got[1] - got[0];
                        assert!(
                            (width - published).abs() <= 0.005,
                            "{kind:?}: width {width} vs {published}"
                        );
                    }
                }
            }
        }
    }
}
