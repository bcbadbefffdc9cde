//! `sacm.identify` and `sacm.replay`: the same log reading, identification, report and
//! replay as `sacm identify` and `sacm replay` (sacm-report, sacm-core, sacm-io), nothing of
//! their own.

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sacm_core::estimation::Unknowns;
use sacm_core::identification::{identify as core_identify, IdentifyConfig, PrepareConfig};
use sacm_io::identify::{
    identification_json, parse_cutoff, parse_estimate, parse_friction, parse_torque_timing,
    replay_log, replay_scenario, write_identification, ReplaySpec, Source,
};
use sacm_report::LogOptions;

use crate::convert::{json_to_py, runtime_error, value_error};

/// The log options from the keywords (`columns`: `{"log name": "sacm name"}`).
fn log_options(
    columns: Option<&Bound<'_, PyDict>>,
    degrees: bool,
    torque_scale: f64,
    time_scale: f64,
    torque_timing: Option<&str>,
) -> PyResult<LogOptions> {
    let mut rename = Vec::new();
    if let Some(d) = columns {
        for (k, v) in d.iter() {
            let (a, b): (String, String) = (k.extract()?, v.extract()?);
            rename.push((a, b));
        }
    }
    for (name, v) in [("torque_scale", torque_scale), ("time_scale", time_scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(value_error(format!(
                "{name} is {v}, expected a positive number"
            )));
        }
    }
    Ok(LogOptions {
        rename,
        degrees,
        torque_scale,
        time_scale,
        torque_timing: torque_timing
            .map(parse_torque_timing)
            .transpose()
            .map_err(value_error)?,
    })
}

fn read_log(
    model: &sacm_core::Model,
    log: &str,
    opts: &LogOptions,
) -> PyResult<sacm_core::identification::RobotLog> {
    let prismatic: Vec<bool> = model
        .joints()
        .iter()
        .map(|j| j.kind.is_prismatic())
        .collect();
    sacm_report::read_robot_log(Path::new(log), &prismatic, opts).map_err(value_error)
}

/// Identifies `model`'s base parameters, friction and offsets from the robot log `log` (as
/// `sacm identify`); returns `identification.json`'s value as a dict, and writes it with the
/// identified URDF and the torque plots to `out` when given.
#[pyfunction]
#[pyo3(signature = (model, log, lock=None, estimate="all", friction="viscous+coulomb", offsets=true, train=0.5, cutoff="auto", order=sacm_core::identification::signal::DEFAULT_ORDER, consistent=true, columns=None, degrees=false, torque_scale=1.0, time_scale=1.0, torque_timing=None, out=None))]
#[allow(clippy::too_many_arguments)]
pub fn identify(
    py: Python<'_>,
    model: &str,
    log: &str,
    lock: Option<&Bound<'_, PyDict>>,
    estimate: &str,
    friction: &str,
    offsets: bool,
    train: f64,
    cutoff: &str,
    order: usize,
    consistent: bool,
    columns: Option<&Bound<'_, PyDict>>,
    degrees: bool,
    torque_scale: f64,
    time_scale: f64,
    torque_timing: Option<&str>,
    out: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let locks = crate::convert::locks(lock)?;
    let arm = sacm_io::load_model(model, &locks).map_err(value_error)?;
    let opts = log_options(columns, degrees, torque_scale, time_scale, torque_timing)?;
    let data = read_log(&arm, log, &opts)?;
    let cfg = IdentifyConfig {
        unknowns: parse_estimate(estimate),
        friction: parse_friction(friction).map_err(value_error)?,
        offsets,
        train,
        prepare: PrepareConfig {
            cutoff: parse_cutoff(cutoff).map_err(value_error)?,
            order,
        },
        consistent,
    };
    let id = py
        .detach(|| core_identify(&arm, &data, &cfg))
        .map_err(value_error)?;
    let source = Source {
        model,
        log,
        estimate,
    };
    let value = identification_json(&arm, &id, &source);
    if let Some(dir) = out {
        let payload = matches!(cfg.unknowns, Unknowns::Payload);
        write_identification(Path::new(dir), model, &arm, &id, &value, payload)
            .map_err(runtime_error)?;
        let joints: Vec<String> = arm.joints().iter().map(|j| j.name.clone()).collect();
        sacm_report::plot_identification(&id, &joints, dir).map_err(runtime_error)?;
    }
    json_to_py(py, &value)
}

/// Runs the scenario's controller (its estimator and change detector) open loop over the
/// robot log (as `sacm replay`); returns a dict: `timeseries` (Parquet bytes), `events`,
/// `summary` (switch times, final estimate).
#[pyfunction]
#[pyo3(signature = (scenario, model, log, lock=None, set=None, reference="log", columns=None, degrees=false, torque_scale=1.0, time_scale=1.0, torque_timing=None))]
#[allow(clippy::too_many_arguments)]
pub fn replay(
    py: Python<'_>,
    scenario: &str,
    model: &str,
    log: &str,
    lock: Option<&Bound<'_, PyDict>>,
    set: Option<&Bound<'_, PyAny>>,
    reference: &str,
    columns: Option<&Bound<'_, PyDict>>,
    degrees: bool,
    torque_scale: f64,
    time_scale: f64,
    torque_timing: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let sets = crate::runs::sets(set)?;
    let locks = crate::convert::locks(lock)?;
    let spec = ReplaySpec {
        scenario,
        sets: &sets,
        model,
        locks: &locks,
        reference,
    };
    let resolved = replay_scenario(&spec).map_err(value_error)?;
    let opts = log_options(columns, degrees, torque_scale, time_scale, torque_timing)?;
    let data = read_log(&resolved.simulation.plant.model, log, &opts)?;
    let rep = py
        .detach(|| replay_log(resolved, &data, &spec, log))
        .map_err(value_error)?;
    let mut bytes = Vec::new();
    sacm_report::write_parquet_to(&rep.output.tape, &mut bytes, Path::new("timeseries"))
        .map_err(runtime_error)?;
    let d = PyDict::new(py);
    d.set_item("timeseries", PyBytes::new(py, &bytes))?;
    d.set_item(
        "events",
        json_to_py(py, &sacm_report::events_value(&rep.output.events))?,
    )?;
    d.set_item("summary", json_to_py(py, &rep.summary)?)?;
    Ok(d.into_any().unbind())
}
