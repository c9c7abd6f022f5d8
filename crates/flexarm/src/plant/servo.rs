use crate::error::{require_in, require_positive};
use crate::limits::{GAIN_PER_S, INTERNAL_GAIN, TIME_CONSTANT_S};
use crate::lti::{Complex, Poly, Tf};
use crate::Error;

/// The velocity drive with its position loop (Eqs. 1–4).
///
/// The drive is first order, `τ_d ω̇ + ω = K_d v_c`; closing the position loop with gain
/// `G = K_p K_d r` gives `X/X_c = G/(τ_d s² + s + G) = ω_d²/(s² + 2ζ_dω_d s + ω_d²)` with
/// `ω_d = √(G/τ_d)` and `ζ_d = 1/(2√(G τ_d))`.
///
/// ```
/// use flexarm::plant::Servo;
/// let s = Servo::new(0.005, 3.40).unwrap(); // the paper's Table
/// assert!((s.omega_d_rad_s() / (2.0 * std::f64::consts::PI) - 4.15).abs() < 0.005);
/// assert!((s.zeta_d() - 3.83).abs() < 0.005);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Servo {
    time_constant_s: f64,
    gain_per_s: f64,
}

/// The drive's internal parameters, from which `τ_d` and `K_d` follow (Eq. 1):
/// `τ_d = τ_m/(1 + K_a K_m H)`, `K_d = K_a K_m/(1 + K_a K_m H)`, and `G = K_p K_d r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoInternals {
    /// Mechanical time constant of the motor τ_m (s).
    pub motor_time_constant_s: f64,
    /// Preamplifier gain K_a (V/V).
    pub amplifier_gain: f64,
    /// Motor gain K_m (rad/s per V).
    pub motor_gain_rad_per_v_s: f64,
    /// Tachogenerator coefficient H (V per rad/s).
    pub tacho_v_s_per_rad: f64,
    /// Position gain K_p (V per rad).
    pub position_gain_v_per_rad: f64,
    /// Transmission ratio r (output rad per motor rad).
    pub transmission_ratio: f64,
}

impl Servo {
    /// A servo from the closed-loop drive time constant τ_d (s) and overall gain G (1/s).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for non-positive or non-finite values, a time constant
    /// outside [`TIME_CONSTANT_S`] or a gain outside [`GAIN_PER_S`] (which keep the rates
    /// `1/τ_d` and `G` far below [`super::MAX_RATE_PER_S`], still checked).
    pub fn new(time_constant_s: f64, gain_per_s: f64) -> Result<Self, Error> {
        let time_constant_s = require_positive("time_constant_s", time_constant_s)?;
        let gain_per_s = require_positive("gain_per_s", gain_per_s)?;
        require_in("time_constant_s", time_constant_s, TIME_CONSTANT_S)?;
        require_in("gain_per_s", gain_per_s, GAIN_PER_S)?;
        super::require_rate("time_constant_s", "1/τ_d", 1.0 / time_constant_s)?;
        super::require_rate("gain_per_s", "G", gain_per_s)?;
        Ok(Self {
            time_constant_s,
            gain_per_s,
        })
    }

    /// A servo from the drive's internal parameters (Eq. 1).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first non-positive, non-finite or out-of-range
    /// parameter (the motor's time constant in [`TIME_CONSTANT_S`], the gains and the ratio in
    /// [`INTERNAL_GAIN`]); naming `servo` when each is valid but the τ_d or G they give is not
    /// ([`Servo::new`]).
    pub fn from_internals(p: &ServoInternals) -> Result<Self, Error> {
        let ranged = |name: &str, v: f64, range| -> Result<f64, Error> {
            require_in(name, require_positive(name, v)?, range)
        };
        let tm = ranged(
            "motor_time_constant_s",
            p.motor_time_constant_s,
            TIME_CONSTANT_S,
        )?;
        let ka = ranged("amplifier_gain", p.amplifier_gain, INTERNAL_GAIN)?;
        let km = ranged(
            "motor_gain_rad_per_v_s",
            p.motor_gain_rad_per_v_s,
            INTERNAL_GAIN,
        )?;
        let h = ranged("tacho_v_s_per_rad", p.tacho_v_s_per_rad, INTERNAL_GAIN)?;
        let kp = ranged(
            "position_gain_v_per_rad",
            p.position_gain_v_per_rad,
            INTERNAL_GAIN,
        )?;
        let r = ranged("transmission_ratio", p.transmission_ratio, INTERNAL_GAIN)?;
        let loop_gain = 1.0 + ka * km * h;
        let tau_d = tm / loop_gain;
        let k_d = ka * km / loop_gain;
        let g = kp * k_d * r;
        Self::new(tau_d, g).map_err(|e| {
            let reason = match e {
                Error::InvalidParameter { name, reason } => format!("`{name}` {reason}"),
                other => other.to_string(),
            };
            Error::invalid(
                "servo",
                format!(
                    "the internal parameters give τ_d = {} s and G = {} 1/s, which is not \
                     valid: {reason}",
                    crate::error::Number(tau_d),
                    crate::error::Number(g)
                ),
            )
        })
    }

