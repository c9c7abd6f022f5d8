//! The analysis of a servo-position scenario (no `[feedback]`): the servo's own position loop
//! and the frequency response from the desired motion to the arm tip, with the scenario's
//! feedforward correction and input shaper.
//!
//! ```text
//!  y_c ──► Sh(s) ──► C(s) ──► y_cor ──►(+)──► G/(1 + τ_d s) ──► 1/s ──┬── x ──► F(s) ──► y (tip)
//!        shaper   correction          −▲                             │
//!                                      └─────────────────────────────┘
//! ```
//! - **Position loop** (Eqs. 1–4, [`crate::plant::Servo`]): closed on the servo's position x,
//!   the arm outside it, so the loop is `L(s) = G/(s(1 + τ_d s))` — Eq. 17's factors (a)·(b) —
//!   and `X/Y_cor = L/(1 + L) = G/(τ_d s² + s + G)`. It is analysed with the same
//!   [`super::analyze`] as the tip loop: crossovers, margins, delay margins, Ms/Mt, bandwidth,
//!   closed-loop poles. The poles of the whole apparatus under this loop are the position
//!   loop's and the arm's, the roots of `(τ_d s² + s + G)(s² + 2ζ_aω_a s + ω_a²)` (Eq. 11).
//! - **Command to tip**: `Y/Y_c = P(s)·C(s)·Sh(jω)` with `P = X/Y_cor · F` (Eq. 11, the
//!   plant), the correction filter `C` from the design model ([`correction_tf`]) and the
//!   shaper `Sh(jω) = Σ A_i e^{−jωt_i}` ([`crate::shaper::Impulses`]). Reported: the magnitude
//!   at the plant's ω_a (how strongly the move drives the arm's mode) and the peak over ω,
//!   with and without the correction and shaper.
//!
//! **The peak.** Without a shaper `P·C` is rational and its peak is exact
//! ([`super::robustness::peak`]: stationary points of a polynomial in ω²). A shaper makes
//! `|Sh|² = Σ_{i,k} A_i A_k cos(ω(t_i − t_k))` a trigonometric polynomial, so
//! `d ln|P C Sh|²/dω = 2ω(N̂'/N̂ − D̂'/D̂)(ω²) − Σ A_iA_k(t_i − t_k) sin(ω(t_i − t_k))/|Sh|²` (an
//! analytic derivative, no differencing) is scanned for sign changes on the rational part's
//! adaptive grid merged with a uniform grid of step `π/(16 t_max)` over the analysis range,
//! each bisected to adjacent floats. That is grid-guarded, not proven: two stationary points
//! closer than the step could be missed. The search stops at the range's top (a decade above
//! every characteristic frequency): with the full correction on an exact model `P·C → 1`, so
//! `|Sh|` oscillates for ever and a supremum over all ω would be a statement about the shaper
//! alone.
//!
//! ```
//! use flexarm::feedforward::Correction;
//! use flexarm::freq::servo_position::analyze;
//! use flexarm::shaper::Impulses;
//! let app = flexarm::paper::apparatus();
//! let a = analyze(&app, &app, Correction::None, &Impulses::identity()).unwrap();
//! // L = 3.4/(s(1 + 0.005 s)): one gain crossover just below G, PM 89.03° (python-control:
//! // 3.399509 rad/s, 89.026206°), so 457 ms of delay; Ms = 1.0144 at 63.6 rad/s.
//! let c = &a.position_loop.margins.gain_crossovers[0];
//! assert!((c.omega_rad_s - 3.399509).abs() < 1e-6 && (c.phase_margin_deg - 89.026206).abs() < 1e-6);
//! let r = &a.position_loop.robustness;
//! assert!((r.min_delay_margin_s.unwrap() - 0.457066).abs() < 1e-6);
//! assert!((r.sensitivity_peak.value - 1.014448).abs() < 1e-6);
//! // Uncorrected, the move reaches the tip through the arm's resonance: |Y/Y_c(jω_a)| ≈ 1/(2ζ_a)·|servo|.
//! assert!(a.command_to_tip.magnitude_at_omega_a > 1.0);
//! // The full correction on the exact model makes the path from command to tip 1.
//! let f = analyze(&app, &app, Correction::Full, &Impulses::identity()).unwrap();
//! assert!((f.command_to_tip.magnitude_at_omega_a - 1.0).abs() < 1e-9);
//! ```

