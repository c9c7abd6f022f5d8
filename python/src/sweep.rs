//! `sweep` and `sweep_len`: a sweep of a base scenario, run in chunks on all cores with the GIL
//! released; between chunks the pending signals are checked (Ctrl-C raises `KeyboardInterrupt`
//! within a chunk's time) and a progress callback is called.

use crate::py_err;
use crate::scenario::{py_to_toml, table_reader, PyScenario};
use flexarm::sweep::{
    Shard, Sweep, SweepRow, SweepSpec, SweepValue, COMBINATION_COLUMN, RESULT_COLUMNS,
};
use numpy::IntoPyArray;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

/// Combinations per chunk and per core: a chunk takes some milliseconds (a combination of the
/// examples takes 0.1-1 ms), short enough for Ctrl-C and a progress bar, long enough that the
/// rayon fork-join per chunk is negligible.
const CHUNK_PER_THREAD: usize = 32;

/// Runs a sweep of `base` over `vary` (a dict: dotted scenario key → list of values, or
/// `{"from": …, "to": …, "steps": …, "scale": "log"}`), as `flexarm sweep` runs a sweep file
/// with `combine`, on all cores with the GIL released. `shard = (k, n)` runs combinations
/// k, k+n, … only; `progress(done, total)` is called after each chunk; `design_model` is the
/// sweep file's rule (`"nominal"`, the default, or `"follows_plant"`). Returns the columns of
/// `sweep.csv` (varied keys, results, `combination`) and the rule applied, under the key
/// `"design_model"` (a str).
#[pyfunction]
#[pyo3(signature = (base, vary, combine = "grid", shard = None, progress = None, design_model = "nominal"))]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyScenario>,
    vary: &Bound<'py, PyDict>,
    combine: &str,
    shard: Option<(usize, usize)>,
    progress: Option<&Bound<'py, PyAny>>,
    design_model: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let shard = match shard {
        Some((k, n)) => Shard::new(k, n).map_err(|e| py_err(py, e))?,
        None => Shard::WHOLE,
    };
    let text = sweep_text(vary, combine, design_model)?;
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
    let rows = run_in_chunks(py, &sweep, shard, progress)?;
    let out = sweep_columns(py, &sweep, &rows)?;
    out.set_item("design_model", sweep.spec.design_model.name())?;
    Ok(out)
}

/// The text of a sweep file over `vary` (its keys in the dict's order, which is the axes'
/// order: one `key = value` line each, ranges as inline tables).
fn sweep_text(vary: &Bound<'_, PyDict>, combine: &str, design_model: &str) -> PyResult<String> {
    let mut text = format!(
        "base = \"<base scenario>\"\ncombine = {}\ndesign_model = {}\n[vary]\n",
        toml::Value::String(combine.into()),
        toml::Value::String(design_model.into())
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
pub(crate) fn sweep_len(
    py: Python<'_>,
    vary: &Bound<'_, PyDict>,
    combine: &str,
) -> PyResult<usize> {
    let text = sweep_text(vary, combine, "nominal")?;
    let spec = SweepSpec::from_toml_str(&text, "<sweep>").map_err(|e| py_err(py, e))?;
    Ok(spec.len())
}

/// The rows of `shard`'s combinations, as [`Sweep::run`] computes them (the same rows, the
/// error of the first failing combination in combination order), in chunks: the GIL released
/// while a chunk runs on all cores, the signals checked (`KeyboardInterrupt`) and `progress`
/// called between chunks.
fn run_in_chunks(
    py: Python<'_>,
    sweep: &Sweep,
    shard: Shard,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<SweepRow>> {
    let combinations: Vec<usize> = shard.combinations(sweep.spec.len()).collect();
    let chunk = CHUNK_PER_THREAD * rayon::current_num_threads().max(1);
    let mut rows = Vec::with_capacity(combinations.len());
    py.check_signals()?;
    for part in combinations.chunks(chunk) {
        let done: Vec<Result<SweepRow, flexarm::Error>> =
            py.detach(|| part.par_iter().map(|&i| sweep.evaluate(i)).collect());
        for r in done {
            rows.push(r.map_err(|e| py_err(py, e))?);
        }
        py.check_signals()?;
        if let Some(cb) = progress {
            cb.call1((rows.len(), combinations.len()))?;
        }
    }
    Ok(rows)
}
