//! `flexarm._flexarm`: the native half of the Python package `flexarm` (pyo3 + numpy).
//!
//! Glue only, like the CLI: Python values in, the library's run layer (`flexarm::run`,
//! `flexarm::json`, `flexarm::sweep`, `flexarm::identify`, `flexarm::shaper`), numpy arrays and
//! plain Python objects out. The pure-Python half (`python/flexarm/__init__.py`) wraps these
//! functions in the objects users see (`Simulation`, `Analysis`, `to_pandas`, `to_control`).
//!
//! - Units: SI and radians inside and in every argument; the response columns are in degrees
//!   (`*_deg`), computed as `flexarm simulate` computes its `response.csv` (`x · DEG_PER_RAD`),
//!   so they agree with it bit for bit.
//! - The GIL is released (`Python::detach`) for every computation: simulations, analyses,
//!   sweeps (on all cores, rayon's global pool), identification, TOML parsing of large texts.
//! - Errors: a scenario error is `flexarm.ScenarioError` (a `flexarm.Error`, itself a
//!   `ValueError`) whose message is the CLI's rendered diagnostic and whose attributes `key`,
//!   `line`, `column`, `file`, `reason` and `help` locate it; every other `flexarm::Error` is a
//!   `flexarm.Error` with the library's message. Nothing here unwraps user input.

use flexarm::identify::{Channel, Estimate, Hold, Identification, Log, Options};
use flexarm::run::Simulation;
use flexarm::sampled::{fault_code, DriveMode};
use flexarm::scenario::Scenario;
use flexarm::shaper::{Impulses, ShaperKind};
use flexarm::sweep::{
    Shard, Sweep, SweepRow, SweepSpec, SweepValue, COMBINATION_COLUMN, RESULT_COLUMNS,
};
use flexarm::DEG_PER_RAD;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

pyo3::create_exception!(
    flexarm,
    Error,
    PyValueError,
    "A flexarm error: an invalid parameter, a loop that cannot be realised, a run that overflows \
     (the library's message)."
);
pyo3::create_exception!(
    flexarm,
    ScenarioError,
    Error,
    "An invalid scenario or sweep text. The message is the rendered diagnostic of `flexarm` \
     (the offending line with a caret); `key`, `line`, `column`, `file`, `reason` and `help` \
     locate and explain it."
);

/// The largest scenario file `Scenario.from_file` reads, as the CLI (16 MiB).
const MAX_TOML_BYTES: u64 = 16 * 1024 * 1024;
/// The largest log `identify` reads from a file, as the CLI (256 MiB).
const MAX_TABLE_BYTES: u64 = 256 * 1024 * 1024;

/// A `flexarm::Error` as the Python exception (module docs).
fn py_err(py: Python<'_>, e: flexarm::Error) -> PyErr {
    match &e {
        flexarm::Error::Scenario(se) => {
            let err = ScenarioError::new_err(se.rendered().trim_end().to_string());
            let v = err.value(py);
            let set = || -> PyResult<()> {
                v.setattr("key", se.key())?;
                v.setattr("line", se.line())?;
                v.setattr("column", se.column())?;
                v.setattr("file", se.file())?;
                v.setattr("reason", se.message())?;
                v.setattr("help", se.help())?;
                Ok(())
            };
            match set() {
                Ok(()) => err,
                Err(other) => other,
            }
        }
        flexarm::Error::InvalidScenario { key, .. } => {
            let err = ScenarioError::new_err(e.to_string());
            let v = err.value(py);
            match v
                .setattr("key", key.as_str())
                .and_then(|_| v.setattr("line", py.None()))
                .and_then(|_| v.setattr("column", py.None()))
            {
                Ok(()) => err,
                Err(other) => other,
            }
        }
        _ => Error::new_err(e.to_string()),
    }
}

/// A validated scenario: the TOML text it was parsed from and the library's `Scenario`.
#[pyclass(frozen, module = "flexarm", name = "Scenario")]
struct PyScenario {
    scenario: Scenario,
    text: String,
    file: String,
    /// The directory of the file it was read from: where a command table it names is read.
    dir: Option<PathBuf>,
}