use super::robustness::{magnitude_squared_in_x, peak, Coefficients, Peak};
use super::{adaptive_grid, frequency_range, Analysis, FrequencyResponse, OpenLoop, Pole, Rooted};
use crate::feedforward::Correction;
use crate::lti::{Complex, Poly, Tf};
use crate::plant::Apparatus;
use crate::shaper::Impulses;
use crate::{Error, DEG_PER_RAD};

/// The frequency response from the desired motion to the tip, with and without the scenario's
/// correction and shaper (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CommandToTip {
    /// The correction (`"none"`, `"simple"`, `"full"`).
    pub correction: &'static str,
    /// The shaper's impulse times (s); `[0]` without a shaper.
    pub shaper_times_s: Vec<f64>,
    /// The shaper's impulse amplitudes; `[1]` without a shaper.
    pub shaper_amplitudes: Vec<f64>,
    /// `P(s) = Y/Y_cor`, Eq. 11 on the plant.
    pub plant: Coefficients,
    /// `C(s)`, the correction filter from the design model ([`correction_tf`]).
    pub correction_filter: Coefficients,
    /// The plant's arm frequency ω_a (rad/s).
    pub omega_a_rad_s: f64,
    /// `|P C Sh|` at ω_a.
    pub magnitude_at_omega_a: f64,
    /// `|P|` at ω_a (no correction, no shaper).
    pub uncorrected_magnitude_at_omega_a: f64,
    /// `P(0) C(0) Σ A_i`: the static gain from the desired motion to the tip.
    pub dc_gain: f64,
    /// `sup |P C Sh(jω)|` over the search range (module docs); exact without a shaper.
    pub peak: Peak,
    /// `sup |P(jω)|`, exact.
    pub uncorrected_peak: Peak,
    /// Whether [`Self::peak`] is exact (no shaper) or grid-guarded (a shaper).
    pub peak_is_exact: bool,
    /// The range the shaped peak is searched over (rad/s).
    pub search_range_rad_s: [f64; 2],
    /// `P C Sh` on the grid (label `command → tip`).
    pub response: FrequencyResponse,
    /// `P` on the same grid (label `command → tip, uncorrected`).
    pub uncorrected_response: FrequencyResponse,
}

/// The analysis of a servo-position scenario (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ServoPositionAnalysis {
    /// The position loop `L = G/(s(1 + τ_d s))` analysed as any loop.
    pub position_loop: Analysis,
    /// The poles of servo and arm under the position loop (Eq. 11), sorted by real part.
    pub apparatus_poles: Vec<Pole>,
    /// Command to tip.
    pub command_to_tip: CommandToTip,
}

/// The correction as a transfer function from the desired motion to the command sent, from
/// the design model (see [`crate::feedforward`]): `1` (none), `1 + (m/k)s²` (simple, Eq. 13),
/// `D_s(s)·[1 + (s²/ω_a²)/(1 + s/p)]` with `D_s = 1 + s/G + (τ_d/G)s²`, `p = ω_a/(2ζ_a)`
/// (full, Eqs. 15–16: `S⁻¹F⁻¹`; `H = 1` for ζ_a = 0), written as
/// `D_s·(1 + s/p + s²/ω_a²)/(1 + s/p)` — improper, as the correction is.
pub fn correction_tf(c: Correction, design: &Apparatus) -> Tf {
    let inv_wa2 = design.arm.inertia_over_stiffness_s2();
    match c {
        Correction::None => Tf::gain(1.0),
        Correction::Simple => Tf::polynomial(Poly::new(vec![1.0, 0.0, inv_wa2])),
        Correction::Full => {
            let (g, tau) = (design.servo.gain_per_s(), design.servo.time_constant_s());
            let ds = Poly::new(vec![1.0, 1.0 / g, tau / g]);
            let zeta = design.arm.damping_ratio();
            let (lead, den) = if zeta > 0.0 {
                let p = design.arm.lead_corner_rad_s();
                (
                    Poly::new(vec![1.0, 1.0 / p, inv_wa2]),
                    Poly::new(vec![1.0, 1.0 / p]),
                )
            } else {
                (Poly::new(vec![1.0, 0.0, inv_wa2]), Poly::constant(1.0))
            };
            Tf::from_polys(&ds * &lead, den).expect("positive parameters give a valid filter")
        }
    }
}

