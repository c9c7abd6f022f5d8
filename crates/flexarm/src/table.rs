//! `[command] profile = "table"`: a measured or hand-made trajectory, given as knots
//! `(t_i, y_i)` in a CSV file, interpolated by the **septic C⁶ spline at rest at both ends**.
//!
//! ## The spline
//! On each interval `[t_i, t_{i+1}]` (length `h_i`) the command is a polynomial of degree 7,
//! `y(t) = Σ_{k=0}^{7} a_{i,k} (t − t_i)^k`, fixed by the value and the first three derivatives
//! at both ends, `u_i = (y_i, y'_i, y''_i, y'''_i)`:
//! ```text
//!   a_0..a_3 = (y_i, y'_i, y''_i/2, y'''_i/6),   [a_4..a_7] = M(h_i)⁻¹ (u_{i+1} − T(h_i) u_i)
//! ```
//! with `T(h)` the cubic Taylor map of `u` over `h` and `M(h)` the values and first three
//! derivatives of `s⁴…s⁷` at `s = h` (`M(h) = diag(1, h⁻¹, h⁻², h⁻³) M(1) diag(h⁴…h⁷)`, so
//! only `M(1)` is inverted). So `y`, `y'`, `y''`, `y'''` are continuous by construction and
//! every knot is interpolated exactly (`a_0 = y_i`). The unknown derivatives
//! `d_j = (y'_j, y''_j, y'''_j)` at the interior knots are chosen so that `y⁽⁴⁾`, `y⁽⁵⁾`,
//! `y⁽⁶⁾` are continuous there too: three equations per interior knot in `d_{j−1}, d_j,
//! d_{j+1}`, a block-tridiagonal system with 3 × 3 blocks solved by block elimination in
//! O(n) (each block by LU with pivoting; the unknowns scaled by the mean knot spacing).
//! **At rest at both ends**: `d_0 = d_n = 0` — zero velocity, acceleration and jerk at the
//! first and last knot, which closes the system (3(n − 1) equations, 3(n − 1) unknowns).
//! Before the first knot the command is 0 (the loop starts at rest at 0, so the first value
//! must be 0), after the last it holds the last value. Two knots give exactly the
//! [`Septic`](crate::command::ProfileKind::Septic) profile between them.
//!
//! The spline is C⁶ between the ends and C³ everywhere (the snap jumps where the motion starts
//! and stops), like the septic profile: every correction applies, the full one even with an
//! undamped design arm. Its derivatives (orders 0–7) are analytic, from the coefficients.
//! Its knots are the command's breakpoints, so the exact engine's interval maps stay exact
//! per polynomial piece.
//!
//! ## The file
//! A header line, then one row per knot; fields separated by commas (no quoting), blank lines
//! skipped, lines ending in `\n`, `\r\n` or `\r`, a UTF-8 byte-order mark skipped; a row with
//! more fields than the header is an error (a decimal comma). Times at most 10⁶ s, commands
//! within ±10⁴ deg ([`crate::limits`]), and the spline may leave the knots' range by at most
//! [`crate::limits::MAX_TABLE_OVERSHOOT`] times their span (checked exactly per piece,
//! `bound.rs`). Columns `t_s` (s, strictly increasing, the first ≥ 0) and `command_deg` (deg; the
//! desired motion, which the scenario's correction and shaper condition as any profile);
//! without `command_deg`, `corrected_command_deg` (what a servo received: already corrected,
//! so the scenario must say `correction = "none"` and have no shaper — never corrected twice).
//! Other columns are ignored, so `response.csv` of `flexarm simulate` and a measured log are
//! valid tables. At least 2 rows, at most [`MAX_TABLE_ROWS`]. Every fault is one error at its
//! row and column (1-based, the header is row 1, as a spreadsheet shows them).

use crate::diagnostic::ScenarioError;
use crate::error::Number;
use crate::limits;
use crate::RAD_PER_DEG;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use std::ops::Range;

mod bound;
mod csv;
pub(crate) use csv::with_newlines;

/// The most knots (data rows) a table may have: 100 000 — 100 s at 1 kHz. Building the
/// spline is O(n); the cap bounds the memory (≈ 100 bytes per knot) and the engine's
/// construction time (a knot between two samples costs one interval map).
pub const MAX_TABLE_ROWS: usize = 100_000;

/// The time column of a table (s).
pub const TIME_COLUMN: &str = "t_s";
/// The command column of a table (deg): the desired motion.
pub const COMMAND_COLUMN: &str = "command_deg";
/// The command column read when `command_deg` is absent (deg): a command already corrected.
pub const CORRECTED_COLUMN: &str = "corrected_command_deg";

/// One fault of a table: where (1-based row and column, the column's name, the byte range of
/// the cell in the text) and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableFault {
    /// The row (1-based; the header is row 1).
    pub row: usize,
    /// The column (1-based field index).
    pub column: usize,
    /// The column's header, when the header names it.
    pub column_name: Option<String>,
    /// What is wrong there.
    pub reason: String,
    /// The byte range of the cell (or the line) in the table's text.
    pub span: Range<usize>,
}

