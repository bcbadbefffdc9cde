//! Robot logs: what `sacm identify` and `sacm replay` read, and the `log.parquet` every run
//! writes.
//!
//! A log is a table (CSV with a header line, or Parquet) whose columns use the names of sacm's
//! own time series: `t` (s), `q1..qn`, optionally `qd1..qdn` (differentiated from `q` when
//! absent), `tau1..taun` (measured joint torques), optionally `qdd1..` (measured
//! accelerations), `tau_m1..` (the torque the controller was told it applied: what the drives
//! report) and the reference `q_d1..`, `qd_d1..`, `qdd_d1..`, in the model's joint order.
//! [`LogOptions`] maps other names and units. A run's `log.parquet` holds what a robot would
//! log: the sensors' outputs (`q`, `qd`, and `qdd` where the sensors give it; faults
//! included), the torque the joints feel (applied plus disturbance, held over each control
//! period: schema metadata `sacm.torque_timing = "zero-order-hold"`), the drives' torque
//! `tau_m` and the reference.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use sacm_core::identification::{RobotLog, TorqueTiming};
use sacm_core::sim::tape::Tape;

use crate::error::ReportError;

/// Schema metadata key of the torque's timing (`"zero-order-hold"` or `"sampled"`).
pub const TORQUE_TIMING_KEY: &str = "sacm.torque_timing";

/// How a log's columns and units map to sacm's.
#[derive(Clone, Debug, PartialEq)]
pub struct LogOptions {
    /// `(log column, sacm column)`: `("joint1_pos", "q1")`.
    pub rename: Vec<(String, String)>,
    /// Angles (and angular velocities) in degrees. Default false (rad).
    pub degrees: bool,
    /// Factor from the log's torque unit to N m (N for a prismatic joint): 1e-3 for mN m.
    /// Default 1.
    pub torque_scale: f64,
    /// Factor from the log's time unit to s: 1e-3 for ms. Default 1.
    pub time_scale: f64,
    /// The torque's timing; `None`: the file's metadata, else sampled.
    pub torque_timing: Option<TorqueTiming>,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            rename: Vec::new(),
            degrees: false,
            torque_scale: 1.0,
            time_scale: 1.0,
            torque_timing: None,
        }
    }
}

fn bad(
    path: &Path,
    field: impl Into<String>,
    value: impl Into<String>,
    expected: impl Into<String>,
) -> ReportError {
    ReportError::Log {
        path: path.to_path_buf(),
        field: field.into(),
        value: value.into(),
        expected: expected.into(),
    }
}

/// Named columns and the file's metadata.
struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    metadata: HashMap<String, String>,
}

fn read_csv(path: &Path) -> Result<Table, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| {
        bad(
            path,
            "header",
            "(none)",
            "a header line t, q1, ..., tau1, ...",
        )
    })?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != names.len() {
            return Err(bad(
                path,
                format!("line {line}"),
                format!("{} cells", cells.len()),
                format!("{} cells (as the header)", names.len()),
            ));
        }
        for (c, (cell, col)) in cells.iter().zip(columns.iter_mut()).enumerate() {
            let v: f64 = cell.trim().parse().map_err(|_| {
                bad(
                    path,
                    format!("line {line} column {} ({})", c + 1, names[c]),
                    format!("'{}'", cell.trim()),
                    "a number",
                )
            })?;
            col.push(v);
        }
    }
    Ok(Table {
        names,
        columns,
        metadata: HashMap::new(),
    })
}