/// `Sh(jω) = Σ A_i e^{−jωt_i}`.
pub fn shaper_response(imp: &Impulses, omega_rad_s: f64) -> Complex {
    imp.iter()
        .map(|(t, a)| Complex::from_polar(a, -omega_rad_s * t))
        .sum()
}

/// `d/dω ln|Sh(jω)|²` (analytic): `−Σ_{i,k} A_iA_k Δ_ik sin(ωΔ_ik) / Σ A_iA_k cos(ωΔ_ik)`.
fn shaper_log_slope(imp: &Impulses, w: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (ti, ai) in imp.iter() {
        for (tk, ak) in imp.iter() {
            let d = ti - tk;
            num -= ai * ak * d * (w * d).sin();
            den += ai * ak * (w * d).cos();
        }
    }
    num / den
}

/// The servo's position loop `L = G/(s(1 + τ_d s))` as its two factors, (a) the servo
/// `G/(1 + τ_d s)` and (b) the integrator `1/s` — the loop [`analyze`] analyses and the root
/// locus of a servo-position scenario is drawn for.
///
/// ```
/// let plant = flexarm::paper::apparatus();
/// let l = flexarm::freq::servo_position::position_loop(&plant);
/// assert_eq!(l.factors.len(), 2);
/// assert!((l.gain_per_s - 3.4).abs() < 1e-12); // the paper's G
/// ```
pub fn position_loop(plant: &Apparatus) -> OpenLoop {
    let [a, b, _, _] = plant.open_loop_factors();
    OpenLoop {
        factors: vec![
            super::LoopFactor {
                label: "(a) servo G/(1 + τ_d s)".into(),
                tf: a,
            },
            super::LoopFactor {
                label: "(b) integrator 1/s".into(),
                tf: b,
            },
        ],
        gain_per_s: plant.servo.gain_per_s(),
    }
}