/// Reads the command table a scenario in `dir` names, as the CLI does (relative to the
/// scenario's directory, a regular file of at most 256 MiB).
fn table_reader(dir: PathBuf) -> impl Fn(&str) -> Result<(String, String), String> {
    move |name: &str| {
        let p = dir.join(name);
        read_capped_plain(&p, MAX_TABLE_BYTES).map(|t| (p.display().to_string(), t))
    }
}

impl PyScenario {
    fn parse(py: Python<'_>, text: String, file: String) -> PyResult<Self> {
        let parsed = py.detach(|| Scenario::from_toml_str(&text, &file));
        let scenario = parsed.map_err(|e| py_err(py, e))?;
        Ok(Self {
            scenario,
            text,
            file,
            dir: None,
        })
    }
}

#[pymethods]
impl PyScenario {
    /// Parses a scenario from TOML text (the schema of docs/scenario.md). `file` names it in
    /// error messages (default `<scenario>`).
    #[staticmethod]
    #[pyo3(signature = (text, file = None))]
    fn from_toml(py: Python<'_>, text: String, file: Option<String>) -> PyResult<Self> {
        Self::parse(py, text, file.unwrap_or_else(|| "<scenario>".into()))
    }

    /// Reads and parses a scenario file (a regular file of at most 16 MiB, as the CLI reads);
    /// a command table it names (`[command] profile = "table"`, `file`) is read relative to
    /// the file's directory, as the CLI reads it (a regular file of at most 256 MiB).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = read_capped(&path, MAX_TOML_BYTES)?;
        let file = path.display().to_string();
        let dir = path.parent().map(PathBuf::from).unwrap_or_default();
        let read = table_reader(dir.clone());
        let parsed = py.detach(|| Scenario::from_toml_str_with_files(&text, &file, &read));
        let scenario = parsed.map_err(|e| py_err(py, e))?;
        Ok(Self {
            scenario,
            text,
            file,
            dir: Some(dir),
        })
    }

    /// A scenario from a dict shaped like the TOML file (`{"arm": {"mass_kg": 0.6}, ...}`):
    /// written as TOML and parsed by the same parser, so with the same checks and messages.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let toml::Value::Table(table) = py_to_toml(d.as_any(), "")? else {
            return Err(PyTypeError::new_err("a scenario dict must be a dict"));
        };
        let text = toml::to_string(&table)
            .map_err(|e| PyValueError::new_err(format!("cannot write the dict as TOML: {e}")))?;
        Self::parse(py, text, "<dict>".into())
    }

    /// The paper's apparatus and Fig. 4's move (the scenario `flexarm params`/`simulate` use
    /// without a file): the empty TOML text.
    #[staticmethod]
    fn paper(py: Python<'_>) -> PyResult<Self> {
        // No file name: the scenario keeps the paper's own name, as the CLI's default does.
        Self::parse(py, String::new(), String::new())
    }

    /// The TOML text the scenario was parsed from.
    fn to_toml(&self) -> &str {
        &self.text
    }

    /// The scenario's name (its `name` key, else the file's stem).
    #[getter]
    fn name(&self) -> &str {
        self.scenario.name()
    }

    /// The file name used in messages.
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// Whether the scenario has `[hardware]` (a sampled-data run).
    #[getter]
    fn has_hardware(&self) -> bool {
        self.scenario.hardware().is_some()
    }

    /// Whether the scenario has `[feedback]` (arm-tip feedback: `analyze` applies).
    #[getter]
    fn has_feedback(&self) -> bool {
        self.scenario.feedback().is_some()
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?}, file={:?})", self.scenario.name(), self.file)
    }
}

/// The text of the regular file at `path`, at most `cap` bytes.
fn read_capped(path: &std::path::Path, cap: u64) -> PyResult<String> {
    read_capped_plain(path, cap).map_err(PyOSError::new_err)
}

