use crate::error::{require_in, require_non_negative, require_positive, Number};
use crate::limits::{
    DAMPING_RATIO, DENSITY_KG_PER_M3, LENGTH_M, MASS_KG, NATURAL_FREQUENCY_HZ, PAYLOAD_KG,
    STIFFNESS_N_PER_M, YOUNGS_MODULUS_PA,
};
use crate::lti::{Poly, Tf};
use crate::Error;

/// The arm's first mode as a base-excited mass–spring–dashpot (Eq. 9):
/// `m ÿ + c ẏ + k y = c ẋ + k x`, with `c = 2 ζ_a √(k m)` (the paper's misprinted `ζ_a²` is
/// corrected; only this value gives Eq. 10).
///
/// Transfer function (Eq. 10): `Y/X = F(s) = (1 + 2(ζ_a/ω_a) s) · ω_a²/(s² + 2ζ_aω_a s + ω_a²)`,
/// `ω_a = √(k/m)`.
///
/// ```
/// use flexarm::plant::Arm;
/// let a = Arm::new(0.60, 33.0, 0.01).unwrap(); // the paper's Table
/// assert!((a.omega_a_rad_s() - 7.416).abs() < 1e-3);
/// assert!((a.damping_n_s_per_m() - 2.0 * 0.01 * (33.0f64 * 0.60).sqrt()).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    mass_kg: f64,
    stiffness_n_per_m: f64,
    damping_ratio: f64,
}

impl Arm {
    /// An arm from its modal mass m (kg), stiffness k (N/m) and damping ratio ζ_a.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive mass or stiffness, a negative damping ratio,
    /// non-finite values, or a value outside its range ([`MASS_KG`], [`STIFFNESS_N_PER_M`],
    /// [`DAMPING_RATIO`]). The ranges keep `ω_a = √(k/m)` and `2ζ_aω_a` far below
    /// [`super::MAX_RATE_PER_S`] (still checked, naming `mass_kg` and `damping_ratio`).
    pub fn new(mass_kg: f64, stiffness_n_per_m: f64, damping_ratio: f64) -> Result<Self, Error> {
        let mass_kg = require_positive("mass_kg", mass_kg)?;
        let stiffness_n_per_m = require_positive("stiffness_n_per_m", stiffness_n_per_m)?;
        let damping_ratio = require_non_negative("damping_ratio", damping_ratio)?;
        let arm = Self {
            mass_kg: require_in("mass_kg", mass_kg, MASS_KG)?,
            stiffness_n_per_m: require_in(
                "stiffness_n_per_m",
                stiffness_n_per_m,
                STIFFNESS_N_PER_M,
            )?,
            damping_ratio: require_in("damping_ratio", damping_ratio, DAMPING_RATIO)?,
        };
        let w = arm.omega_a_rad_s();
        super::require_rate("mass_kg", "ω_a = √(k/m)", w)?;
        super::require_rate("damping_ratio", "2ζ_a·ω_a", 2.0 * damping_ratio * w)?;
        Ok(arm)
    }

