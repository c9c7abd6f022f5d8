//! Canonical systems with known answers, shared by tests, examples and docs.

use crate::plant::{Apparatus, Arm, Beam, Servo};

/// τ_d of the paper's Table (s).
pub const PAPER_TIME_CONSTANT_S: f64 = 0.005;
/// G of the paper's Table (1/s).
pub const PAPER_GAIN_PER_S: f64 = 3.40;
/// Reflected arm mass plus payload of the paper's Table (kg).
pub const PAPER_MASS_KG: f64 = 0.60;
/// Spring constant of the paper's Table (N/m).
pub const PAPER_STIFFNESS_N_PER_M: f64 = 33.0;
/// Arm damping ratio of the paper's Table.
pub const PAPER_DAMPING_RATIO: f64 = 0.01;

/// The servo of the paper's Table.
pub fn paper_servo() -> Servo {
    Servo::new(PAPER_TIME_CONSTANT_S, PAPER_GAIN_PER_S).expect("the Table's values are valid")
}

/// The arm of the paper's Table.
pub fn paper_arm() -> Arm {
    Arm::new(PAPER_MASS_KG, PAPER_STIFFNESS_N_PER_M, PAPER_DAMPING_RATIO)
        .expect("the Table's values are valid")
}

/// The apparatus of the paper's Table — the built-in default everywhere.
pub fn paper_apparatus() -> Apparatus {
    Apparatus {
        servo: paper_servo(),
        arm: paper_arm(),
    }
}

/// The paper's beam (25.4 × 3.175 mm 6061-T6 aluminium, 743 mm effective length, handbook
/// E = 68.9 GPa and ρ = 2700 kg/m³) with the 0.56 kg payload the Table's 0.60 kg implies.
pub fn paper_beam() -> Beam {
    Beam {
        length_m: 0.743,
        width_m: 0.0254,
        thickness_m: 0.003175,
        youngs_modulus_pa: 68.9e9,
        density_kg_per_m3: 2700.0,
        payload_kg: 0.56,
    }
}