/// [`read_capped`] without Python: the reason as a plain message (usable without the GIL).
fn read_capped_plain(path: &std::path::Path, cap: u64) -> Result<String, String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read `{shown}`: {e}"))?;
    if !meta.is_file() {
        return Err(format!("`{shown}` is not a regular file"));
    }
    if meta.len() > cap {
        return Err(format!(
            "`{shown}` has {} bytes, more than the {cap} allowed",
            meta.len()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| format!("cannot read `{shown}`: {e}"))
}

/// A Python value (dict, list/tuple, bool, int, float, str, numpy scalar or array) as TOML;
/// `path` is the dotted key for messages.
fn py_to_toml(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    let at = || {
        if path.is_empty() {
            String::new()
        } else {
            format!(" at `{path}`")
        }
    };
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, val) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("dict keys must be strings{}", at())))?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            t.insert(key, py_to_toml(&val, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Ok(toml::Value::Float(v.extract()?)),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> =
            v.try_iter()?.map(|x| py_to_toml(&x?, path)).collect();
        return Ok(toml::Value::Array(items?));
    }
    // numpy arrays and scalars (np.float64 is a float; np.int64, np.bool_ and arrays are not).
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return py_to_toml(&plain, path);
        }
    }
    Err(PyTypeError::new_err(format!(
        "cannot write a {} as a TOML value{}: use a dict, list, bool, int, float or str",
        v.get_type().name()?,
        at()
    )))
}

/// A JSON text as Python objects (`json.loads`): the same object `flexarm … --json` prints.
fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v)
        .map_err(|e| PyValueError::new_err(format!("cannot write the result as JSON: {e}")))
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * DEG_PER_RAD).collect()
}

/// Simulates a scenario as `flexarm simulate` does. Returns `(columns, metrics)`: the columns of
/// `response.csv` in its order (names → float64 arrays; with `[hardware]` the sampled-data
/// run's columns too) and the `metrics.json` object as a dict.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
    let s = &scenario.get().scenario;
    let run = py.detach(|| {
        let sim = flexarm::run::simulate(s)?;
        let m = flexarm::run::metrics(sim.response(), s)?;
        Ok::<_, flexarm::Error>((sim, m))
    });
    let (sim, metrics) = run.map_err(|e| py_err(py, e))?;
    let metrics = json_to_py(py, &to_json(&metrics)?)?;
    let columns = PyDict::new(py);
    let r = sim.response();
    columns.set_item("t_s", r.t_s().to_vec().into_pyarray(py))?;
    columns.set_item("command_deg", deg(r.command_rad()).into_pyarray(py))?;
    columns.set_item(
        "corrected_command_deg",
        deg(r.corrected_command_rad()).into_pyarray(py),
    )?;
    columns.set_item("servo_deg", deg(r.servo_rad()).into_pyarray(py))?;
    columns.set_item("arm_deg", deg(r.arm_rad()).into_pyarray(py))?;
    if let Simulation::Sampled(x) = &sim {
        columns.set_item("motor_deg", deg(&x.motor_rad).into_pyarray(py))?;
        columns.set_item(
            "tip_measured_deg",
            deg(&x.tip_measured_rad).into_pyarray(py),
        )?;
        columns.set_item(
            "accel_measured_deg_s2",
            deg(&x.accel_measured_rad_s2).into_pyarray(py),
        )?;
        columns.set_item(
            "velocity_estimate_deg_s",
            deg(&x.velocity_estimate_rad_s).into_pyarray(py),
        )?;
        // The drive command is a velocity (deg/s) or a position (deg), as the CLI names it.
        let drive = match x.drive.unwrap_or(DriveMode::Velocity) {
            DriveMode::Velocity => "drive_command_deg_s",
            DriveMode::Position => "drive_command_deg",
        };
        columns.set_item(drive, deg(&x.drive_command).into_pyarray(py))?;
        let faults: Vec<f64> = x.fault.iter().map(|f| fault_code(*f)).collect();
        columns.set_item("fault", faults.into_pyarray(py))?;
        columns.set_item("saturated", x.saturated.clone().into_pyarray(py))?;
    }
    Ok((columns, metrics))
}

/// The `flexarm analyze --json` object of a scenario with `[feedback]` (a dict).
#[pyfunction]
fn analyze<'py>(py: Python<'py>, scenario: &Bound<'py, PyScenario>) -> PyResult<Bound<'py, PyAny>> {
    let s = &scenario.get().scenario;
    let v = py
        .detach(|| flexarm::json::scenario_analysis(s))
        .map_err(|e| py_err(py, e))?;
    json_to_py(py, &to_json(&v)?)
}

/// The `flexarm params --json` object of a scenario (a dict).
#[pyfunction]
fn params<'py>(py: Python<'py>, scenario: &Bound<'py, PyScenario>) -> PyResult<Bound<'py, PyAny>> {
    let report = flexarm::json::params(&scenario.get().scenario);
    json_to_py(py, &to_json(&report)?)
}

