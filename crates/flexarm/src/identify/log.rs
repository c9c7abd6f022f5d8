//! The measured log: a CSV text (or plain columns) checked once, every fault located at its
//! row and column as a spreadsheet shows them (header = row 1, first sample = row 2, columns
//! from 1).

use crate::response::SimResult;
use crate::sampled::GaussianNoise;
use crate::{Error, RAD_PER_DEG};

/// A measured channel the fit can use, with its CSV column name (degrees at the edge, radians
/// inside).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Channel {
    /// `servo_deg`: the hub angle x (potentiometer/encoder).
    Servo,
    /// `arm_deg`: the tip angle y.
    Arm,
    /// `deflection_deg`: tip minus hub, y − x (strain gauge).
    Deflection,
    /// `accel_deg_s2`: the tip's angular acceleration ÿ (accelerometer).
    Accel,
}

impl Channel {
    /// Every channel, in the order the fit and the outputs list them.
    pub const ALL: [Channel; 4] = [
        Channel::Servo,
        Channel::Arm,
        Channel::Deflection,
        Channel::Accel,
    ];

    /// The channel's name without a unit (`servo`, `arm`, `deflection`, `accel`): a key for
    /// containers that hold the channel's values in more than one unit.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Servo => "servo",
            Channel::Arm => "arm",
            Channel::Deflection => "deflection",
            Channel::Accel => "accel",
        }
    }

    /// The CSV column (and JSON key) of the channel.
    pub fn column_name(self) -> &'static str {
        match self {
            Channel::Servo => "servo_deg",
            Channel::Arm => "arm_deg",
            Channel::Deflection => "deflection_deg",
            Channel::Accel => "accel_deg_s2",
        }
    }

    /// Whether the channel sees the arm's mode (all but the hub angle).
    pub fn sees_arm(self) -> bool {
        self != Channel::Servo
    }

    /// Whether the channel is an absolute position (and so sees where the rig rests).
    pub fn is_position(self) -> bool {
        matches!(self, Channel::Servo | Channel::Arm)
    }
}

/// The fewest samples a log may have: twice the model's four parameters (with the rest
/// position, five are fitted), so that the residual variance has degrees of freedom left.
pub const MIN_SAMPLES: usize = 8;

/// The column names of the command, in order of preference: what the servo received.
pub const COMMAND_COLUMNS: [&str; 2] = ["corrected_command_deg", "command_deg"];

/// A validated log: strictly increasing time, the command the servo received, at least one
/// measured channel, all finite, in SI units (s, rad, rad/s²).
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    t_s: Vec<f64>,
    command_rad: Vec<f64>,
    command_column: &'static str,
    channels: Vec<(Channel, Vec<f64>)>,
    ignored_columns: Vec<String>,
    /// The CSV row of each sample (blank lines are skipped, so not always `k + 2`).
    rows: Vec<usize>,
}

/// The lines of `text`, each ended by LF, CRLF or a lone CR (not included).
fn split_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(text);
    std::iter::from_fn(move || {
        let r = rest?;
        match r.find(['\n', '\r']) {
            Some(i) => {
                let next = if r[i..].starts_with("\r\n") {
                    i + 2
                } else {
                    i + 1
                };
                rest = (next < r.len()).then(|| &r[next..]);
                Some(&r[..i])
            }
            None => {
                rest = None;
                (!r.is_empty()).then_some(r)
            }
        }
    })
}

fn err(row: usize, column: usize, name: Option<&str>, reason: impl Into<String>) -> Error {
    Error::Log {
        row,
        column,
        column_name: name.map(str::to_string),
        reason: reason.into(),
    }
}

