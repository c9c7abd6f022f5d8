//! Performance metrics of a simulated run (reported in degrees and seconds, as in
//! `metrics.json`).

/// The metrics of one run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Largest command − servo while the command cruises at constant speed (deg).
    pub velocity_lag_deg: f64,
    /// Largest arm excursion beyond the target (deg).
    pub overshoot_deg: f64,
    /// From t = 0 until the arm stays within the settling band of the target (s); `None` if it
    /// never settles within the run.
    pub settling_time_s: Option<f64>,
    /// Half the arm's peak-to-peak over the last second of the run, after the command ended (deg).
    pub residual_vibration_deg: f64,
    /// Largest corrected command (deg).
    pub peak_command_deg: f64,
    /// Largest |arm − command| (deg).
    pub max_tracking_error_deg: f64,
}