/// Runs a sweep of `base` over `vary` (a dict: dotted scenario key → list of values, or
/// `{"from": …, "to": …, "steps": …, "scale": "log"}`), as `flexarm sweep` runs a sweep file
/// with `combine`, on all cores with the GIL released. `shard = (k, n)` runs combinations
/// k, k+n, … only. Returns the columns of `sweep.csv` (varied keys, results, `combination`).
#[pyfunction]
#[pyo3(signature = (base, vary, combine = "grid", shard = None))]
fn sweep<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyScenario>,
    vary: &Bound<'py, PyDict>,
    combine: &str,
    shard: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyDict>> {
    let shard = match shard {
        Some((k, n)) => Shard::new(k, n).map_err(|e| py_err(py, e))?,
        None => Shard::WHOLE,
    };
    let text = sweep_text(vary, combine)?;
    let b = base.get();
    let sweep = py
        .detach(|| {
            let spec = SweepSpec::from_toml_str(&text, "<sweep>")?;
            match &b.dir {
                // A base read from a file reads its command table as `from_file` did.
                Some(dir) => Sweep::with_files(spec, &b.text, &b.file, &table_reader(dir.clone())),
                None => Sweep::new(spec, &b.text, &b.file),
            }
        })
        .map_err(|e| py_err(py, e))?;
    let rows = py.detach(|| sweep.run(shard)).map_err(|e| py_err(py, e))?;
    sweep_columns(py, &sweep, &rows)
}

/// The text of a sweep file over `vary` (its keys in the dict's order, which is the axes'
/// order: one `key = value` line each, ranges as inline tables).
fn sweep_text(vary: &Bound<'_, PyDict>, combine: &str) -> PyResult<String> {
    let mut text = format!(
        "base = \"<base scenario>\"\ncombine = {}\n[vary]\n",
        toml::Value::String(combine.into())
    );
    for (k, v) in vary.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("the keys of `vary` must be strings"))?;
        let value = py_to_toml(&v, &format!("vary.{key}"))?;
        text.push_str(&format!(
            "{} = {}\n",
            toml::Value::String(key),
            inline_toml(&value)
        ));
    }
    Ok(text)
}