    /// An arm in the modal form (the scenario's `[arm] natural_frequency_hz`): its mass m (kg),
    /// natural frequency `f_a = ω_a/2π` (Hz) and damping ratio ζ_a, with `k = m·(2π f_a)²`.
    /// The response to the servo's motion (Eq. 10) depends on ω_a and ζ_a alone; m only scales
    /// k and c (the reaction force on the hub, which this model does not feed back).
    ///
    /// ```
    /// use flexarm::plant::Arm;
    /// let a = Arm::from_natural_frequency(0.60, 1.2, 0.01).unwrap();
    /// assert!((a.omega_a_rad_s() / (2.0 * std::f64::consts::PI * 1.2) - 1.0).abs() < 1e-15);
    /// assert!((a.stiffness_n_per_m() - 0.60 * (2.0 * std::f64::consts::PI * 1.2f64).powi(2)).abs() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// As [`Arm::new`]; a non-positive or non-finite frequency, or one outside
    /// [`NATURAL_FREQUENCY_HZ`], names `natural_frequency_hz`, and so does a k it gives outside
    /// [`STIFFNESS_N_PER_M`].
    pub fn from_natural_frequency(
        mass_kg: f64,
        natural_frequency_hz: f64,
        damping_ratio: f64,
    ) -> Result<Self, Error> {
        let f = require_positive("natural_frequency_hz", natural_frequency_hz)?;
        let f = require_in("natural_frequency_hz", f, NATURAL_FREQUENCY_HZ)?;
        let mass_kg = require_positive("mass_kg", mass_kg)?;
        let mass_kg = require_in("mass_kg", mass_kg, MASS_KG)?;
        let w = 2.0 * std::f64::consts::PI * f;
        let k = mass_kg * w * w;
        if !STIFFNESS_N_PER_M.contains(k) {
            return Err(Error::invalid(
                "natural_frequency_hz",
                format!(
                    "gives k = m·(2π f_a)² = {} N/m with mass_kg = {}, outside {} … {} N/m",
                    Number(k),
                    Number(mass_kg),
                    Number(STIFFNESS_N_PER_M.min),
                    Number(STIFFNESS_N_PER_M.max)
                ),
            ));
        }
        Self::new(mass_kg, k, damping_ratio)
    }

    /// m (kg): reflected beam mass plus payload.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// k (N/m).
    pub fn stiffness_n_per_m(&self) -> f64 {
        self.stiffness_n_per_m
    }

    /// ζ_a.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_ratio
    }

    /// c = 2 ζ_a √(k m) (N·s/m).
    pub fn damping_n_s_per_m(&self) -> f64 {
        2.0 * self.damping_ratio * (self.stiffness_n_per_m * self.mass_kg).sqrt()
    }

    /// ω_a = √(k/m) (rad/s).
    pub fn omega_a_rad_s(&self) -> f64 {
        (self.stiffness_n_per_m / self.mass_kg).sqrt()
    }

    /// m/k = 1/ω_a² (s²), the simple correction's coefficient (Eq. 13).
    pub fn inertia_over_stiffness_s2(&self) -> f64 {
        self.mass_kg / self.stiffness_n_per_m
    }

    /// The corner of the arm's lead term (d), ω_a/(2ζ_a) (rad/s); infinite without damping.
    pub fn lead_corner_rad_s(&self) -> f64 {
        self.omega_a_rad_s() / (2.0 * self.damping_ratio)
    }

    /// F(s) = Y/X (Eq. 10), as `(c s + k)/(m s² + c s + k)` normalised by m.
    pub fn tf(&self) -> Tf {
        let w = self.omega_a_rad_s();
        let z = self.damping_ratio;
        Tf::from_polys(
            Poly::new(vec![w * w, 2.0 * z * w]),
            Poly::new(vec![w * w, 2.0 * z * w, 1.0]),
        )
        .expect("positive parameters give a valid transfer function")
    }

    /// The resonance factor (c) of Eq. 17: `ω_a²/(s² + 2ζ_aω_a s + ω_a²)`.
    pub fn resonance_tf(&self) -> Tf {
        let w = self.omega_a_rad_s();
        Tf::from_polys(
            Poly::constant(w * w),
            Poly::new(vec![w * w, 2.0 * self.damping_ratio * w, 1.0]),
        )
        .expect("positive parameters give a valid transfer function")
    }

    /// The lead factor (d) of Eq. 17: `1 + 2(ζ_a/ω_a) s` (improper).
    pub fn lead_tf(&self) -> Tf {
        Tf::polynomial(Poly::new(vec![
            1.0,
            2.0 * self.damping_ratio / self.omega_a_rad_s(),
        ]))
    }
}