#[cfg(feature = "parquet")]
fn read_parquet(path: &Path) -> Result<Table, ReportError> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float32Type, Float64Type, Int32Type, Int64Type};
    use arrow_schema::DataType;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    let file = std::fs::File::open(path).map_err(|e| ReportError::io(path, e))?;
    let pq = |source| ReportError::Parquet {
        path: path.to_path_buf(),
        source,
    };
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq)?;
    let schema = builder.schema().clone();
    let metadata: HashMap<String, String> = schema
        .metadata()
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let mut columns = vec![Vec::new(); names.len()];
    for batch in builder.build().map_err(pq)? {
        let batch = batch.map_err(|source| ReportError::Arrow {
            path: path.to_path_buf(),
            source,
        })?;
        for (k, col) in batch.columns().iter().enumerate() {
            let out = &mut columns[k];
            match col.data_type() {
                DataType::Float64 => out.extend(
                    col.as_primitive::<Float64Type>()
                        .iter()
                        .map(|v| v.unwrap_or(f64::NAN)),
                ),
                DataType::Float32 => out.extend(
                    col.as_primitive::<Float32Type>()
                        .iter()
                        .map(|v| v.map_or(f64::NAN, f64::from)),
                ),
                DataType::Int64 => out.extend(
                    col.as_primitive::<Int64Type>()
                        .iter()
                        .map(|v| v.map_or(f64::NAN, |x| x as f64)),
                ),
                DataType::Int32 => out.extend(
                    col.as_primitive::<Int32Type>()
                        .iter()
                        .map(|v| v.map_or(f64::NAN, f64::from)),
                ),
                // Columns of other types are not read (they cannot be a log's signals).
                _ => {}
            }
        }
    }
    Ok(Table {
        names,
        columns,
        metadata,
    })
}

fn read_table(path: &Path) -> Result<Table, ReportError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
    {
        Some(e) if e == "csv" => read_csv(path),
        #[cfg(feature = "parquet")]
        Some(e) if e == "parquet" || e == "pq" => read_parquet(path),
        _ => Err(bad(
            path,
            "log",
            path.display().to_string(),
            "a .csv or .parquet file",
        )),
    }
}

/// Reads the log at `path` for a model whose joints are prismatic where `prismatic` says
/// (degrees apply to the others). Missing required columns, ragged or non-finite values and
/// unknown renames are errors naming the column.
pub fn read_robot_log(
    path: &Path,
    prismatic: &[bool],
    opts: &LogOptions,
) -> Result<RobotLog, ReportError> {
    for (name, v) in [
        ("torque_scale", opts.torque_scale),
        ("time_scale", opts.time_scale),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(path, name, v.to_string(), "a positive factor"));
        }
    }
    let table = read_table(path)?;
    let mut index: HashMap<String, usize> = HashMap::new();
    for (k, name) in table.names.iter().enumerate() {
        index.insert(name.clone(), k);
    }
    for (from, to) in &opts.rename {
        let k = *index.get(from).ok_or_else(|| {
            bad(
                path,
                "--column",
                format!("{from}={to}"),
                format!("a column of the log ({})", table.names.join(", ")),
            )
        })?;
        index.insert(to.clone(), k);
    }
    let n = prismatic.len();
    let get = |name: &str| index.get(name).map(|&k| &table.columns[k]);
    let t: Vec<f64> = get("t")
        .ok_or_else(|| {
            bad(
                path,
                "t",
                "(missing)",
                format!("a time column 't' (columns: {})", table.names.join(", ")),
            )
        })?
        .iter()
        .map(|v| v * opts.time_scale)
        .collect();
    let angle = if opts.degrees {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    let series = |prefix: &str,
                  scale: &dyn Fn(usize) -> f64,
                  required: bool|
     -> Result<Option<Vec<Vec<f64>>>, ReportError> {
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let name = format!("{prefix}{}", i + 1);
            match get(&name) {
                Some(c) => out.push(c.iter().map(|v| v * scale(i)).collect()),
                None if !required && i == 0 => return Ok(None),
                None => {
                    return Err(bad(
                        path,
                        name.clone(),
                        "(missing)",
                        format!("columns {prefix}1..{prefix}{n} (one per joint of the model; --column LOG=SACM renames)"),
                    ))
                }
            }
        }
        Ok(Some(out))
    };
    // A log of more joints than the model: refused, not silently cut.
    let extra = format!("q{}", n + 1);
    if get(&extra).is_some() {
        return Err(bad(
            path,
            extra,
            "(present)",
            format!("columns for the model's {n} joints only (is this the log of another arm?)"),
        ));
    }
    let pos = |i: usize| if prismatic[i] { 1.0 } else { angle };
    let tq = |_: usize| opts.torque_scale;
    let q = series("q", &pos, true)?.unwrap_or_default();
    let qd = series("qd", &pos, false)?;
    let tau = series("tau", &tq, true)?.unwrap_or_default();
    let qdd = series("qdd", &pos, false)?;
    let tau_m = series("tau_m", &tq, false)?;
    let reference = match (
        series("q_d", &pos, false)?,
        series("qd_d", &pos, false)?,
        series("qdd_d", &pos, false)?,
    ) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let torque_timing = match opts.torque_timing {
        Some(t) => t,
        None => match table.metadata.get(TORQUE_TIMING_KEY).map(|s| s.as_str()) {
            Some("zero-order-hold") => TorqueTiming::ZeroOrderHold,
            _ => TorqueTiming::Sampled,
        },
    };
    let log = RobotLog {
        t,
        q,
        qd,
        tau,
        qdd,
        tau_m,
        torque_timing,
        reference,
    };
    log.check(n)
        .map_err(|e| bad(path, "log", e.to_string(), "a log matching the model"))?;
    Ok(log)
}