impl TableFault {
    /// The message: `table row R, column C (`name`): reason`.
    pub fn message(&self) -> String {
        format!(
            "command table row {}, column {}{}: {}",
            self.row,
            self.column,
            self.column_name
                .as_ref()
                .map(|n| format!(" (`{n}`)"))
                .unwrap_or_default(),
            self.reason
        )
    }

    /// As a [`ScenarioError`] in the table's own text `source` named `file`: its line is the
    /// row, its caret under the cell, its key `key` (the scenario key that named the file).
    pub fn into_scenario_error(self, source: &str, file: &str, key: &str) -> ScenarioError {
        // A first line that is not a header is not shown (an unrelated file's content).
        let source = if self.row == 1 && self.span.is_empty() {
            ""
        } else {
            source
        };
        ScenarioError::new(
            source,
            file,
            self.span.clone(),
            key,
            self.message(),
            "here",
            None,
        )
    }
}

/// A validated command table: the septic spline through its knots (module docs), as
/// polynomial pieces. Evaluation is allocation-free, O(log n) (a binary search for the piece).
///
/// ```
/// use flexarm::table::CommandTable;
/// let t = CommandTable::from_csv_str("t_s,command_deg\n0,0\n0.5,10\n1,10\n").unwrap();
/// let deg = std::f64::consts::PI / 180.0;
/// assert_eq!(t.eval_all(0.5)[0], 10.0 * deg); // every knot exactly
/// assert_eq!(t.eval_all(1.0)[1], 0.0); // at rest at the end
/// assert_eq!(t.eval_all(7.0)[0], 10.0 * deg); // holds the last value
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CommandTable {
    /// Piece starts (s), increasing: 0 (a zero piece) when the first knot is later, then every
    /// knot; the last piece, from the last knot on, is constant.
    starts: Vec<f64>,
    /// Ascending Taylor coefficients of each piece about its start (rad/sᵏ).
    coefficients: Vec<[f64; 8]>,
    /// The knots (s, rad).
    knot_t: Vec<f64>,
    knot_y: Vec<f64>,
    /// The column the command was read from.
    column: &'static str,
}

/// `M(1)`: values and derivatives 0–3 of s⁴…s⁷ at s = 1 (rows: derivative; columns: power).
fn m1() -> Matrix4<f64> {
    Matrix4::new(
        1.0, 1.0, 1.0, 1.0, //
        4.0, 5.0, 6.0, 7.0, //
        12.0, 20.0, 30.0, 42.0, //
        24.0, 60.0, 120.0, 210.0,
    )
}