/// A TOML value on one line (tables inline).
fn inline_toml(v: &toml::Value) -> String {
    match v {
        toml::Value::Table(t) => {
            let items: Vec<String> = t
                .iter()
                .map(|(k, x)| format!("{} = {}", toml::Value::String(k.clone()), inline_toml(x)))
                .collect();
            format!("{{ {} }}", items.join(", "))
        }
        toml::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(inline_toml).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The columns of a sweep's rows: each varied key (float64, or str when any value is text),
/// the result columns (float64 with NaN for no value; `stable` bool) and `combination` (int64).
fn sweep_columns<'py>(
    py: Python<'py>,
    sweep: &Sweep,
    rows: &[SweepRow],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let np_array = py.import("numpy")?.getattr("array")?;
    for (a, axis) in sweep.spec.axes.iter().enumerate() {
        let values: Vec<&SweepValue> = rows.iter().map(|r| sweep.spec.values(r.index)[a]).collect();
        let numbers: Option<Vec<f64>> = values.iter().map(|v| v.as_number()).collect();
        match numbers {
            Some(x) => out.set_item(&axis.key, x.into_pyarray(py))?,
            None => {
                let cells: Vec<String> = values.iter().map(|v| v.to_cell()).collect();
                out.set_item(&axis.key, np_array.call1((PyList::new(py, cells)?,))?)?
            }
        }
    }
    for name in RESULT_COLUMNS {
        if name == "stable" {
            let v: Vec<bool> = rows.iter().map(|r| r.stable).collect();
            out.set_item(name, v.into_pyarray(py))?;
        } else {
            let v: Vec<f64> = rows
                .iter()
                .map(|r| r.value(name).unwrap_or(f64::NAN))
                .collect();
            out.set_item(name, v.into_pyarray(py))?;
        }
    }
    let idx: Vec<i64> = rows.iter().map(|r| r.index as i64).collect();
    out.set_item(COMBINATION_COLUMN, idx.into_pyarray(py))?;
    Ok(out)
}

/// The number of combinations of a sweep of `base` over `vary` (to plan shards).
#[pyfunction]
#[pyo3(signature = (vary, combine = "grid"))]
fn sweep_len(py: Python<'_>, vary: &Bound<'_, PyDict>, combine: &str) -> PyResult<usize> {
    let text = sweep_text(vary, combine)?;
    let spec = SweepSpec::from_toml_str(&text, "<sweep>").map_err(|e| py_err(py, e))?;
    Ok(spec.len())
}

fn hold_of(name: &str) -> PyResult<Hold> {
    match name {
        "auto" => Ok(Hold::Auto),
        "linear" => Ok(Hold::Linear),
        "zoh" => Ok(Hold::Zoh),
        _ => Err(PyValueError::new_err(format!(
            "hold must be \"auto\", \"linear\" or \"zoh\", not {name:?}"
        ))),
    }
}

fn channel_of(name: &str) -> PyResult<Channel> {
    match name {
        "servo" | "servo_rad" => Ok(Channel::Servo),
        "arm" | "arm_rad" => Ok(Channel::Arm),
        "deflection" | "deflection_rad" => Ok(Channel::Deflection),
        "accel" | "accel_rad_s2" => Ok(Channel::Accel),
        _ => Err(PyValueError::new_err(format!(
            "unknown channel {name:?}: use \"servo_rad\", \"arm_rad\", \"deflection_rad\" or \
             \"accel_rad_s2\""
        ))),
    }
}

/// Identifies the servo and arm from a log given as arrays in SI units: time (s), the command
/// the servo received (rad), and `channels` (a dict `servo_rad`/`arm_rad`/`deflection_rad`/
/// `accel_rad_s2` → array). Returns the estimates (value and 95 % interval) and the fit.
#[pyfunction]
#[pyo3(signature = (t_s, command_rad, channels, hold = "auto", max_iterations = 200, allow_poor_fit = false))]
fn identify<'py>(
    py: Python<'py>,
    t_s: PyReadonlyArray1<'py, f64>,
    command_rad: PyReadonlyArray1<'py, f64>,
    channels: &Bound<'py, PyDict>,
    hold: &str,
    max_iterations: usize,
    allow_poor_fit: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cols = Vec::new();
    for (k, v) in channels.iter() {
        let name: String = k.extract()?;
        let arr: PyReadonlyArray1<'_, f64> = v.extract()?;
        cols.push((channel_of(&name)?, arr.as_array().to_vec()));
    }
    let t = t_s.as_array().to_vec();
    let u = command_rad.as_array().to_vec();
    let options = Options {
        hold: hold_of(hold)?,
        max_iterations,
        allow_poor_fit,
    };
    let id = py
        .detach(|| {
            let log = Log::new(t, u, cols)?;
            flexarm::identify::identify(&log, options)
        })
        .map_err(|e| py_err(py, e))?;
    identification(py, &id)
}

/// As [`identify`], from the CSV log file at `path` in the format `flexarm identify` reads
/// (degrees, as logged; a regular file of at most 256 MiB, as the CLI reads).
#[pyfunction]
#[pyo3(signature = (path, hold = "auto", max_iterations = 200, allow_poor_fit = false))]
fn identify_csv<'py>(
    py: Python<'py>,
    path: PathBuf,
    hold: &str,
    max_iterations: usize,
    allow_poor_fit: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let text = read_capped(&path, MAX_TABLE_BYTES)?;
    let options = Options {
        hold: hold_of(hold)?,
        max_iterations,
        allow_poor_fit,
    };
    let id = py
        .detach(|| {
            let log = Log::from_csv_str(&text)?;
            flexarm::identify::identify(&log, options)
        })
        .map_err(|e| py_err(py, e))?;
    identification(py, &id)
}

fn estimate<'py>(py: Python<'py>, e: Option<&Estimate>) -> PyResult<Bound<'py, PyAny>> {
    let Some(e) = e else {
        return Ok(py.None().into_bound(py));
    };
    let d = PyDict::new(py);
    d.set_item("value", e.value)?;
    d.set_item("ci95", e.ci95.map(|[lo, hi]| (lo, hi)))?;
    d.set_item("identified", e.identified)?;
    Ok(d.into_any())
}

