//! Scenario runs and sweeps from Python: the same loading, resolving and running as
//! `sacm run` and `sacm sweep` (sacm-io), the time series and the sweep's table as the
//! Parquet bytes those commands write (the Python side reads them with pyarrow).

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use rayon::prelude::*;
use sacm_io::resolve::resolve;
use sacm_io::scenario::load_scenario;
use sacm_io::sweep::{
    cases, column_order, load_sweep, run_case, set_string, Case, Row, SuccessSpec,
};

use crate::convert::{json_to_py, runtime_error, to_toml, value_error};

/// `set`: a dict of scenario keys to values, or a list of `KEY=VALUE` strings (as `--set`).
pub fn sets(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(s) = set else {
        return Ok(Vec::new());
    };
    if let Ok(d) = s.cast::<PyDict>() {
        let mut out = Vec::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                value_error(format!(
                    "a key of set is {k}, expected a scenario key (a string)"
                ))
            })?;
            out.push(set_string(&key, &to_toml(&v, &key)?));
        }
        return Ok(out);
    }
    if let Ok(l) = s.cast::<PyList>() {
        return l
            .iter()
            .map(|x| {
                x.extract::<String>().map_err(|_| {
                    value_error(format!("set item {x} is not a string, expected KEY=VALUE"))
                })
            })
            .collect();
    }
    Err(value_error(format!(
        "set is {}, expected a dict of scenario keys to values or a list of KEY=VALUE strings",
        s.repr()?
    )))
}

/// Runs a scenario (a built-in name, a thesis experiment or a TOML path) with the `set`
/// overrides; writes the run's folder when `out` is given. Returns a dict: `timeseries`
/// (Parquet bytes; `None` with `stream`), `summary`, `events`, `scenario` (the resolved
/// scenario), `stop`, `completed` (ran to the horizon), `out`. With `stream` (needs `out`)
/// the run streams into its folder as `sacm run` does and keeps no time series in memory.
#[pyfunction]
#[pyo3(signature = (name_or_path, set=None, out=None, stream=false))]
pub fn run(
    py: Python<'_>,
    name_or_path: &str,
    set: Option<&Bound<'_, PyAny>>,
    out: Option<&str>,
    stream: bool,
) -> PyResult<Py<PyAny>> {
    let sets = sets(set)?;
    let scenario = load_scenario(name_or_path, &sets).map_err(value_error)?;
    let mut resolved = resolve(&scenario).map_err(value_error)?;
    let text = toml::to_string(&resolved.scenario).map_err(runtime_error)?;
    let (run, bytes) = if stream {
        let dir = out.ok_or_else(|| {
            value_error("stream is True without out: a streamed run writes its time series to out")
        })?;
        let ran = py
            .detach(|| {
                sacm_io::run_dir::run_into_dir(&mut resolved, Path::new(dir), &text, &mut |_| {})
            })
            .map_err(runtime_error)?;
        (ran.report, None)
    } else {
        let run = py
            .detach(|| sacm_io::run_summary::run_resolved(&mut resolved, &mut |_| {}))
            .map_err(runtime_error)?;
        let mut bytes = Vec::new();
        // The time series as the files keep it (every `output.record_every`-th row).
        sacm_report::write_parquet_to(&run.recorded_tape(), &mut bytes, Path::new("timeseries"))
            .map_err(runtime_error)?;
        if let Some(dir) = out {
            let s = &resolved.scenario;
            let values = run.output.tape.len() * run.output.tape.columns.len();
            let files = sacm_report::RunFiles {
                name: &s.name,
                scenario_toml: &text,
                summary: &run.json,
                csv: s.output.csv.writes(values),
                parquet: s.output.parquet,
                plots: s.output.plots,
                record_every: s.output.record_every,
            };
            py.detach(|| sacm_report::write_run_dir(Path::new(dir), &files, &run.output))
                .map_err(runtime_error)?;
        }
        (run, Some(bytes))
    };
    let d = PyDict::new(py);
    d.set_item("timeseries", bytes.map(|b| PyBytes::new(py, &b)))?;
    d.set_item("summary", json_to_py(py, &run.json)?)?;
    d.set_item(
        "events",
        json_to_py(py, &sacm_report::events_value(&run.output.events))?,
    )?;
    let scen = serde_json::to_value(&resolved.scenario).map_err(runtime_error)?;
    d.set_item("scenario", json_to_py(py, &scen)?)?;
    d.set_item("stop", run.output.stop.describe())?;
    d.set_item("completed", run.output.stop.is_horizon())?;
    d.set_item("out", out)?;
    Ok(d.into_any().unbind())
}