impl Log {
    /// Reads a CSV log: a header line naming the columns, then one row per sample, fields
    /// separated by commas (no quoting), blank lines skipped. Required: `t_s` and the command
    /// (`corrected_command_deg` where present, else `command_deg`); any of the [`Channel`]
    /// columns; others are ignored and listed in [`Log::ignored_columns`]. `response.csv` of
    /// `flexarm simulate` is a valid log.
    ///
    /// ```
    /// use flexarm::identify::{Channel, Log};
    /// let log = Log::from_csv_str("t_s,command_deg,servo_deg\n0,0,0\n0.1,1,0.1\n0.2,2,0.4\n\
    ///     0.3,3,0.9\n0.4,3,1.5\n0.5,3,2\n0.6,3,2.4\n0.7,3,2.7\n").unwrap();
    /// assert_eq!(log.len(), 8);
    /// assert_eq!(log.channel(Channel::Servo).unwrap().len(), 8);
    /// let e = Log::from_csv_str("t_s,command_deg,servo_deg\n0,0,0\n0.1,x,0\n").unwrap_err();
    /// assert_eq!(e.to_string(), "log row 3, column 2 (`command_deg`): `x` is not a number");
    /// ```
    ///
    /// # Errors
    /// [`Error::Log`] at the first fault: a missing column (at the header), a missing field,
    /// a non-number, a NaN or infinity, time not increasing, fewer than [`MIN_SAMPLES`] rows,
    /// a command that never changes, no measured channel.
    pub fn from_csv_str(text: &str) -> Result<Self, Error> {
        // Excel writes a byte-order mark; line ends may be LF, CRLF or (old Mac) CR alone.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = split_lines(text)
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((header_row, header)) = lines.next() else {
            return Err(err(1, 1, None, "the log is empty: expected a header line"));
        };
        let names: Vec<String> = header
            .split(',')
            .map(|h| h.trim().trim_matches('"').to_string())
            .collect();
        let find = |n: &str| names.iter().position(|h| h == n);
        let Some(t_col) = find("t_s") else {
            return Err(err(
                header_row,
                names.len() + 1,
                None,
                format!(
                    "the header has no `t_s` column (time in s); it has {}",
                    names.join(", ")
                ),
            ));
        };
        let Some((cmd_col, cmd_name)) = COMMAND_COLUMNS
            .iter()
            .find_map(|&n| find(n).map(|c| (c, n)))
        else {
            return Err(err(
                header_row,
                names.len() + 1,
                None,
                "the header has no command column: `corrected_command_deg` or `command_deg` \
                 (the position command sent to the servo, deg)",
            ));
        };
        let channel_cols: Vec<(Channel, usize)> = Channel::ALL
            .iter()
            .filter_map(|&c| find(c.column_name()).map(|i| (c, i)))
            .collect();
        if channel_cols.is_empty() {
            return Err(err(
                header_row,
                names.len() + 1,
                None,
                "the header has no measured channel: give at least one of servo_deg, arm_deg, \
                 deflection_deg, accel_deg_s2",
            ));
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(err(
                    header_row,
                    i + 1,
                    Some(n),
                    "the column name appears twice",
                ));
            }
        }
        let used: Vec<usize> = [t_col, cmd_col]
            .into_iter()
            .chain(channel_cols.iter().map(|&(_, i)| i))
            .collect();
        let ignored_columns: Vec<String> = names
            .iter()
            .enumerate()
            .filter(|(i, _)| !used.contains(i) && *i != find("command_deg").unwrap_or(usize::MAX))
            .map(|(_, n)| n.clone())
            .collect();