/// A uniform cantilever beam with a tip payload, from which the SDOF arm follows (Eqs. 6–8).
///
/// `I = b h³/12`, `k = 3EI/L³`, `ω_1 = (λ_1L)² √(EI/(m̄ L⁴))` with `λ_1L = 1.8751` and
/// `m̄ = ρ b h`, reflected mass `m_r = k/ω_1²`, and `m = m_r + M`.
///
/// ```
/// use flexarm::plant::Beam;
/// // The paper's beam: 25.4 × 3.175 mm 6061-T6, 743 mm, with a 0.56 kg payload.
/// let b = Beam { length_m: 0.743, width_m: 0.0254, thickness_m: 0.003175,
///                youngs_modulus_pa: 68.9e9, density_kg_per_m3: 2700.0, payload_kg: 0.56 };
/// let arm = b.arm(0.01).unwrap();
/// assert!((arm.stiffness_n_per_m() - 33.0).abs() / 33.0 < 0.05);
/// assert!((arm.mass_kg() - 0.60).abs() < 0.01);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Effective length L (m).
    pub length_m: f64,
    /// Width b (m).
    pub width_m: f64,
    /// Thickness h, in the bending direction (m).
    pub thickness_m: f64,
    /// Young's modulus E (Pa).
    pub youngs_modulus_pa: f64,
    /// Density ρ (kg/m³).
    pub density_kg_per_m3: f64,
    /// Payload M concentrated at the tip (kg).
    pub payload_kg: f64,
}

/// `λ_1 L` for the first mode of a clamped-free beam.
pub const LAMBDA1_L: f64 = 1.8751;