/// Analyses a servo-position scenario: the `plant` under its position loop, the correction
/// `c` designed from `design`, the shaper's impulses `imp` (the identity without a shaper).
///
/// # Errors
/// Those of [`super::analyze`] on the position loop (none for a valid apparatus), and
/// [`Error::NonFinite`] when a reported magnitude overflows.
pub fn analyze(
    plant: &Apparatus,
    design: &Apparatus,
    c: Correction,
    imp: &Impulses,
) -> Result<ServoPositionAnalysis, Error> {
    let position_loop = super::analyze(&position_loop(plant))?;
    let p = plant.servo_loop_tf();
    let mut poles: Vec<Pole> = super::jw::roots(p.den())
        .into_iter()
        .map(Pole::new)
        .collect();
    poles.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    let corr = correction_tf(c, design);
    let pc = p.series(&corr);
    let (rp, rpc) = (Rooted::new(&p), Rooted::new(&pc));
    let wa = plant.arm.omega_a_rad_s();
    let range = frequency_range(&[rp.clone(), rpc.clone()], &[wa]);
    let mut grid = adaptive_grid(&[rp.clone(), rpc.clone()], &[wa], range);
    let shaped = !imp.is_identity();
    let t_max = imp.times_s().iter().fold(0.0f64, |m, t| m.max(t.abs()));
    if shaped && t_max > 0.0 {
        // Uniform step π/(16 t_max), bounded in number (a long shaper on a wide range).
        let step = (std::f64::consts::PI / (16.0 * t_max)).max((range.1 - range.0) / 200_000.0);
        let n = ((range.1 - range.0) / step).ceil() as usize;
        grid.extend((1..n).map(|i| range.0 + step * i as f64));
        grid.sort_by(f64::total_cmp);
        grid.dedup_by(|x, y| (*x - *y).abs() <= 1e-13 * y.abs());
    }
    let uncorrected_peak = peak(p.num(), p.den(), &grid);
    let value = |w: f64| (rpc.eval(w) * shaper_response(imp, w)).norm();
    let pk = if shaped {
        let (nx, dx) = (
            magnitude_squared_in_x(pc.num()),
            magnitude_squared_in_x(pc.den()),
        );
        let (dnx, ddx) = (nx.derivative(), dx.derivative());
        let slope = |w: f64| {
            let x = w * w;
            2.0 * w * (dnx.eval(x) / nx.eval(x) - ddx.eval(x) / dx.eval(x))
                + shaper_log_slope(imp, w)
        };
        let mut best = Peak {
            value: value(grid[0]),
            omega_rad_s: grid[0],
        };
        let mut consider = |w: f64| {
            let v = value(w);
            if v.is_finite() && v > best.value {
                best = Peak {
                    value: v,
                    omega_rad_s: w,
                };
            }
        };
        // ω = 0 (the static gain) and the top of the range.
        consider(0.0);
        consider(range.1);
        for g in grid.windows(2) {
            let (fa, fb) = (slope(g[0]), slope(g[1]));
            if fa.is_finite() && fb.is_finite() && fa > 0.0 && fb < 0.0 {
                consider(super::jw::bisect(&slope, g[0], g[1], fa));
            }
        }
        best
    } else {
        peak(pc.num(), pc.den(), &grid)
    };
    let response = sample(&rpc, imp, &grid, "command → tip");
    let uncorrected_response = FrequencyResponse::sample("command → tip, uncorrected", &rp, &grid);
    let sum_a: f64 = imp.amplitudes().iter().sum();
    let out = CommandToTip {
        correction: c.name(),
        shaper_times_s: imp.times_s().to_vec(),
        shaper_amplitudes: imp.amplitudes().to_vec(),
        plant: Coefficients::from(&p),
        correction_filter: Coefficients::from(&corr),
        omega_a_rad_s: wa,
        magnitude_at_omega_a: value(wa),
        uncorrected_magnitude_at_omega_a: rp.eval(wa).norm(),
        dc_gain: p.dc_gain() * corr.dc_gain() * sum_a,
        peak: pk,
        uncorrected_peak,
        peak_is_exact: !shaped,
        search_range_rad_s: [range.0, range.1],
        response,
        uncorrected_response,
    };
    for v in [
        out.magnitude_at_omega_a,
        out.uncorrected_magnitude_at_omega_a,
        out.dc_gain,
        out.peak.value,
        out.uncorrected_peak.value,
    ] {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                what: "the command-to-tip response".into(),
                reason: "a magnitude overflows f64 (parameters far outside the physical range)"
                    .into(),
            });
        }
    }
    Ok(ServoPositionAnalysis {
        position_loop,
        apparatus_poles: poles,
        command_to_tip: out,
    })
}

