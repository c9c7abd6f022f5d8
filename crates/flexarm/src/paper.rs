//! The paper's apparatus and design values, in one place: the built-in default everywhere, and
//! the canonical system with known answers shared by tests, examples and docs.
//!
//! Every number here is the paper's (its Table, Eqs. 18–20 and Figs. 4–13); nothing else in the
//! library writes one of them down.

use crate::plant::{Apparatus, Arm, Beam, Servo};

/// τ_d of the paper's Table (s).
pub const TIME_CONSTANT_S: f64 = 0.005;
/// G of the paper's Table (1/s).
pub const GAIN_PER_S: f64 = 3.40;
/// Reflected arm mass plus payload of the paper's Table (kg).
pub const MASS_KG: f64 = 0.60;
/// Spring constant of the paper's Table (N/m).
pub const STIFFNESS_N_PER_M: f64 = 33.0;
/// Arm damping ratio of the paper's Table.
pub const DAMPING_RATIO: f64 = 0.01;

/// The double lead's coefficient a of Eq. 18 and Fig. 11 (s).
pub const LEAD_S: f64 = 0.2;
/// The forward P-D coefficient a₁ of Eq. 19 and Fig. 13 (s).
pub const PD_S: f64 = 0.2;
/// The feedback P-D² coefficient a₂ of Eq. 20 and Fig. 13 (s²).
pub const PD2_S2: f64 = 0.04;

/// The motion of Figs. 4–8: 45 deg (in rad).
pub const DISTANCE_RAD: f64 = 45.0 * crate::RAD_PER_DEG;
/// The motion time of Figs. 4–8 (s).
pub const MOTION_DURATION_S: f64 = 1.75;
/// The quadratic spline's acceleration of Fig. 4 (rad/s²): 120 deg/s².
pub const SPLINE_ACCELERATION_RAD_S2: f64 = 120.0 * crate::RAD_PER_DEG;
/// The tip-feedback ramp of Figs. 11 and 13 (s): 45 deg in 1.5 s.
pub const RAMP_DURATION_S: f64 = 1.5;

/// The servo of the paper's Table.
pub fn servo() -> Servo {
    Servo::new(TIME_CONSTANT_S, GAIN_PER_S).expect("the Table's values are valid")
}

/// The arm of the paper's Table.
pub fn arm() -> Arm {
    Arm::new(MASS_KG, STIFFNESS_N_PER_M, DAMPING_RATIO).expect("the Table's values are valid")
}

/// The apparatus of the paper's Table — the built-in default everywhere.
///
/// ```
/// let app = flexarm::paper::apparatus();
/// assert!((app.arm.omega_a_rad_s() - 7.416).abs() < 1e-3); // √(33/0.6) rad/s
/// ```
pub fn apparatus() -> Apparatus {
    Apparatus {
        servo: servo(),
        arm: arm(),
    }
}

/// The paper's beam (25.4 × 3.175 mm 6061-T6 aluminium, 743 mm effective length, handbook
/// E = 68.9 GPa and ρ = 2700 kg/m³) with the 0.56 kg payload the Table's 0.60 kg implies.
pub fn beam() -> Beam {
    Beam {
        length_m: 0.743,
        width_m: 0.0254,
        thickness_m: 0.003175,
        youngs_modulus_pa: 68.9e9,
        density_kg_per_m3: 2700.0,
        payload_kg: 0.56,
    }
}
