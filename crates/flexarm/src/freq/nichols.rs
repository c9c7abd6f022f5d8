//! The Nichols chart's data: the open loop as gain (dB) against unwrapped phase (deg), and the
//! sensitivity contour `|1 + L| = 1/Ms` in the same coordinates.
//!
//! The contour is the circle `L = −1 + (1/Ms) e^{jφ}` mapped to `(∠L, 20 log₁₀|L|)` with the
//! phase on the branch `(−360°, 0°]` around −180°, so it is one closed curve around the
//! critical point `(−180°, 0 dB)` when `Ms > 1` (the circle does not reach L = 0); for
//! `Ms ≤ 1` the circle contains the origin, the contour runs off to −∞ dB and none is given.
//! The loop touches the contour where `|S|` attains Ms and stays outside it elsewhere.
//!
//! ```
//! let c = flexarm::freq::nichols::m_contour(2.0, 721).unwrap();
//! // |1 + L| = 1/2: the contour's top is L = −1.5 (3.52 dB), its bottom L = −0.5 (−6.02 dB).
//! let top = c.gain_db.iter().cloned().fold(f64::MIN, f64::max);
//! let bottom = c.gain_db.iter().cloned().fold(f64::MAX, f64::min);
//! assert!((top - 20.0 * 1.5f64.log10()).abs() < 1e-12);
//! assert!((bottom - 20.0 * 0.5f64.log10()).abs() < 1e-12);
//! ```

use crate::lti::Complex;

/// A curve on the Nichols chart.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NicholsCurve {
    /// Unwrapped phase (deg).
    pub phase_deg: Vec<f64>,
    /// Gain (dB).
    pub gain_db: Vec<f64>,
}

/// The contour `|1 + L| = 1/ms` sampled at `n` points (closed: the last equals the first),
/// around the critical point at −180°; `None` for `ms ≤ 1`, a non-finite `ms` or `n < 3`.
pub fn m_contour(ms: f64, n: usize) -> Option<NicholsCurve> {
    if !(ms.is_finite() && ms > 1.0) || n < 3 {
        return None;
    }
    let r = 1.0 / ms;
    let mut out = NicholsCurve {
        phase_deg: Vec::with_capacity(n),
        gain_db: Vec::with_capacity(n),
    };
    for i in 0..n {
        let phi = std::f64::consts::TAU * i as f64 / (n - 1) as f64;
        let l = Complex::new(-1.0, 0.0) + Complex::from_polar(r, phi);
        let mut ph = l.arg();
        if ph > 0.0 {
            ph -= std::f64::consts::TAU;
        }
        out.phase_deg.push(ph.to_degrees());
        out.gain_db.push(20.0 * l.norm().log10());
    }
    Some(out)
}

/// The open loop's response as a Nichols curve (gain in dB; a zero magnitude gives a
/// non-finite gain, which plots skip).
pub fn curve(r: &super::FrequencyResponse) -> NicholsCurve {
    NicholsCurve {
        phase_deg: r.phase_deg.clone(),
        gain_db: r.magnitude.iter().map(|m| 20.0 * m.log10()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every contour point satisfies |1 + L| = 1/Ms when mapped back.
    #[test]
    fn contour_is_the_sensitivity_level() {
        for ms in [1.1, 1.27, 2.0, 6.0] {
            let c = m_contour(ms, 101).unwrap();
            for (p, g) in c.phase_deg.iter().zip(&c.gain_db) {
                let l = Complex::from_polar(10f64.powf(g / 20.0), p.to_radians());
                assert!(((1.0 + l).norm() - 1.0 / ms).abs() < 1e-12);
                assert!(*p > -360.0 && *p <= 0.0);
            }
        }
        assert!(m_contour(1.0, 101).is_none());
        assert!(m_contour(f64::NAN, 101).is_none());
    }
}
