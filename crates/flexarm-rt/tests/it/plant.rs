//! A reference simulation of the paper's plant for the tests (std side, RK4).
//!
//! Servo `τ_d ẍ + ẋ = u` (velocity command u) or its position loop `u = G (x_c − x)`; arm
//! `m ÿ + c ẏ + k y = c ẋ + k x`, `c = 2ζ_a√(km)`. State `[x, ẋ, y, ẏ]`.

use flexarm_rt::ServoArm;

/// The plant state `[x, ẋ, y, ẏ]` (rad, rad/s).
pub type State = [f64; 4];

fn deriv(p: &ServoArm, s: &State, u: f64) -> (State, f64) {
    let (m, k) = (p.mass_kg, p.stiffness_n_per_m);
    let c = 2.0 * p.damping_ratio * (k * m).sqrt();
    let xdd = (u - s[1]) / p.time_constant_s;
    let ydd = (c * (s[1] - s[3]) + k * (s[0] - s[2])) / m;
    ([s[1], xdd, s[3], ydd], ydd)
}

/// One RK4 step of length `h` with the velocity command `u` held.
pub fn step_velocity(p: &ServoArm, s: &mut State, u: f64, h: f64) {
    let add = |a: &State, b: &State, f: f64| {
        [
            a[0] + f * b[0],
            a[1] + f * b[1],
            a[2] + f * b[2],
            a[3] + f * b[3],
        ]
    };
    let (k1, _) = deriv(p, s, u);
    let (k2, _) = deriv(p, &add(s, &k1, h / 2.0), u);
    let (k3, _) = deriv(p, &add(s, &k2, h / 2.0), u);
    let (k4, _) = deriv(p, &add(s, &k3, h), u);
    for i in 0..4 {
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// One RK4 step of the position loop `u = G (x_c − x)` with `x_c(t)` given at the step's start,
/// middle and end.
pub fn step_position(p: &ServoArm, s: &mut State, xc: [f64; 3], h: f64) {
    let g = p.gain_per_s;
    let add = |a: &State, b: &State, f: f64| {
        [
            a[0] + f * b[0],
            a[1] + f * b[1],
            a[2] + f * b[2],
            a[3] + f * b[3],
        ]
    };
    let (k1, _) = deriv(p, s, g * (xc[0] - s[0]));
    let s2 = add(s, &k1, h / 2.0);
    let (k2, _) = deriv(p, &s2, g * (xc[1] - s2[0]));
    let s3 = add(s, &k2, h / 2.0);
    let (k3, _) = deriv(p, &s3, g * (xc[1] - s3[0]));
    let s4 = add(s, &k3, h);
    let (k4, _) = deriv(p, &s4, g * (xc[2] - s4[0]));
    for i in 0..4 {
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The tip acceleration `ÿ` of a state (what the accelerometer reads).
pub fn tip_acceleration(p: &ServoArm, s: &State) -> f64 {
    deriv(p, s, 0.0).1
}