/// The columns of the log a run leaves (`log.parquet`), borrowed from its tape: the sensors'
/// `q`, `qd` (the tape's `q_m`, `qd_m` where recorded), `qdd` (`qdd_m`), `tau + dist`, the
/// drives' `tau_m` (the tape's `tau` where no fault recorded its own), and the reference.
#[cfg(feature = "parquet")]
pub fn log_sources(tape: &Tape) -> Vec<crate::writers::ColumnSource<'_>> {
    use crate::writers::ColumnSource;
    let n = tape.joints.len();
    let find = |name: &str| tape.index(name).map(|k| &tape.columns[k]);
    let mut out = Vec::new();
    // Column `out` from the first of `names` the tape has (plus `add`, summed).
    let mut push = |out_name: String, names: &[String], add: Option<String>| {
        if let Some(c) = names.iter().find_map(|s| find(s)) {
            let mut parts = vec![&c.values[..]];
            if let Some(d) = add.as_deref().and_then(find) {
                parts.push(&d.values[..]);
            }
            out.push(ColumnSource {
                name: out_name,
                unit: c.unit.clone(),
                parts,
            });
        }
    };
    push("t".into(), &["t".into()], None);
    for (name, sensed) in [("q", "q_m"), ("qd", "qd_m")] {
        for i in 1..=n {
            push(
                format!("{name}{i}"),
                &[format!("{sensed}{i}"), format!("{name}{i}")],
                None,
            );
        }
    }
    for i in 1..=n {
        push(
            format!("tau{i}"),
            &[format!("tau{i}")],
            Some(format!("dist{i}")),
        );
    }
    for i in 1..=n {
        push(format!("qdd{i}"), &[format!("qdd_m{i}")], None);
    }
    for i in 1..=n {
        push(
            format!("tau_m{i}"),
            &[format!("tau_m{i}"), format!("tau{i}")],
            None,
        );
    }
    for prefix in ["q_d", "qd_d", "qdd_d"] {
        for i in 1..=n {
            push(format!("{prefix}{i}"), &[format!("{prefix}{i}")], None);
        }
    }
    out
}

/// Writes [`log_sources`] of `tape` as Parquet at `path`, the torque marked as held.
#[cfg(feature = "parquet")]
pub fn write_log_parquet(tape: &Tape, path: impl AsRef<Path>) -> Result<(), ReportError> {
    let path: PathBuf = path.as_ref().to_path_buf();
    let file = std::fs::File::create(&path).map_err(|e| ReportError::io(&path, e))?;
    crate::writers::write_sources_to(
        &log_sources(tape),
        &tape.joints,
        file,
        &path,
        &[(TORQUE_TIMING_KEY, "zero-order-hold")],
    )
}