fn identification<'py>(py: Python<'py>, id: &Identification) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time_constant_s", estimate(py, Some(&id.time_constant_s))?)?;
    d.set_item("gain_per_s", estimate(py, Some(&id.gain_per_s))?)?;
    d.set_item("omega_a_rad_s", estimate(py, id.omega_a_rad_s.as_ref())?)?;
    d.set_item("damping_ratio", estimate(py, id.damping_ratio.as_ref())?)?;
    d.set_item("rest_position_rad", id.rest_position_rad)?;
    d.set_item("hold", id.hold.name())?;
    d.set_item("jumps_at_s", id.jumps_at_s.clone().into_pyarray(py))?;
    d.set_item("samples", id.samples)?;
    let fits = PyDict::new(py);
    for c in &id.channels {
        let f = PyDict::new(py);
        let unit = if c.channel == Channel::Accel {
            "rad_s2"
        } else {
            "rad"
        };
        f.set_item(format!("fitted_{unit}"), c.fitted.clone().into_pyarray(py))?;
        f.set_item(format!("rms_residual_{unit}"), c.rms_residual)?;
        // Keyed by the bare name: the values inside are in SI (`fitted_rad`), not the log
        // column's degrees.
        fits.set_item(c.channel.name(), f)?;
    }
    d.set_item("channels", fits)?;
    let init = PyDict::new(py);
    init.set_item("time_constant_s", id.initial.time_constant_s)?;
    init.set_item("gain_per_s", id.initial.gain_per_s)?;
    init.set_item("omega_a_rad_s", id.initial.omega_a_rad_s)?;
    init.set_item("damping_ratio", id.initial.damping_ratio)?;
    d.set_item("initial", init)?;
    d.set_item("iterations", (id.iterations[0], id.iterations[1]))?;
    d.set_item("termination", format!("{:?}", id.termination))?;
    d.set_item("not_identified", id.not_identified.clone())?;
    d.set_item("notes", id.notes.clone())?;
    Ok(d)
}

/// An input shaper from its closed form (`flexarm::shaper::design`): `kind` one of `zv`, `zvd`,
/// `zvdd`, `mzv`, `ei`, `2hump_ei`, `3hump_ei`, for a mode at `omega_rad_s` with
/// `damping_ratio` (`vibration_tolerance` for the EI family). Returns `(times_s, amplitudes)`.
#[pyfunction]
#[pyo3(signature = (kind, omega_rad_s, damping_ratio, vibration_tolerance = 0.05))]
fn design_shaper<'py>(
    py: Python<'py>,
    kind: &str,
    omega_rad_s: f64,
    damping_ratio: f64,
    vibration_tolerance: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let k = ShaperKind::NAMES
        .iter()
        .position(|n| *n == kind)
        .map(|i| ShaperKind::ALL[i])
        .filter(|k| *k != ShaperKind::Custom)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown shaper {kind:?}: use one of zv, zvd, zvdd, mzv, ei, 2hump_ei, 3hump_ei"
            ))
        })?;
    let imp = flexarm::shaper::design(k, omega_rad_s, damping_ratio, vibration_tolerance)
        .map_err(|e| py_err(py, e))?;
    Ok((
        imp.times_s().to_vec().into_pyarray(py).into_any(),
        imp.amplitudes().to_vec().into_pyarray(py).into_any(),
    ))
}

/// The residual vibration of an impulse sequence on a mode (`Impulses::residual_vibration`):
/// the amplitude left after the shaped move, as a fraction of an unshaped step's.
#[pyfunction]
fn residual_vibration(
    py: Python<'_>,
    times_s: Vec<f64>,
    amplitudes: Vec<f64>,
    omega_rad_s: f64,
    damping_ratio: f64,
) -> PyResult<f64> {
    let imp = Impulses::new(&times_s, &amplitudes, true).map_err(|e| py_err(py, e))?;
    Ok(imp.residual_vibration(omega_rad_s, damping_ratio))
}

/// The native module.
#[pymodule]
fn _flexarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(params, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_len, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify_csv, m)?)?;
    m.add_function(wrap_pyfunction!(design_shaper, m)?)?;
    m.add_function(wrap_pyfunction!(residual_vibration, m)?)?;
    m.add("RESULT_COLUMNS", RESULT_COLUMNS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
