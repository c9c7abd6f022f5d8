//! The result of a simulation: sampled columns of time and the four angles. A leaf of the
//! layers (it uses only the error type), shared by every engine and every consumer.

use crate::Error;

/// One simulated run, sampled at `t_k = k·step_s`, `k = 0 ..= n` (all angles in rad).
///
/// The five columns live in one allocation of `5·len` values, back to back (column-major):
/// one large block instead of five smaller ones, so that the allocator serves it from (and
/// returns it to) memory it keeps, instead of growing the heap and trimming it again on
/// every run, which costs a page fault per page on the next one. Read a column with its
/// accessor ([`SimResult::t_s`], …); producers size the result with [`SimResult::resize`]
/// and write through [`SimResult::columns_mut`].
#[derive(Clone, Default, PartialEq)]
pub struct SimResult {
    /// `t_s`, `command_rad`, `corrected_command_rad`, `servo_rad`, `arm_rad`, each `len`
    /// long; always exactly `5·len` values (so equality is equality of the columns).
    data: Vec<f64>,
    len: usize,
    /// The largest |ẋ| (rad/s) of the hub over the samples, where the engine that wrote the
    /// result knows it from its state (the exact engine); `None` otherwise.
    peak_servo_velocity_rad_s: Option<f64>,
}

/// The five columns of a [`SimResult`], writable (from [`SimResult::columns_mut`]); each is
/// [`SimResult::len`] long.
#[derive(Debug)]
pub struct Columns<'a> {
    /// Sample times (s).
    pub t_s: &'a mut [f64],
    /// The desired motion y_c (rad).
    pub command_rad: &'a mut [f64],
    /// What is sent to the servo after conditioning (rad); the right-hand limit at a jump.
    pub corrected_command_rad: &'a mut [f64],
    /// Servo (hub) position x (rad).
    pub servo_rad: &'a mut [f64],
    /// Arm-tip position y (rad).
    pub arm_rad: &'a mut [f64],
}

// The columns' order in `SimResult::data`.
const T_S: usize = 0;
const COMMAND: usize = 1;
const CORRECTED: usize = 2;
const SERVO: usize = 3;
const ARM: usize = 4;

