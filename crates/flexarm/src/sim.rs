//! Exact simulation of the apparatus under a scenario.

use crate::lti::{Continuous, StateSpace};
use crate::scenario::Scenario;
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// One simulated run, sampled at `t_k = k·step_s`, `k = 0 ..= n` (all angles in rad).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimResult {
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// The desired motion y_c (rad).
    pub command_rad: Vec<f64>,
    /// What is sent to the servo after conditioning (rad); the right-hand limit at a jump.
    pub corrected_command_rad: Vec<f64>,
    /// Servo (hub) position x (rad).
    pub servo_rad: Vec<f64>,
    /// Arm-tip position y (rad).
    pub arm_rad: Vec<f64>,
}

/// Simulates a scenario exactly (matrix exponential, command linear between samples).
///
/// # Errors
/// Propagates invalid settings.
pub fn simulate(s: &Scenario) -> Result<SimResult, Error> {
    let (a, b) = s.plant.servo_loop_matrices();
    let ss = StateSpace::<Continuous>::new(
        DMatrix::from_column_slice(4, 4, a.as_slice()),
        DMatrix::from_column_slice(4, 1, b.as_slice()),
        DMatrix::identity(4, 4),
        DMatrix::zeros(4, 1),
    )?;
    let h = s.simulation.step_s;
    let n = s.n_intervals();
    let foh = ss.discretize_foh(h)?;
    let p = s.command;
    let xs = foh.simulate_states(&DVector::zeros(4), n, |k| {
        (
            p.eval(k as f64 * h).position,
            p.eval_left((k + 1) as f64 * h).position,
        )
    })?;
    let t_s: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    let command_rad: Vec<f64> = t_s.iter().map(|&t| p.eval(t).position).collect();
    Ok(SimResult {
        corrected_command_rad: command_rad.clone(),
        command_rad,
        servo_rad: xs.row(0).iter().copied().collect(),
        arm_rad: xs.row(2).iter().copied().collect(),
        t_s,
    })
}