    /// τ_d (s).
    pub fn time_constant_s(&self) -> f64 {
        self.time_constant_s
    }

    /// G = K_p K_d r (1/s).
    pub fn gain_per_s(&self) -> f64 {
        self.gain_per_s
    }

    /// ω_d = √(G/τ_d) (rad/s).
    pub fn omega_d_rad_s(&self) -> f64 {
        (self.gain_per_s / self.time_constant_s).sqrt()
    }

    /// ζ_d = 1/(2√(G τ_d)).
    pub fn zeta_d(&self) -> f64 {
        0.5 / (self.gain_per_s * self.time_constant_s).sqrt()
    }

    /// The position loop's poles, roots of `τ_d s² + s + G`:
    /// `(−1 ± √(1 − 4Gτ_d))/(2τ_d)`.
    pub fn poles(&self) -> [Complex; 2] {
        let (t, g) = (self.time_constant_s, self.gain_per_s);
        let disc = 1.0 - 4.0 * g * t;
        if disc >= 0.0 {
            let r = disc.sqrt();
            // The small root without cancellation: −2G/(1 + √disc).
            [
                Complex::new(-2.0 * g / (1.0 + r), 0.0),
                Complex::new(-(1.0 + r) / (2.0 * t), 0.0),
            ]
        } else {
            let im = (-disc).sqrt() / (2.0 * t);
            [
                Complex::new(-1.0 / (2.0 * t), im),
                Complex::new(-1.0 / (2.0 * t), -im),
            ]
        }
    }

    /// The steady-state lag of the position loop behind a command moving at constant speed:
    /// `E_ss = v/G` (so `1/G` seconds — deg of lag per deg/s).
    pub fn velocity_lag_s(&self) -> f64 {
        1.0 / self.gain_per_s
    }

    /// `X/X_c = G/(τ_d s² + s + G)` (Eq. 2).
    pub fn position_loop_tf(&self) -> Tf {
        Tf::from_polys(
            Poly::constant(self.gain_per_s),
            Poly::new(vec![self.gain_per_s, 1.0, self.time_constant_s]),
        )
        .expect("positive parameters give a valid transfer function")
    }

    /// The drive alone as a position actuator, `X/U = 1/(s(1 + τ_d s))` (factors (b) and (a)/G
    /// of Eq. 17): velocity command in, position out.
    pub fn velocity_drive_tf(&self) -> Tf {
        Tf::from_polys(
            Poly::constant(1.0),
            Poly::new(vec![0.0, 1.0, self.time_constant_s]),
        )
        .expect("positive parameters give a valid transfer function")
    }

    /// The same servo with another overall gain.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite gain.
    pub fn with_gain(&self, gain_per_s: f64) -> Result<Self, Error> {
        Self::new(self.time_constant_s, gain_per_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poles_are_roots_of_the_characteristic_polynomial() {
        let s = Servo::new(0.005, 3.4).unwrap();
        let p = s.poles();
        // Paper notes: about −196.5 and −3.46 rad/s.
        assert!((p[0].re + 3.46).abs() < 0.01, "{p:?}");
        assert!((p[1].re + 196.5).abs() < 0.1, "{p:?}");
        let tf = s.position_loop_tf();
        for z in p {
            assert!(tf.den().eval_complex(z).norm() < 1e-9);
        }
    }

    #[test]
    fn internals_give_tau_and_gain() {
        let p = ServoInternals {
            motor_time_constant_s: 0.05,
            amplifier_gain: 10.0,
            motor_gain_rad_per_v_s: 3.0,
            tacho_v_s_per_rad: 0.3,
            position_gain_v_per_rad: 2.0,
            transmission_ratio: 0.01,
        };
        let s = Servo::from_internals(&p).unwrap();
        // 1 + K_a K_m H = 10 → τ_d = 0.005, K_d = 3, G = 2·3·0.01 = 0.06.
        assert!((s.time_constant_s() - 0.005).abs() < 1e-15);
        assert!((s.gain_per_s() - 0.06).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_values() {
        assert!(Servo::new(0.0, 1.0).is_err());
        assert!(Servo::new(0.1, f64::NAN).is_err());
    }
}
