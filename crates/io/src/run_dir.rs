//! A resolved scenario run into its folder as it goes: what `sacm run --out` and
//! `sacm.run(..., out=, stream=True)` do. The time series stream into the folder
//! (`sacm_report::RunDirStream`: CSV, Parquet, `log.parquet`, the figures' decimated
//! columns), the metrics are read as the rows pass, and the run keeps no time series in
//! memory, so what it holds does not grow with the horizon (BENCHMARKS.md).

use std::path::Path;

use thiserror::Error;

use crate::resolve::Resolved;
use crate::run_summary::{run_resolved_with, RunReport};
use crate::LoadError;

/// Why a run into a folder failed (a run that diverges is not a failure: its report says so).
#[derive(Debug, Error)]
pub enum RunDirError {
    #[error(transparent)]
    Load(#[from] LoadError),
    #[error(transparent)]
    Report(#[from] sacm_report::ReportError),
}

/// What [`run_into_dir`] returns: the run's report (its tape empty) and whether
/// `timeseries.csv` was written, with the values the series holds.
pub struct RunDir {
    pub report: RunReport,
    pub csv_written: bool,
    pub values: usize,
}

/// Runs `r` into `dir` (created with its parents), streaming; `scenario_toml` is the resolved
/// scenario's text (`scenario.toml`), `progress` gets the simulated time now and then.
pub fn run_into_dir(
    r: &mut Resolved,
    dir: &Path,
    scenario_toml: &str,
    progress: &mut dyn FnMut(f64),
) -> Result<RunDir, RunDirError> {
    let out = r.scenario.output.clone();
    let steps = r.simulation.steps();
    let period = r.simulation.cfg.control_period;
    let mut stream = sacm_report::RunDirStream::create(
        dir,
        sacm_report::Recording {
            csv: out.csv.rule(),
            parquet: out.parquet,
            plots: out.plots,
            record_every: out.record_every,
            planned_rows: steps + 1,
            span: (0.0, steps as f64 * period),
        },
    )?;
    let report = run_resolved_with(r, progress, &mut stream, false)?;
    let (csv_written, values) = (stream.writes_csv(), stream.planned_values() as usize);
    let files = sacm_report::RunFiles {
        name: &r.scenario.name,
        scenario_toml,
        summary: &report.json,
        csv: csv_written,
        parquet: out.parquet,
        plots: out.plots,
        record_every: out.record_every,
    };
    stream.finish(&files, &report.output.events)?;
    Ok(RunDir {
        report,
        csv_written,
        values,
    })
}