impl SimResult {
    /// A result from its five columns (copied into one allocation).
    ///
    /// ```
    /// use flexarm::response::SimResult;
    /// let r = SimResult::from_columns(&[0.0, 0.1], &[1.0; 2], &[1.0; 2], &[0.5, 0.6], &[0.4, 0.7]).unwrap();
    /// assert_eq!(r.len(), 2);
    /// assert_eq!(r.arm_rad(), &[0.4, 0.7]);
    /// assert!(SimResult::from_columns(&[0.0], &[1.0], &[1.0], &[0.5], &[]).is_err());
    /// ```
    ///
    /// # Errors
    /// [`Error::Dimension`] when a column's length differs from `t_s`'s (naming the column).
    pub fn from_columns(
        t_s: &[f64],
        command_rad: &[f64],
        corrected_command_rad: &[f64],
        servo_rad: &[f64],
        arm_rad: &[f64],
    ) -> Result<Self, Error> {
        let n = t_s.len();
        for (name, column) in [
            ("command_rad", command_rad),
            ("corrected_command_rad", corrected_command_rad),
            ("servo_rad", servo_rad),
            ("arm_rad", arm_rad),
        ] {
            if column.len() != n {
                return Err(Error::Dimension {
                    what: format!("SimResult::{name}"),
                    expected: n,
                    got: column.len(),
                });
            }
        }
        let mut data = Vec::with_capacity(5 * n);
        for column in [t_s, command_rad, corrected_command_rad, servo_rad, arm_rad] {
            data.extend_from_slice(column);
        }
        Ok(Self {
            data,
            len: n,
            peak_servo_velocity_rad_s: None,
        })
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    fn column(&self, i: usize) -> &[f64] {
        &self.data[i * self.len..(i + 1) * self.len]
    }

    /// Sample times (s).
    #[inline]
    pub fn t_s(&self) -> &[f64] {
        self.column(T_S)
    }

    /// The desired motion y_c (rad).
    #[inline]
    pub fn command_rad(&self) -> &[f64] {
        self.column(COMMAND)
    }

    /// What is sent to the servo after conditioning (rad); the right-hand limit at a jump.
    #[inline]
    pub fn corrected_command_rad(&self) -> &[f64] {
        self.column(CORRECTED)
    }

    /// Servo (hub) position x (rad).
    #[inline]
    pub fn servo_rad(&self) -> &[f64] {
        self.column(SERVO)
    }

    /// Arm-tip position y (rad).
    #[inline]
    pub fn arm_rad(&self) -> &[f64] {
        self.column(ARM)
    }

    /// The largest hub speed |ẋ| over the samples (rad/s), from the simulated state — not a
    /// difference of the hub column; `None` for results that do not carry it (the
    /// sampled-data run, results built from columns).
    pub fn peak_servo_velocity_rad_s(&self) -> Option<f64> {
        self.peak_servo_velocity_rad_s
    }

    /// Sets [`SimResult::peak_servo_velocity_rad_s`] (for producers; after writing the columns).
    pub fn set_peak_servo_velocity_rad_s(&mut self, v: Option<f64>) {
        self.peak_servo_velocity_rad_s = v;
    }

    /// The five columns, writable (for producers: size first with [`SimResult::resize`]).
    ///
    /// ```
    /// let mut r = flexarm::response::SimResult::default();
    /// r.resize(3);
    /// let c = r.columns_mut();
    /// c.t_s.copy_from_slice(&[0.0, 0.5, 1.0]);
    /// c.arm_rad[2] = 0.25;
    /// assert_eq!(r.t_s()[1], 0.5);
    /// assert_eq!(r.arm_rad(), &[0.0, 0.0, 0.25]);
    /// ```
    pub fn columns_mut(&mut self) -> Columns<'_> {
        let n = self.len;
        let (t_s, rest) = self.data.split_at_mut(n);
        let (command_rad, rest) = rest.split_at_mut(n);
        let (corrected_command_rad, rest) = rest.split_at_mut(n);
        let (servo_rad, arm_rad) = rest.split_at_mut(n);
        Columns {
            t_s,
            command_rad,
            corrected_command_rad,
            servo_rad,
            arm_rad,
        }
    }

    /// `Ok` when every sample of every column is finite.
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming the first column and time with a NaN or an infinity.
    pub fn check_finite(&self) -> Result<(), Error> {
        let names = [
            "command_rad",
            "corrected_command_rad",
            "servo_rad",
            "arm_rad",
        ];
        let columns = [
            self.command_rad(),
            self.corrected_command_rad(),
            self.servo_rad(),
            self.arm_rad(),
        ];
        for (name, column) in names.iter().zip(columns) {
            if let Some(k) = column.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: format!("the simulated `{name}` at t = {} s", self.t_s()[k]),
                    reason: "the run overflowed f64: the scenario's values (rates, gains, \
                             distances or durations) are far outside the physical range"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// Sets every column to `n` zeros, reusing the allocation when it is large enough.
    pub fn resize(&mut self, n: usize) {
        self.data.clear();
        self.data.resize(5 * n, 0.0);
        self.len = n;
        self.peak_servo_velocity_rad_s = None;
    }

    /// Makes every column `n` long for a producer that then writes every sample of every
    /// column: a buffer already of that length is left as it is (no zero fill, which cost a
    /// sixth of a paper scenario's run when it was done on every run of a sweep).
    pub(crate) fn resize_for_overwrite(&mut self, n: usize) {
        if self.len != n || self.data.len() != 5 * n {
            self.resize(n);
        }
        self.peak_servo_velocity_rad_s = None;
    }
}

impl std::fmt::Debug for SimResult {
    /// The columns by name, as if they were fields.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimResult")
            .field("t_s", &self.t_s())
            .field("command_rad", &self.command_rad())
            .field("corrected_command_rad", &self.corrected_command_rad())
            .field("servo_rad", &self.servo_rad())
            .field("arm_rad", &self.arm_rad())
            .finish()
    }
}