        let mut rows: Vec<usize> = Vec::new();
        let mut t = Vec::new();
        let mut cmd = Vec::new();
        let mut ch: Vec<Vec<f64>> = vec![Vec::new(); channel_cols.len()];
        let mut fields: Vec<&str> = Vec::with_capacity(names.len());
        for (row, line) in lines {
            fields.clear();
            fields.extend(line.split(','));
            if fields.len() > names.len() {
                let decimal_comma = if line.contains('.') {
                    ""
                } else {
                    " (a decimal comma? fields are separated by commas: write decimals with a \
                     point)"
                };
                return Err(err(
                    row,
                    names.len() + 1,
                    None,
                    format!(
                        "the row has {} fields, the header {}{decimal_comma}",
                        fields.len(),
                        names.len()
                    ),
                ));
            }
            let cell = |col: usize| -> Result<f64, Error> {
                let name = Some(names[col].as_str());
                let Some(raw) = fields.get(col) else {
                    return Err(err(
                        row,
                        col + 1,
                        name,
                        format!(
                            "the row has {} fields, the header {}",
                            fields.len(),
                            names.len()
                        ),
                    ));
                };
                let raw = raw.trim();
                let v: f64 = raw
                    .parse()
                    .map_err(|_| err(row, col + 1, name, format!("`{raw}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(
                        row,
                        col + 1,
                        name,
                        format!("`{raw}` is not a finite number"),
                    ));
                }
                Ok(v)
            };
            let tk = cell(t_col)?;
            if let Some(&prev) = t.last() {
                if tk <= prev {
                    return Err(err(
                        row,
                        t_col + 1,
                        Some("t_s"),
                        format!(
                            "time must increase strictly: {tk} s follows {prev} s (row {})",
                            rows.last().copied().unwrap_or(row)
                        ),
                    ));
                }
            }
            t.push(tk);
            cmd.push(cell(cmd_col)? * RAD_PER_DEG);
            for (j, &(_, col)) in channel_cols.iter().enumerate() {
                ch[j].push(cell(col)? * RAD_PER_DEG);
            }
            rows.push(row);
        }
        let last_row = rows.last().copied().unwrap_or(header_row);
        Self::check(
            &t,
            &cmd,
            last_row,
            rows.first().copied(),
            cmd_col + 1,
            cmd_name,
        )?;
        Ok(Self {
            t_s: t,
            command_rad: cmd,
            command_column: cmd_name,
            channels: channel_cols
                .iter()
                .zip(ch)
                .map(|(&(c, _), v)| (c, v))
                .collect(),
            ignored_columns,
            rows,
        })
    }

    fn check(
        t: &[f64],
        cmd: &[f64],
        last_row: usize,
        first_row: Option<usize>,
        cmd_column: usize,
        cmd_name: &str,
    ) -> Result<(), Error> {
        if t.len() < MIN_SAMPLES {
            return Err(err(
                last_row + 1,
                1,
                None,
                format!(
                    "the log has {} samples; at least {MIN_SAMPLES} are needed (twice the \
                     model's four parameters)",
                    t.len()
                ),
            ));
        }
        let (lo, hi) = cmd
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if hi - lo <= 0.0 {
            return Err(err(
                first_row.unwrap_or(2),
                cmd_column,
                Some(cmd_name),
                format!(
                    "the command never changes (rows {} to {last_row}): a log with no motion \
                     determines nothing",
                    first_row.unwrap_or(2)
                ),
            ));
        }
        Ok(())
    }

    /// A log from plain columns in SI units (time in s, angles in rad, acceleration in
    /// rad/s²); rows in errors are counted as in a CSV with a header (sample `i` is row
    /// `i + 2`; time is column 1, the command column 2, the channels from 3 in the order given).
    ///
    /// # Errors
    /// As [`Log::from_csv_str`], and [`Error::Dimension`] for columns of different lengths.
    pub fn new(
        t_s: Vec<f64>,
        command_rad: Vec<f64>,
        mut channels: Vec<(Channel, Vec<f64>)>,
    ) -> Result<Self, Error> {
        let n = t_s.len();
        channels.sort_by_key(|(c, _)| *c);
        channels.dedup_by_key(|(c, _)| *c);
        if channels.is_empty() {
            return Err(err(1, 3, None, "no measured channel"));
        }
        for (j, col) in std::iter::once(&command_rad)
            .chain(channels.iter().map(|(_, v)| v))
            .enumerate()
        {
            if col.len() != n {
                return Err(Error::Dimension {
                    what: format!("log column {}", j + 2),
                    expected: n,
                    got: col.len(),
                });
            }
        }
        for k in 0..n {
            let cols = std::iter::once((t_s[k], "t_s"))
                .chain(std::iter::once((command_rad[k], "command_deg")))
                .chain(channels.iter().map(|(c, v)| (v[k], c.column_name())));
            for (j, (v, name)) in cols.enumerate() {
                if !v.is_finite() {
                    return Err(err(
                        k + 2,
                        j + 1,
                        Some(name),
                        format!("{v} is not a finite number"),
                    ));
                }
            }
            if k > 0 && t_s[k] <= t_s[k - 1] {
                return Err(err(
                    k + 2,
                    1,
                    Some("t_s"),
                    format!(
                        "time must increase strictly: {} s follows {} s",
                        t_s[k],
                        t_s[k - 1]
                    ),
                ));
            }
        }
        Self::check(&t_s, &command_rad, n + 1, Some(2), 2, "command_deg")?;
        Ok(Self {
            t_s,
            command_rad,
            command_column: "command_deg",
            channels,
            ignored_columns: Vec::new(),
            rows: (2..n + 2).collect(),
        })
    }

    /// The log a rig with a hub sensor, a tip sensor and a strain gauge would record of the
    /// response `r` (a simulation's): the corrected command and the hub, tip and deflection
    /// (tip − hub) angles, each with seeded Gaussian noise of standard deviation
    /// `noise_fraction` times the channel's largest magnitude (0 for none; the hub, tip and
    /// deflection streams are seeded `4·seed`, `4·seed + 1`, `4·seed + 2`). What the
    /// identification tests and the accuracy study fit.
    ///
    /// # Errors
    /// As [`Log::new`] (a response with non-finite or non-increasing samples).
    pub fn synthetic(r: &SimResult, noise_fraction: f64, seed: u64) -> Result<Self, Error> {
        let deflection: Vec<f64> = r
            .arm_rad()
            .iter()
            .zip(r.servo_rad())
            .map(|(y, x)| y - x)
            .collect();
        let mut channels = vec![
            (Channel::Servo, r.servo_rad().to_vec()),
            (Channel::Arm, r.arm_rad().to_vec()),
            (Channel::Deflection, deflection),
        ];
        for (i, (_, v)) in channels.iter_mut().enumerate() {
            let peak = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let mut g = GaussianNoise::new(
                seed.wrapping_mul(4).wrapping_add(i as u64),
                noise_fraction * peak,
            );
            for x in v.iter_mut() {
                *x += g.sample();
            }
        }
        Self::new(
            r.t_s().to_vec(),
            r.corrected_command_rad().to_vec(),
            channels,
        )
    }

    /// The log with every angle (the command and each channel; the acceleration too) multiplied
    /// by `factor`: the model is linear in them, so the fit of the scaled log is the fit of this
    /// one in other units.
    pub(crate) fn scaled_angles(&self, factor: f64) -> Self {
        let mut s = self.clone();
        for x in s.command_rad.iter_mut() {
            *x *= factor;
        }
        for (_, v) in s.channels.iter_mut() {
            for x in v.iter_mut() {
                *x *= factor;
            }
        }
        s
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Never true: a log has at least [`MIN_SAMPLES`] samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Sample times (s), strictly increasing.
    pub fn t_s(&self) -> &[f64] {
        &self.t_s
    }

    /// The command the servo received (rad).
    pub fn command_rad(&self) -> &[f64] {
        &self.command_rad
    }

    /// Which column the command was read from.
    pub fn command_column(&self) -> &'static str {
        self.command_column
    }

    /// The measured channels present, in [`Channel::ALL`] order, with their samples (rad, or
    /// rad/s² for [`Channel::Accel`]).
    pub fn channels(&self) -> &[(Channel, Vec<f64>)] {
        &self.channels
    }

    /// One channel's samples, if the log has it.
    pub fn channel(&self, c: Channel) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|(k, _)| *k == c)
            .map(|(_, v)| v.as_slice())
    }

    /// The row (as a spreadsheet counts them, header = row 1) of sample `k`, for errors about
    /// it found later. `None` past the last sample.
    pub fn row(&self, k: usize) -> Option<usize> {
        self.rows.get(k).copied()
    }

    /// Header names the fit does not use (not `command_deg` when the corrected command is the
    /// command read).
    pub fn ignored_columns(&self) -> &[String] {
        &self.ignored_columns
    }
}