/// `P C Sh` on `grid`: the rational part's continuous phase plus the shaper's, unwrapped
/// along the grid (its step is below π/t_max where the shaper turns, so no turn is lost).
fn sample(r: &Rooted, imp: &Impulses, grid: &[f64], label: &str) -> FrequencyResponse {
    let mut out = FrequencyResponse::sample(label, r, grid);
    let mut prev: Option<f64> = None;
    let mut offset = 0.0;
    for (i, &w) in grid.iter().enumerate() {
        let sh = shaper_response(imp, w);
        let mut ph = sh.arg();
        if let Some(q) = prev {
            let raw = ph + offset;
            let k = ((q - raw) / std::f64::consts::TAU).round();
            offset += k * std::f64::consts::TAU;
        }
        ph += offset;
        prev = Some(ph);
        let v = r.eval(w) * sh;
        out.magnitude[i] = v.norm();
        out.re[i] = v.re;
        out.im[i] = v.im;
        out.phase_deg[i] += ph * DEG_PER_RAD;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper;

    /// Closed form of the shaper: a ZV shaper designed at ω_a on an undamped arm cancels the
    /// mode: `|Sh(jω_a)| = 0`, and `|Sh| ≤ ΣA = 1` everywhere.
    #[test]
    fn zv_shaper_zeroes_the_mode() {
        let wa = 7.0;
        let imp = crate::shaper::design(crate::shaper::ShaperKind::Zv, wa, 0.0, 0.05).unwrap();
        assert!(shaper_response(&imp, wa).norm() < 1e-15);
        assert!((shaper_response(&imp, 0.0).norm() - 1.0).abs() < 1e-15);
    }

    /// The correction filters against the feedforward's coefficients: `C(s)`'s Taylor series
    /// at 0 is `Σ c_n sⁿ` (the polynomial part of the corrected command).
    #[test]
    fn correction_filters_match_the_feedforward() {
        let app = paper::apparatus();
        let profile = crate::command::Profile::quintic(45f64.to_radians(), 1.75).unwrap();
        for c in [Correction::None, Correction::Simple, Correction::Full] {
            let cc = crate::feedforward::CorrectedCommand::new(profile, c, &app).unwrap();
            let tf = correction_tf(c, &app);
            // Taylor coefficients of num/den by long division in ascending powers.
            let (n, d) = (tf.num().coeffs().to_vec(), tf.den().coeffs().to_vec());
            let mut q = [0.0; 8];
            for k in 0..8 {
                let mut r = n.get(k).copied().unwrap_or(0.0);
                for j in 1..=k {
                    r -= d.get(j).copied().unwrap_or(0.0) * q[k - j];
                }
                q[k] = r / d[0];
            }
            for (k, (a, b)) in q.iter().zip(cc.coefficients()).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "{c:?} c_{k}: {a} vs {b}"
                );
            }
        }
    }

    /// The shaped peak against a dense scan of the same function (an independent evaluation:
    /// no derivative): never below the scan, and within the scan's resolution above it.
    #[test]
    fn shaped_peak_against_a_scan() {
        let app = paper::apparatus();
        let wa = app.arm.omega_a_rad_s();
        for kind in [
            crate::shaper::ShaperKind::Zv,
            crate::shaper::ShaperKind::Zvd,
        ] {
            let imp = crate::shaper::design(kind, wa * 0.8, 0.01, 0.05).unwrap();
            for c in [Correction::None, Correction::Simple] {
                let a = analyze(&app, &app, c, &imp).unwrap().command_to_tip;
                let pc = plant_times_correction(&app, c);
                let f = |w: f64| (pc.freq_response(w) * shaper_response(&imp, w)).norm();
                let scan = (0..400_000)
                    .map(|i| 1e-3 * (1e7f64).powf(i as f64 / 400_000.0))
                    .filter(|&w| w <= a.search_range_rad_s[1])
                    .map(f)
                    .fold(0.0f64, f64::max);
                assert!(a.peak.value >= scan * (1.0 - 1e-12), "{kind:?} {c:?}");
                assert!(
                    a.peak.value - scan < 1e-5 * scan,
                    "{kind:?} {c:?}: {} vs {scan}",
                    a.peak.value
                );
                assert!((f(a.peak.omega_rad_s) - a.peak.value).abs() < 1e-14 * a.peak.value);
            }
        }
    }

    fn plant_times_correction(app: &Apparatus, c: Correction) -> Tf {
        app.servo_loop_tf().series(&correction_tf(c, app))
    }

    /// The apparatus' poles are the servo's and the arm's.
    #[test]
    fn poles_are_the_servo_and_the_arm() {
        let app = paper::apparatus();
        let a = analyze(&app, &app, Correction::None, &Impulses::identity()).unwrap();
        assert_eq!(a.apparatus_poles.len(), 4);
        for s in app.servo.poles() {
            assert!(a
                .apparatus_poles
                .iter()
                .any(|p| (p.complex() - s).norm() < 1e-9 * s.norm()));
        }
        assert_eq!(a.position_loop.closed_loop_poles.len(), 2);
    }
}