/// `T(h)`: `u(h)` of the cubic part, `u = (y, y', y'', y''')`.
fn taylor(h: f64) -> Matrix4<f64> {
    Matrix4::new(
        1.0,
        h,
        h * h / 2.0,
        h * h * h / 6.0,
        0.0,
        1.0,
        h,
        h * h / 2.0,
        0.0,
        0.0,
        1.0,
        h,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Interval data: `M(h)⁻¹` and the 3 × 4 maps from `[a_4..a_7]` to `(y⁽⁴⁾, y⁽⁵⁾, y⁽⁶⁾)` at the
/// interval's right end and left end, composed with `M(h)⁻¹`.
struct Interval {
    minv: Matrix4<f64>,
    t: Matrix4<f64>,
    right: nalgebra::Matrix3x4<f64>,
    left: nalgebra::Matrix3x4<f64>,
}

impl Interval {
    fn new(h: f64, m1_inv: &Matrix4<f64>) -> Self {
        let dl = Matrix4::from_diagonal(&Vector4::new(
            h.powi(-4),
            h.powi(-5),
            h.powi(-6),
            h.powi(-7),
        ));
        let dr = Matrix4::from_diagonal(&Vector4::new(1.0, h, h * h, h * h * h));
        let minv = dl * m1_inv * dr;
        #[rustfmt::skip]
        let r = nalgebra::Matrix3x4::new(
            24.0, 120.0 * h, 360.0 * h * h, 840.0 * h * h * h,
            0.0, 120.0, 720.0 * h, 2520.0 * h * h,
            0.0, 0.0, 720.0, 5040.0 * h,
        );
        #[rustfmt::skip]
        let l = nalgebra::Matrix3x4::new(
            24.0, 0.0, 0.0, 0.0,
            0.0, 120.0, 0.0, 0.0,
            0.0, 0.0, 720.0, 0.0,
        );
        Self {
            right: r * minv,
            left: l * minv,
            minv,
            t: taylor(h),
        }
    }
}

/// `k!/(k − n)!` for the derivative of order n of `τ^k`.
fn falling(k: usize, n: usize) -> f64 {
    (k + 1 - n..=k).map(|f| f as f64).product()
}

impl CommandTable {
    /// Reads a table from CSV text (module docs: columns, rules, caps).
    ///
    /// ```
    /// use flexarm::table::CommandTable;
    /// let e = CommandTable::from_csv_str("t_s,command_deg\n0,0\n0.1,x\n").unwrap_err();
    /// assert_eq!((e.row, e.column), (3, 2));
    /// assert_eq!(e.message(), "command table row 3, column 2 (`command_deg`): `x` is not a number");
    /// ```
    ///
    /// # Errors
    /// A [`TableFault`] at the first fault: an empty file, a missing column (at the header), a
    /// column named twice, a missing field, a non-number, NaN or infinity, time not strictly
    /// increasing or negative, a first command that is not 0, fewer than 2 or more than
    /// [`MAX_TABLE_ROWS`] rows, knots so close that the spline overflows.
    pub fn from_csv_str(text: &str) -> Result<Self, TableFault> {
        // (row, byte offset of the line, line) for every non-blank line.
        let mut lines = csv::lines(text).into_iter();
        let fault =
            |row, column, name: Option<&str>, reason: String, span: Range<usize>| TableFault {
                row,
                column,
                column_name: name.map(str::to_string),
                reason,
                span,
            };
        let Some((header_row, header_at, header)) = lines.next() else {
            return Err(fault(
                1,
                1,
                None,
                "the table is empty: expected a header line naming `t_s` and `command_deg`".into(),
                0..0,
            ));
        };
        let header_span = header_at..header_at + header.len();
        let names: Vec<&str> = header
            .split(',')
            .map(|h| h.trim().trim_matches('"'))
            .collect();
        for (i, n) in names.iter().enumerate() {
            if !n.is_empty() && names[..i].contains(n) {
                return Err(fault(
                    header_row,
                    i + 1,
                    Some(n),
                    "the column name appears twice".into(),
                    header_span,
                ));
            }
        }
        let find = |n: &str| names.iter().position(|h| *h == n);
        if !csv::plausible_header(&names) {
            // Not a table (a binary, a document given by mistake): its first line is not
            // repeated, neither in the message nor under a caret (the span is empty).
            return Err(fault(
                header_row,
                1,
                None,
                "the first line is not a CSV header: a command table starts with a line naming \
                 its columns, `t_s,command_deg`"
                    .into(),
                header_at..header_at,
            ));
        }
        let Some(t_col) = find(TIME_COLUMN) else {
            return Err(fault(
                header_row,
                names.len() + 1,
                None,
                format!(
                    "the header has no `t_s` column (time in s); it has {}",
                    names.join(", ")
                ),
                header_span,
            ));
        };
        let Some((c_col, column)) = [COMMAND_COLUMN, CORRECTED_COLUMN]
            .into_iter()
            .find_map(|n| find(n).map(|c| (c, n)))
        else {
            return Err(fault(
                header_row,
                names.len() + 1,
                None,
                "the header has no command column: `command_deg` (the desired motion, deg) or \
                 `corrected_command_deg` (a command already corrected, deg)"
                    .into(),
                header_span,
            ));
        };
        let mut t: Vec<f64> = Vec::new();
        let mut y: Vec<f64> = Vec::new();
        // (row, span of the time cell, span of the command cell) of each knot.
        let mut at: Vec<(usize, Range<usize>, Range<usize>)> = Vec::new();
        for (row, start, line) in lines {
            if t.len() == MAX_TABLE_ROWS {
                return Err(fault(
                    row,
                    1,
                    None,
                    format!("the table has more than {MAX_TABLE_ROWS} rows (the cap of a command table)"),
                    start..start + line.len(),
                ));
            }
            // The fields and their byte ranges.
            let mut cells: Vec<Range<usize>> = Vec::with_capacity(names.len());
            let mut p = start;
            for f in line.split(',') {
                cells.push(p..p + f.len());
                p += f.len() + 1;
            }
            if cells.len() > names.len() {
                // A decimal comma (`0,5`) would otherwise shift every later column silently.
                return Err(fault(
                    row,
                    names.len() + 1,
                    None,
                    format!(
                        "the row has {} fields, the header {}: fields are separated by commas, \
                         so numbers must use a decimal point (`0.5`, not `0,5`)",
                        cells.len(),
                        names.len()
                    ),
                    cells[names.len()].clone(),
                ));
            }
            let cell = |col: usize| -> Result<(f64, Range<usize>), TableFault> {
                let name = Some(names[col]);
                let Some(span) = cells.get(col).cloned() else {
                    return Err(fault(
                        row,
                        col + 1,
                        name,
                        format!(
                            "the row has {} fields, the header {}",
                            cells.len(),
                            names.len()
                        ),
                        start..start + line.len(),
                    ));
                };
                let raw = text[span.clone()].trim();
                let v: f64 = raw.parse().map_err(|_| {
                    fault(
                        row,
                        col + 1,
                        name,
                        format!("`{raw}` is not a number"),
                        span.clone(),
                    )
                })?;
                if !v.is_finite() {
                    return Err(fault(
                        row,
                        col + 1,
                        name,
                        format!("`{raw}` is not a finite number"),
                        span,
                    ));
                }
                Ok((v, span))
            };
            let (tk, ts) = cell(t_col)?;
            if tk > limits::DURATION_S.max {
                return Err(fault(
                    row,
                    t_col + 1,
                    Some(TIME_COLUMN),
                    format!(
                        "the time {} s lies beyond {} s, the longest command \
                         (`limits::DURATION_S`)",
                        Number(tk),
                        Number(limits::DURATION_S.max)
                    ),
                    ts,
                ));
            }
            match t.last() {
                Some(&prev) if tk <= prev => {
                    return Err(fault(
                        row,
                        t_col + 1,
                        Some(TIME_COLUMN),
                        format!(
                            "time must increase strictly: {tk} s follows {prev} s (row {})",
                            at.last().map_or(row, |a| a.0)
                        ),
                        ts,
                    ))
                }
                None if tk < 0.0 => {
                    return Err(fault(
                        row,
                        t_col + 1,
                        Some(TIME_COLUMN),
                        format!("the first time is {tk} s: the run starts at 0 s, so the table must start at t_s ≥ 0"),
                        ts,
                    ))
                }
                _ => {}
            }
            let (yk, ys) = cell(c_col)?;
            if !limits::ANGLE_DEG.contains(yk) {
                return Err(fault(
                    row,
                    c_col + 1,
                    Some(column),
                    format!(
                        "the command {} deg lies outside {} … {} deg, the range of a command \
                         (`limits::ANGLE_DEG`, as `distance_deg`)",
                        Number(yk),
                        Number(limits::ANGLE_DEG.min),
                        Number(limits::ANGLE_DEG.max)
                    ),
                    ys,
                ));
            }
            if t.is_empty() && yk != 0.0 {
                return Err(fault(
                    row,
                    c_col + 1,
                    Some(column),
                    format!(
                        "the first command is {yk} deg: the loop starts at rest at 0, so a table \
                         must start at 0 (subtract the first value from every row)"
                    ),
                    ys,
                ));
            }
            t.push(tk);
            y.push(yk * RAD_PER_DEG);
            at.push((row, ts, ys));
        }
        if t.len() < 2 {
            let row = at.last().map_or(header_row, |a| a.0) + 1;
            let end = text.len();
            return Err(fault(
                row,
                1,
                None,
                format!("the table has {} rows; a command needs at least 2", t.len()),
                end..end,
            ));
        }
        let table = Self::from_knots(&t, &y, column).map_err(|i| {
            let (row, ts, _) = at[i.min(at.len() - 1)].clone();
            fault(
                row,
                t_col + 1,
                Some(TIME_COLUMN),
                "the spline's derivatives overflow here: the knots are too close (or too far \
                 apart) for the change in the command (its 7th derivative, ∝ Δy/h⁷, is not \
                 finite)"
                    .into(),
                ts,
            )
        })?;
        if let Some((i, value)) = table.overshoot() {
            // The swing is largest next to its cause: of this piece and its neighbours, the
            // shortest (knots that nearly coincide) is blamed, at its later row.
            let n = t.len() - 1;
            let cause = (i.saturating_sub(1)..=(i + 1).min(n - 1))
                .min_by(|&a, &b| (t[a + 1] - t[a]).total_cmp(&(t[b + 1] - t[b])))
                .unwrap_or(i);
            let ((r0, _, _), (r1, _, ys)) = (at[cause].clone(), at[cause + 1].clone());
            return Err(fault(
                r1,
                c_col + 1,
                Some(column),
                format!(
                    "rows {r0} and {r1} (t_s {} and {} s) are too close for the change in the \
                     command: the spline through the knots reaches {} deg between rows {} and \
                     {}, beyond the knots' range {} … {} deg by more than {} times its span \
                     (space the knots further apart or smooth the command)",
                    Number(t[cause]),
                    Number(t[cause + 1]),
                    Number(value / RAD_PER_DEG),
                    at[i].0,
                    at[i + 1].0,
                    Number(table.knot_range().0 / RAD_PER_DEG),
                    Number(table.knot_range().1 / RAD_PER_DEG),
                    Number(limits::MAX_TABLE_OVERSHOOT)
                ),
                ys,
            ));
        }
        Ok(table)
    }

    /// The smallest and largest knot value (rad).
    fn knot_range(&self) -> (f64, f64) {
        self.knot_y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &y| {
                (lo.min(y), hi.max(y))
            })
    }

    /// The spline piece (by knot index `i`, between knots `i` and `i + 1`) that leaves the
    /// knots' range furthest beyond [`limits::MAX_TABLE_OVERSHOOT`] times its span, with a
    /// value (rad) beyond that bound; `None` when every piece stays within it.
    fn overshoot(&self) -> Option<(usize, f64)> {
        let (lo, hi) = self.knot_range();
        let margin = limits::MAX_TABLE_OVERSHOOT * (hi - lo);
        let (lo, hi) = (lo - margin, hi + margin);
        let offset = usize::from(self.knot_t[0] > 0.0);
        let excess = |v: f64| (v - hi).max(lo - v);
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..self.knot_t.len() - 1 {
            let c = &self.coefficients[i + offset];
            let h = self.knot_t[i + 1] - self.knot_t[i];
            // The piece in τ = (t − t_i)/h ∈ [0, 1].
            let mut a = [0.0; 8];
            let mut hk = 1.0;
            for (ak, ck) in a.iter_mut().zip(c) {
                *ak = ck * hk;
                hk *= h;
            }
            if let bound::Range::Outside { value } = bound::check(&a, lo, hi) {
                if worst.is_none_or(|(_, w)| excess(value) > excess(w)) {
                    worst = Some((i, value));
                }
            }
        }
        worst
    }

    /// The spline through knots `t_s` (s, strictly increasing, the first ≥ 0) and `y_rad`
    /// (rad, the first 0), read from `column`. The caller has checked the knots.
    ///
    /// # Errors
    /// The index of the first knot whose interval gives a non-finite coefficient.
    fn from_knots(t_s: &[f64], y_rad: &[f64], column: &'static str) -> Result<Self, usize> {
        let n = t_s.len() - 1; // intervals
        let m1_inv = m1().try_inverse().expect("M(1) is invertible");
        let intervals: Vec<Interval> = t_s
            .windows(2)
            .map(|w| Interval::new(w[1] - w[0], &m1_inv))
            .collect();
        // The unknowns d_j, j = 1 … n − 1, scaled: d = S d̃, S = diag(1/s, 1/s², 1/s³), s the mean
        // spacing; the rows scaled by diag(s⁴, s⁵, s⁶).
        let s = (t_s[n] - t_s[0]) / n as f64;
        let col_scale =
            Matrix3::from_diagonal(&Vector3::new(1.0 / s, 1.0 / (s * s), 1.0 / (s * s * s)));
        let row_scale = Matrix3::from_diagonal(&Vector3::new(s.powi(4), s.powi(5), s.powi(6)));
        let m = n.saturating_sub(1);
        let mut lower = Vec::with_capacity(m);
        let mut diag = Vec::with_capacity(m);
        let mut upper = Vec::with_capacity(m);
        let mut rhs = Vec::with_capacity(m);
        for j in 1..n {
            let (a, b) = (&intervals[j - 1], &intervals[j]);
            // R_{j−1} (u_j − T_{j−1} u_{j−1}) = L_j (u_{j+1} − T_j u_j).
            let c_prev = -(a.right * a.t);
            let c_cur = a.right + b.left * b.t;
            let c_next = -b.left;
            let block = |c: &nalgebra::Matrix3x4<f64>| -> Matrix3<f64> {
                row_scale * c.fixed_view::<3, 3>(0, 1).into_owned() * col_scale
            };
            lower.push(block(&c_prev));
            diag.push(block(&c_cur));
            upper.push(block(&c_next));
            let r = -(c_prev.column(0) * y_rad[j - 1]
                + c_cur.column(0) * y_rad[j]
                + c_next.column(0) * y_rad[j + 1]);
            rhs.push(row_scale * r);
        }
        // Block elimination: x_m = w_m − G_m x_{m+1}.
        let mut g: Vec<Matrix3<f64>> = Vec::with_capacity(m);
        let mut w: Vec<Vector3<f64>> = Vec::with_capacity(m);
        for k in 0..m {
            let (mut dk, mut rk) = (diag[k], rhs[k]);
            if k > 0 {
                dk -= lower[k] * g[k - 1];
                rk -= lower[k] * w[k - 1];
            }
            let lu = dk.lu();
            let gk = lu.solve(&upper[k]).ok_or(k + 1)?;
            let wk = lu.solve(&rk).ok_or(k + 1)?;
            g.push(gk);
            w.push(wk);
        }
        let mut d = vec![Vector3::zeros(); n + 1];
        for k in (0..m).rev() {
            let next = if k + 1 < m {
                d[k + 2]
            } else {
                Vector3::zeros()
            };
            d[k + 1] = w[k] - g[k] * next;
        }
        for dj in d.iter_mut() {
            *dj = col_scale * *dj;
        }
        let mut starts = Vec::with_capacity(n + 2);
        let mut coefficients = Vec::with_capacity(n + 2);
        if t_s[0] > 0.0 {
            starts.push(0.0);
            coefficients.push([0.0; 8]);
        }
        for i in 0..n {
            let u = |j: usize| Vector4::new(y_rad[j], d[j][0], d[j][1], d[j][2]);
            let iv = &intervals[i];
            let high = iv.minv * (u(i + 1) - iv.t * u(i));
            let c = [
                y_rad[i],
                d[i][0],
                d[i][1] / 2.0,
                d[i][2] / 6.0,
                high[0],
                high[1],
                high[2],
                high[3],
            ];
            // Every derivative (orders 0–7) finite anywhere on the piece: on [0, h] each is at
            // most Σ_k |c_k| k!/(k − n)! h^(k−n) in magnitude, checked finite.
            let h = t_s[i + 1] - t_s[i];
            let bounded = (0..8).all(|n| {
                let mut v = 0.0;
                for k in (n..8).rev() {
                    v = v * h + (c[k] * falling(k, n)).abs();
                }
                v.is_finite()
            });
            if c.iter().any(|v| !v.is_finite()) || !bounded {
                return Err(i + 1);
            }
            starts.push(t_s[i]);
            coefficients.push(c);
        }
        starts.push(t_s[n]);
        let mut last = [0.0; 8];
        last[0] = y_rad[n];
        coefficients.push(last);
        Ok(Self {
            starts,
            coefficients,
            knot_t: t_s.to_vec(),
            knot_y: y_rad.to_vec(),
            column,
        })
    }

    /// The spline through `t_s` (s) and `y_rad` (rad) as a table read from `command_deg`
    /// (the checks of [`CommandTable::from_csv_str`], rows counted as in a CSV with a header:
    /// knot `i` is row `i + 2`).
    ///
    /// # Errors
    /// As [`CommandTable::from_csv_str`]; the span is empty.
    pub fn new(t_s: &[f64], y_rad: &[f64]) -> Result<Self, TableFault> {
        let mut text = String::from("t_s,command_deg\n");
        if t_s.len() != y_rad.len() {
            return Err(TableFault {
                row: t_s.len().min(y_rad.len()) + 2,
                column: 1,
                column_name: None,
                reason: format!("{} times but {} commands", t_s.len(), y_rad.len()),
                span: 0..0,
            });
        }
        for (t, y) in t_s.iter().zip(y_rad) {
            // Shortest round trip: the CSV parse gives back the same numbers (the angle to
            // within the conversion's rounding).
            text.push_str(&format!("{t:?},{:?}\n", y / RAD_PER_DEG));
        }
        let mut tab = Self::from_csv_str(&text).map_err(|mut f| {
            f.span = 0..0;
            f
        })?;
        // Keep the radians as given (the round trip through degrees may differ in the last bit).
        if let Ok(exact) = Self::from_knots(t_s, y_rad, COMMAND_COLUMN) {
            tab = exact;
        }
        Ok(tab)
    }

    /// The piece holding `t` from the right (`right`) or the left; `None` before the start.
    #[inline]
    fn piece(&self, t: f64, right: bool) -> Option<usize> {
        let i = if right {
            self.starts.partition_point(|&s| s <= t)
        } else {
            self.starts.partition_point(|&s| s < t)
        };
        i.checked_sub(1)
    }

    /// All time derivatives of orders 0…7 at `t_s` (s), the right-hand limit at a knot
    /// (rad/sⁿ). As [`crate::command::Profile::eval_all`]: each piece is a polynomial of
    /// degree ≤ 7, so this is its complete Taylor data.
    pub fn eval_all(&self, t_s: f64) -> [f64; 8] {
        self.eval_side(t_s, true)
    }

    /// As [`CommandTable::eval_all`], the left-hand limit at a knot.
    pub fn eval_all_left(&self, t_s: f64) -> [f64; 8] {
        self.eval_side(t_s, false)
    }

    fn eval_side(&self, t: f64, right: bool) -> [f64; 8] {
        let mut out = [0.0; 8];
        let Some(i) = self.piece(t, right) else {
            return out;
        };
        let c = &self.coefficients[i];
        let tau = t - self.starts[i];
        for (n, o) in out.iter_mut().enumerate() {
            let mut v = 0.0;
            for k in (n..8).rev() {
                v = v * tau + c[k] * falling(k, n);
            }
            *o = v;
        }
        out
    }

    /// The breakpoints: 0, then every knot (0 once when the first knot is at 0).
    pub fn breakpoints(&self) -> &[f64] {
        &self.starts
    }

    /// The final value (rad): the distance moved.
    pub fn distance_rad(&self) -> f64 {
        self.knot_y[self.knot_y.len() - 1]
    }

    /// The last knot's time (s): where the motion ends.
    pub fn duration_s(&self) -> f64 {
        self.knot_t[self.knot_t.len() - 1]
    }

    /// The number of knots (rows).
    pub fn len(&self) -> usize {
        self.knot_t.len()
    }

    /// Never: a table has at least 2 knots.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The knots: times (s) and values (rad).
    pub fn knots(&self) -> (&[f64], &[f64]) {
        (&self.knot_t, &self.knot_y)
    }

    /// The column the command was read from (`command_deg` or `corrected_command_deg`).
    pub fn column(&self) -> &'static str {
        self.column
    }

    /// Whether the command is already corrected (read from `corrected_command_deg`): it is
    /// then sent to the servo as it is, never corrected or shaped again.
    pub fn is_corrected(&self) -> bool {
        self.column == CORRECTED_COLUMN
    }

    /// The largest |y⁽ⁿ⁾| over the pieces, sampled at each piece's ends and 8 points inside
    /// (an estimate, for the peak acceleration shown in reports).
    pub fn peak_derivative(&self, n: usize) -> f64 {
        let mut peak = 0.0f64;
        for w in self.starts.windows(2) {
            for j in 0..=8 {
                let t = w[0] + (w[1] - w[0]) * j as f64 / 8.0;
                peak = peak.max(self.eval_side(t, j < 8)[n.min(7)].abs());
            }
        }
        peak
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::Profile;

    const DEG: f64 = RAD_PER_DEG;

    fn uneven() -> CommandTable {
        CommandTable::from_csv_str(
            "t_s,command_deg,extra\n0.1,0,a\n0.3,5,b\n0.35,7\n0.9,20\n1.4,18\n2.0,30\n",
        )
        .unwrap()
    }

    #[test]
    fn interpolates_every_knot_exactly() {
        let t = uneven();
        let (ts, ys) = t.knots();
        for (&ti, &yi) in ts.iter().zip(ys) {
            assert_eq!(t.eval_all(ti)[0], yi, "right limit at {ti}");
            // From the left: the previous piece's polynomial at its end, to rounding.
            assert!(
                (t.eval_all_left(ti)[0] - yi).abs() <= 1e-12 * 30.0 * DEG,
                "left at {ti}"
            );
        }
    }

    #[test]
    fn c6_inside_and_c3_at_the_ends() {
        let t = uneven();
        let (ts, _) = t.knots();
        let n = ts.len();
        for (j, &tj) in ts.iter().enumerate() {
            let (l, r) = (t.eval_all_left(tj), t.eval_all(tj));
            let top = if j == 0 || j == n - 1 { 3 } else { 6 };
            for k in 0..=top {
                let scale = l[k].abs().max(r[k].abs()).max(1.0);
                assert!(
                    (l[k] - r[k]).abs() <= 1e-7 * scale,
                    "derivative {k} jumps at knot {j}: {} vs {}",
                    l[k],
                    r[k]
                );
            }
        }
        // The snap does jump where the motion starts (this spline is not C⁴ at the ends).
        assert!((t.eval_all(0.1)[4] - t.eval_all_left(0.1)[4]).abs() > 1.0);
    }

    #[test]
    fn at_rest_at_both_ends_and_holds_the_last_value() {
        let t = uneven();
        for tt in [0.1, 2.0] {
            for side in [t.eval_all(tt), t.eval_all_left(tt)] {
                for k in 1..4 {
                    assert!(side[k].abs() < 1e-9, "derivative {k} at {tt}: {}", side[k]);
                }
            }
        }
        assert_eq!(t.eval_all(0.05), [0.0; 8]);
        let after = t.eval_all(5.0);
        assert_eq!(after[0], 30.0 * DEG);
        assert!(after[1..].iter().all(|&v| v == 0.0));
        assert_eq!(t.breakpoints()[0], 0.0);
        assert_eq!(t.breakpoints().len(), 7);
    }

    /// Derivatives are those of the polynomial: checked against central differences of the
    /// order below, inside pieces (a test-only numerical check).
    #[test]
    fn derivatives_are_analytic() {
        let t = uneven();
        let h = 1e-6;
        for &tt in &[0.2, 0.33, 0.6, 1.1, 1.7] {
            let (a, b) = (t.eval_all(tt - h), t.eval_all(tt + h));
            let c = t.eval_all(tt);
            for k in 0..7 {
                let fd = (b[k] - a[k]) / (2.0 * h);
                assert!(
                    (fd - c[k + 1]).abs() <= 1e-5 * c[k + 1].abs().max(1.0),
                    "order {} at {tt}: {fd} vs {}",
                    k + 1,
                    c[k + 1]
                );
            }
        }
    }

    #[test]
    fn two_knots_are_the_septic_profile() {
        let t = CommandTable::new(&[0.0, 1.75], &[0.0, 45.0 * DEG]).unwrap();
        let p = Profile::septic(45.0 * DEG, 1.75).unwrap();
        for &tt in &[0.0, 0.3, 0.9, 1.5, 1.75, 3.0] {
            let (a, b) = (t.eval_all(tt), p.eval_all(tt));
            for k in 0..8 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0),
                    "{k} at {tt}"
                );
            }
        }
    }

    #[test]
    fn a_densely_sampled_quintic_is_reproduced() {
        // 1 ms knots of the quintic: the spline (C⁶ inside) reproduces it to O(h⁸ y⁽⁸⁾) inside;
        // near the ends, where the quintic's jerk is not 0, the rest condition costs a boundary
        // layer of a few knots, O(ÿ⃛(0)·h³) ≈ 5e-8 rad here.
        let p = Profile::quintic(45.0 * DEG, 1.75).unwrap();
        let ts: Vec<f64> = (0..=1750).map(|k| k as f64 * 1e-3).collect();
        let ys: Vec<f64> = ts.iter().map(|&t| p.eval(t).position).collect();
        let t = CommandTable::new(&ts, &ys).unwrap();
        let mut worst = 0.0f64;
        for k in 0..17500 {
            let tt = k as f64 * 1e-4 + 3e-5;
            worst = worst.max((t.eval_all(tt)[0] - p.eval(tt).position).abs());
        }
        assert!(worst < 1e-7, "{worst}");
    }

    fn fault(text: &str) -> TableFault {
        CommandTable::from_csv_str(text).unwrap_err()
    }

    #[test]
    fn every_bad_row_is_located() {
        let cases: &[(&str, usize, usize, Option<&str>, &str)] = &[
            ("", 1, 1, None, "empty"),
            ("time,command_deg\n0,0\n1,1\n", 1, 3, None, "no `t_s`"),
            ("t_s,angle\n0,0\n1,1\n", 1, 3, None, "no command column"),
            ("t_s,t_s,command_deg\n", 1, 2, Some("t_s"), "twice"),
            (
                "t_s,command_deg\n0,0\n1\n",
                3,
                2,
                Some("command_deg"),
                "fields",
            ),
            (
                "t_s,command_deg\n0,0\n1,abc\n",
                3,
                2,
                Some("command_deg"),
                "not a number",
            ),
            (
                "t_s,command_deg\n0,0\nNaN,1\n",
                3,
                1,
                Some("t_s"),
                "not a finite",
            ),
            (
                "t_s,command_deg\n0,0\n1,inf\n",
                3,
                2,
                Some("command_deg"),
                "not a finite",
            ),
            (
                "t_s,command_deg\n0,0\n1,1\n\n1,2\n",
                5,
                1,
                Some("t_s"),
                "increase strictly",
            ),
            (
                "t_s,command_deg\n0,0\n0.5,1\n0.4,2\n",
                4,
                1,
                Some("t_s"),
                "increase strictly",
            ),
            ("t_s,command_deg\n-1,0\n1,1\n", 2, 1, Some("t_s"), "≥ 0"),
            (
                "t_s,command_deg\n0,3\n1,1\n",
                2,
                2,
                Some("command_deg"),
                "start at 0",
            ),
            ("t_s,command_deg\n0,0\n", 3, 1, None, "at least 2"),
            ("t_s,command_deg\n", 2, 1, None, "at least 2"),
            (
                "t_s,command_deg\n0,0\n1e-300,45\n",
                3,
                1,
                Some("t_s"),
                "overflow",
            ),
            // Issue 23: a decimal comma, a value beyond the command range, a file that is no
            // table, knots that nearly coincide under a change.
            ("t_s,command_deg\n0,0\n0,5,1\n", 3, 3, None, "decimal point"),
            (
                "t_s,command_deg\n0,0\n1,1\n2,1\n3,1\n4,1e5\n",
                6,
                2,
                Some("command_deg"),
                "outside -10000 … 10000 deg",
            ),
            ("t_s,command_deg\n0,0\n1e7,1\n", 3, 1, Some("t_s"), "beyond"),
            (
                "root:x:0:0:root:/root:/bin/bash\n",
                1,
                1,
                None,
                "not a CSV header",
            ),
            (
                "t_s,command_deg\n0,0\n1,10\n1.000000000000001,20\n2,20\n",
                4,
                2,
                Some("command_deg"),
                "are too close for the change",
            ),
        ];
        for &(text, row, column, name, words) in cases {
            let f = fault(text);
            assert_eq!(
                (f.row, f.column),
                (row, column),
                "{text:?}: {}",
                f.message()
            );
            assert_eq!(f.column_name.as_deref(), name, "{text:?}");
            assert!(f.message().contains(words), "{text:?}: {}", f.message());
            // The span lies in the text, on the named row.
            assert!(f.span.end <= text.len());
            let e = f.into_scenario_error(text, "cmd.csv", "command.file");
            assert_eq!(
                e.line(),
                row.min(text.lines().count().max(1) + 1),
                "{text:?}"
            );
        }
    }

    /// Issue 23: Excel's byte-order mark and old-Mac CR-only line ends are read as any table;
    /// a file that is not a table is refused without repeating its first line.
    #[test]
    fn a_bom_and_cr_line_ends_are_read_and_an_unrelated_file_is_not_echoed() {
        let plain = CommandTable::from_csv_str("t_s,command_deg\n0,0\n0.5,10\n1,10\n").unwrap();
        for text in [
            "\u{feff}t_s,command_deg\n0,0\n0.5,10\n1,10\n",
            "t_s,command_deg\r0,0\r0.5,10\r1,10\r",
            "\u{feff}t_s,command_deg\r\n0,0\r\n0.5,10\r\n1,10\r\n",
        ] {
            assert_eq!(CommandTable::from_csv_str(text).unwrap(), plain, "{text:?}");
        }
        // A bad cell of a CR-only file is shown at its row.
        let text = "t_s,command_deg\r0,0\r0.5,x\r";
        let f = fault(text);
        assert_eq!((f.row, f.column), (3, 2));
        let e = f.into_scenario_error(&with_newlines(text), "cmd.csv", "command.file");
        assert_eq!(e.line(), 3, "{}", e.rendered());
        let secret = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1\n";
        let e = fault(secret).into_scenario_error(secret, "passwd", "command.file");
        assert!(!e.rendered().contains("root"), "{}", e.rendered());
        assert!(!e.rendered().contains("bash"), "{}", e.rendered());
    }

    /// Issue 23: the spline of a valid table stays near its knots; the bound is checked on
    /// every piece between the samples (a smooth table through a step overshoots a little).
    #[test]
    fn a_smooth_table_stays_within_its_knots_range() {
        let t =
            CommandTable::from_csv_str("t_s,command_deg\n0,0\n0.5,10\n1,10\n2,-5\n3,0\n").unwrap();
        let peak = (0..=3000)
            .map(|j| t.eval_all(j as f64 * 1e-3)[0].abs())
            .fold(0.0, f64::max);
        assert!(peak < 2.0 * 15.0 * DEG, "{peak}");
    }

    #[test]
    fn too_many_rows_are_refused_at_the_first_row_beyond_the_cap() {
        let mut text = String::from("t_s,command_deg\n");
        for k in 0..=MAX_TABLE_ROWS {
            text.push_str(&format!("{k},0\n"));
        }
        let f = fault(&text);
        assert_eq!(f.row, MAX_TABLE_ROWS + 2);
        assert!(f.message().contains("more than"));
    }

    #[test]
    fn corrected_column_is_read_when_command_deg_is_absent() {
        let t = CommandTable::from_csv_str("t_s,corrected_command_deg\n0,0\n1,2\n").unwrap();
        assert!(t.is_corrected());
        let t = CommandTable::from_csv_str("t_s,corrected_command_deg,command_deg\n0,0,0\n1,2,1\n")
            .unwrap();
        assert!(!t.is_corrected());
        assert_eq!(t.distance_rad(), 1.0 * DEG);
    }
}