impl Beam {
    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad field: not finite, not positive (the
    /// payload: negative), or outside its range ([`LENGTH_M`] for the three dimensions,
    /// [`YOUNGS_MODULUS_PA`], [`DENSITY_KG_PER_M3`], [`PAYLOAD_KG`]).
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v, range) in [
            ("length_m", self.length_m, LENGTH_M),
            ("width_m", self.width_m, LENGTH_M),
            ("thickness_m", self.thickness_m, LENGTH_M),
            (
                "youngs_modulus_pa",
                self.youngs_modulus_pa,
                YOUNGS_MODULUS_PA,
            ),
            (
                "density_kg_per_m3",
                self.density_kg_per_m3,
                DENSITY_KG_PER_M3,
            ),
        ] {
            require_in(name, require_positive(name, v)?, range)?;
        }
        require_in(
            "payload_kg",
            require_non_negative("payload_kg", self.payload_kg)?,
            PAYLOAD_KG,
        )?;
        Ok(())
    }

    /// Second moment of area I = b h³/12 (m⁴).
    pub fn second_moment_m4(&self) -> f64 {
        self.width_m * self.thickness_m.powi(3) / 12.0
    }

    /// Mass per unit length m̄ = ρ b h (kg/m).
    pub fn mass_per_length_kg_per_m(&self) -> f64 {
        self.density_kg_per_m3 * self.width_m * self.thickness_m
    }

    /// Tip stiffness k = 3EI/L³ (N/m), Eq. 7.
    pub fn stiffness_n_per_m(&self) -> f64 {
        3.0 * self.youngs_modulus_pa * self.second_moment_m4() / self.length_m.powi(3)
    }

    /// The bare beam's first natural frequency ω_1 (rad/s), Eq. 6.
    pub fn bare_omega_1_rad_s(&self) -> f64 {
        LAMBDA1_L.powi(2)
            * (self.youngs_modulus_pa * self.second_moment_m4()
                / (self.mass_per_length_kg_per_m() * self.length_m.powi(4)))
            .sqrt()
    }

    /// The beam mass reflected in the first mode, m_r = k/ω_1² (kg), Eq. 8.
    pub fn reflected_mass_kg(&self) -> f64 {
        self.stiffness_n_per_m() / self.bare_omega_1_rad_s().powi(2)
    }

    /// The beam's plain numbers for the modal model ([`super::ModalBeam`]): `EI`, `ρbh`, the
    /// payload as the tip mass, and the payload's rotary inertia `tip_inertia_kg_m2`.
    pub fn section(&self, tip_inertia_kg_m2: f64) -> super::BeamSection {
        super::BeamSection {
            length_m: self.length_m,
            flexural_rigidity_n_m2: self.youngs_modulus_pa * self.second_moment_m4(),
            mass_per_length_kg_per_m: self.mass_per_length_kg_per_m(),
            tip_mass_kg: self.payload_kg,
            tip_inertia_kg_m2,
        }
    }

    /// The SDOF arm: m = m_r + M, k = 3EI/L³, with damping ratio `damping_ratio`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad field or damping ratio; naming `beam` when the
    /// fields are valid one by one but the arm they make is not (a mass or stiffness that is not
    /// finite, e.g. a 10³⁰⁰ m beam — found by fuzzing — or a mode above
    /// [`super::MAX_RATE_PER_S`]).
    pub fn arm(&self, damping_ratio: f64) -> Result<Arm, Error> {
        self.validate()?;
        require_non_negative("damping_ratio", damping_ratio)?;
        let (m, k) = (
            self.reflected_mass_kg() + self.payload_kg,
            self.stiffness_n_per_m(),
        );
        Arm::new(m, k, damping_ratio).map_err(|e| {
            // The user gave the beam, not m and k: say which derived value is out of its
            // range and which of the beam's keys move it.
            let reason = match e {
                Error::InvalidParameter { name, reason } => match name.as_str() {
                    "mass_kg" => format!(
                        "its mass m = m_r + payload {reason}, the range of `arm.mass_kg`: the \
                         beam's reflected mass m_r ≈ 0.24 ρ·b·h·L grows with \
                         `density_kg_per_m3`, `width_m`, `thickness_m` and `length_m`; change \
                         those or `payload_kg`"
                    ),
                    "stiffness_n_per_m" => format!(
                        "its stiffness k = 3EI/L³ = E·b·h³/(4L³) {reason}, the range of \
                         `arm.stiffness_n_per_m`: a shorter, thicker, wider or stiffer beam \
                         (`length_m`, `thickness_m`, `width_m`, `youngs_modulus_pa`) raises k"
                    ),
                    _ => format!("`{name}` {reason}"),
                },
                other => other.to_string(),
            };
            Error::invalid(
                "beam",
                format!(
                    "its dimensions give the arm m = {} kg, k = {} N/m; {reason}",
                    Number(m),
                    Number(k)
                ),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_tf_is_eq10() {
        let a = Arm::new(0.6, 33.0, 0.01).unwrap();
        // F = (c s + k)/(m s² + c s + k) at any s.
        let (m, c, k) = (a.mass_kg(), a.damping_n_s_per_m(), a.stiffness_n_per_m());
        for w in [0.5, 7.4, 30.0] {
            let s = crate::lti::Complex::new(0.0, w);
            let direct = (s * c + k) / (s * s * m + s * c + k);
            assert!((a.tf().eval(s) - direct).norm() < 1e-12 * direct.norm());
            let product = a.resonance_tf().series(&a.lead_tf()).eval(s);
            assert!((product - direct).norm() < 1e-12 * direct.norm());
        }
        assert!((a.lead_corner_rad_s() - 370.8).abs() < 0.1);
    }

    #[test]
    fn beam_values_from_the_notes() {
        let b = Beam {
            length_m: 0.743,
            width_m: 0.0254,
            thickness_m: 0.003175,
            youngs_modulus_pa: 68.9e9,
            density_kg_per_m3: 2700.0,
            payload_kg: 0.0,
        };
        // Notes: I ≈ 6.78e-11 m⁴, k ≈ 34 N/m, ω_1 ≈ 29.5 rad/s, m_r ≈ 0.039 kg.
        assert!((b.second_moment_m4() - 6.78e-11).abs() < 0.01e-11);
        assert!((b.stiffness_n_per_m() - 34.0).abs() < 0.5);
        assert!((b.bare_omega_1_rad_s() - 29.5).abs() < 0.3);
        assert!((b.reflected_mass_kg() - 0.039).abs() < 0.002);
        let mut bad = b;
        bad.thickness_m = -1.0;
        assert!(bad.arm(0.01).is_err());
    }
}
