//! Running one case and its row: the axis values, the status and every figure of its
//! `summary.json` flattened into columns (`tip_error_mm.rms`,
//! `switching.changes.1.detection_delay_s`), plus the `cycle.*` columns.

use std::panic::{catch_unwind, AssertUnwindSafe};

use serde_json::{Map, Value};

use super::cases::Case;
use super::spec::SuccessSpec;
use crate::resolve::resolve;
use crate::scenario::load_scenario;

/// A case's result: its row of the table.
pub type Row = Map<String, Value>;

/// How a case ended (the `status` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran to the horizon.
    Ok,
    /// The state blew up (the row keeps what was computed up to then).
    Diverged,
    /// A part of the loop failed (idem).
    Failed,
    /// The scenario did not load or resolve (no figures).
    Error,
    /// The case panicked (a bug: please report it; no figures).
    Panicked,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Failed => "failed",
            Status::Error => "error",
            Status::Panicked => "panicked",
        }
    }
}

/// A TOML axis value as a cell: numbers, booleans and strings as themselves, anything else
/// (tables, arrays) as its TOML text.
pub fn cell(v: &toml::Value) -> Value {
    match v {
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => Value::from(*f),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::String(s) => Value::String(s.clone()),
        other => Value::String(other.to_string()),
    }
}

/// `v` flattened into `out` under `prefix`: objects by key, arrays by index, `.`-joined.
pub fn flatten(prefix: &str, v: &Value, out: &mut Row) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten(&join(k), x, out);
            }
        }
        Value::Array(a) => {
            for (k, x) in a.iter().enumerate() {
                flatten(&join(&k.to_string()), x, out);
            }
        }
        x => {
            out.insert(prefix.to_string(), x.clone());
        }
    }
}

/// The `cycle.*` columns of a supervised run (none otherwise): `cycle.complete` is true when
/// the run reached its horizon with no false alarm and every payload change was detected
/// within `success.max_detection_delay_s` and followed by a return to the adaptive mode;
/// `cycle.failure` names the first condition missed ([`failure`]).
fn cycle_columns(summary: &Value, success: &SuccessSpec, row: &mut Row) {
    let Some(sw) = summary.get("switching").filter(|s| !s.is_null()) else {
        return;
    };
    let horizon = summary["stop"]["reason"] == "horizon";
    let false_alarms = sw["false_alarms"].as_u64().unwrap_or(u64::MAX);
    let changes = sw["changes"].as_array().cloned().unwrap_or_default();
    let detected = changes.iter().all(|c| {
        c["detection_delay_s"]
            .as_f64()
            .is_some_and(|d| d <= success.max_detection_delay_s)
    });
    let returned = changes
        .iter()
        .all(|c| c["back_to_adaptive_after_s"].as_f64().is_some());
    let max_of = |key: &str| {
        changes
            .iter()
            .map(|c| c[key].as_f64())
            .try_fold(f64::NEG_INFINITY, |m, x| x.map(|x| m.max(x)))
            .filter(|m| m.is_finite())
    };
    row.insert("cycle.changes".into(), Value::from(changes.len()));
    row.insert("cycle.all_detected".into(), Value::Bool(detected));
    row.insert("cycle.all_returned".into(), Value::Bool(returned));
    row.insert(
        "cycle.detection_delay_max_s".into(),
        max_of("detection_delay_s").into(),
    );
    row.insert(
        "cycle.return_time_max_s".into(),
        max_of("back_to_adaptive_after_s").into(),
    );
    let complete = horizon && false_alarms == 0 && !changes.is_empty() && detected && returned;
    row.insert("cycle.complete".into(), Value::Bool(complete));
    row.insert(
        "cycle.failure".into(),
        if complete {
            Value::Null
        } else {
            Value::String(failure(horizon, false_alarms, &changes, success).into())
        },
    );
}

/// The first condition an incomplete cycle misses, in this order: `stopped` (not at the
/// horizon), `false alarm`, `no change`, then per change in time order `not detected`,
/// `detected late`, `no return`.
fn failure(
    horizon: bool,
    false_alarms: u64,
    changes: &[Value],
    success: &SuccessSpec,
) -> &'static str {
    if !horizon {
        return "stopped";
    }
    if false_alarms > 0 {
        return "false alarm";
    }
    if changes.is_empty() {
        return "no change";
    }
    for c in changes {
        match c["detection_delay_s"].as_f64() {
            None => return "not detected",
            Some(d) if d > success.max_detection_delay_s => return "detected late",
            _ => {}
        }
        if c["back_to_adaptive_after_s"].as_f64().is_none() {
            return "no return";
        }
    }
    "incomplete"
}

/// The front columns every row has: the case, its axes, `status` and `reason`.
fn front(case: &Case, status: Status, reason: &str) -> Row {
    let mut row = Row::new();
    row.insert("case".into(), Value::from(case.index));
    row.insert("case_id".into(), Value::String(case.id.clone()));
    for (k, v) in &case.axes {
        row.insert(k.clone(), cell(v));
    }
    row.insert("status".into(), Value::String(status.name().into()));
    row.insert("reason".into(), Value::String(reason.into()));
    row
}

/// A case run: its row and, when it ran, what the run produced (for its time series).
pub struct CaseRun {
    pub row: Row,
    pub report: Option<crate::run_summary::RunReport>,
}

/// Loads, resolves, runs and summarises a case; never panics (a panic is caught and becomes
/// status `panicked`), a scenario error becomes status `error` with its message.
pub fn run_case(case: &Case, success: &SuccessSpec) -> CaseRun {
    let ran = catch_unwind(AssertUnwindSafe(|| {
        let s = load_scenario(&case.scenario, &case.sets)?;
        let mut r = resolve(&s)?;
        crate::run_summary::run_resolved(&mut r, &mut |_| {})
    }));
    match ran {
        Ok(Ok(report)) => {
            let status = match &report.output.stop {
                sacm_core::sim::StopReason::Horizon => Status::Ok,
                sacm_core::sim::StopReason::Diverged { .. } => Status::Diverged,
                _ => Status::Failed,
            };
            let mut row = front(case, status, &report.output.stop.describe());
            cycle_columns(&report.json, success, &mut row);
            let mut figures = Row::new();
            flatten("", &report.json, &mut figures);
            for (k, v) in figures {
                // An axis named like a figure keeps its column; the figure takes a prefix.
                let key = if row.contains_key(&k) {
                    format!("summary.{k}")
                } else {
                    k
                };
                row.insert(key, v);
            }
            CaseRun {
                row,
                report: Some(report),
            }
        }
        Ok(Err(e)) => CaseRun {
            row: front(case, Status::Error, &e.to_string()),
            report: None,
        },
        Err(p) => {
            let why = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            CaseRun {
                row: front(case, Status::Panicked, &why),
                report: None,
            }
        }
    }
}