/// The built-in scenarios and the thesis experiments: dicts of `name`, `description`,
/// `default` (the scenario `sacm run` runs) and `kind` (`builtin` or `thesis-experiment`).
#[pyfunction]
pub fn list_scenarios(py: Python<'_>) -> PyResult<Py<PyAny>> {
    let l = PyList::empty(py);
    for (name, what, _) in sacm_io::scenario::BUILTIN_SCENARIOS {
        let d = PyDict::new(py);
        d.set_item("name", name)?;
        d.set_item("description", what)?;
        d.set_item("default", name == sacm_io::scenario::DEFAULT_SCENARIO)?;
        d.set_item("kind", "builtin")?;
        l.append(d)?;
    }
    for e in sacm_io::thesis_experiments::THESIS_EXPERIMENTS {
        let d = PyDict::new(py);
        d.set_item("name", e.id)?;
        d.set_item(
            "description",
            format!("{} (built-in {})", e.section, e.scenario),
        )?;
        d.set_item("default", false)?;
        d.set_item("kind", "thesis-experiment")?;
        l.append(d)?;
    }
    Ok(l.into_any().unbind())
}

/// A sweep file's plan: its cases (JSON text each, what `sacm sweep --list-cases` prints),
/// its success criteria (JSON text) and its axis keys, for an engine that runs the cases
/// itself ([`run_case_json`]).
#[pyfunction]
pub fn sweep_plan(path: &str) -> PyResult<(Vec<String>, String, Vec<String>)> {
    let spec = load_sweep(path).map_err(value_error)?;
    let all = cases(&spec).map_err(value_error)?;
    let texts = all
        .iter()
        .map(|c| serde_json::to_string(c).expect("a case serialises"))
        .collect();
    let success = serde_json::to_string(&spec.success).expect("success serialises");
    let axes = spec.axes.iter().map(|a| a.key.clone()).collect();
    Ok((texts, success, axes))
}

/// Runs one case of [`sweep_plan`] (its JSON text) and returns its row as JSON text: the
/// unit of work of an engine such as Ray. Never raises for a failing case: its row says why.
#[pyfunction]
pub fn run_case_json(py: Python<'_>, case: &str, success: &str) -> PyResult<String> {
    let c: Case = serde_json::from_str(case)
        .map_err(|e| value_error(format!("case is not a sweep case: {e}")))?;
    let s: SuccessSpec = serde_json::from_str(success)
        .map_err(|e| value_error(format!("success is not a sweep's [success]: {e}")))?;
    let row = py.detach(|| run_case(&c, &s).row);
    Ok(serde_json::to_string(&row).expect("a row serialises"))
}

/// The results table of rows (JSON text each, in case order) as Parquet bytes, the columns
/// in `sacm sweep`'s order.
#[pyfunction]
pub fn sweep_table(py: Python<'_>, rows: Vec<String>, axes: Vec<String>) -> PyResult<Py<PyAny>> {
    let rows: Vec<Row> = rows
        .iter()
        .map(|r| serde_json::from_str(r).map_err(|e| value_error(format!("a row: {e}"))))
        .collect::<PyResult<_>>()?;
    table_bytes(py, &rows, &axes)
}

fn table_bytes(py: Python<'_>, rows: &[Row], axes: &[String]) -> PyResult<Py<PyAny>> {
    let columns = column_order(rows, axes);
    let mut bytes = Vec::new();
    sacm_report::write_rows_parquet_to(rows, &columns, &mut bytes, Path::new("results"))
        .map_err(runtime_error)?;
    Ok(PyBytes::new(py, &bytes).into_any().unbind())
}

/// Runs every case of a sweep file on this machine (rayon, `jobs` threads, default all
/// cores, the GIL released) and returns the results table as Parquet bytes.
#[pyfunction]
#[pyo3(signature = (path, jobs=None))]
pub fn sweep_local(py: Python<'_>, path: &str, jobs: Option<usize>) -> PyResult<Py<PyAny>> {
    let spec = load_sweep(path).map_err(value_error)?;
    let all = cases(&spec).map_err(value_error)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| value_error(format!("jobs is {jobs:?}, expected a thread count ({e})")))?;
    let rows: Vec<Row> = py.detach(|| {
        pool.install(|| {
            all.par_iter()
                .map(|c| run_case(c, &spec.success).row)
                .collect()
        })
    });
    let axes: Vec<String> = spec.axes.iter().map(|a| a.key.clone()).collect();
    table_bytes(py, &rows, &axes)
}

/// Every thesis experiment, faithful and default (`sacm reproduce`), into `out` (default
/// `out/reproduce`); `quick`: the reduced form. Returns a dict: `figures` (one dict per
/// reported figure, the rows of reproduction.json), `runs`, `errors`, `report` (the path of
/// REPRODUCTION.md), `out`.
#[pyfunction]
#[pyo3(signature = (out=None, quick=false))]
pub fn reproduce(py: Python<'_>, out: Option<&str>, quick: bool) -> PyResult<Py<PyAny>> {
    let dir = Path::new(out.unwrap_or("out/reproduce")).to_path_buf();
    let r = py
        .detach(|| sacm_reproduce::reproduce(&dir, quick, &|_| {}))
        .map_err(runtime_error)?;
    let d = PyDict::new(py);
    d.set_item("figures", json_to_py(py, &serde_json::Value::from(r.rows))?)?;
    d.set_item("runs", r.runs)?;
    d.set_item("errors", r.errors)?;
    d.set_item("report", r.report.display().to_string())?;
    d.set_item("out", dir.display().to_string())?;
    Ok(d.into_any().unbind())
}
