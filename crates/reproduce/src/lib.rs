//! # sacm-reproduce
//!
//! Every experiment of Sections 4.6 and 5.7 and the switching cycle, each with the thesis's
//! algorithms as written ("faithful") and with our defaults ("default"), on the same
//! trajectory, disturbance seed, torque limits and rates, run in parallel; writes each run's
//! folder, `reproduction.json` (one row per reported figure) and `REPRODUCTION.md`. The one
//! implementation behind `sacm reproduce` and the Python package's `sacm.reproduce`.

mod experiments;
mod quantities;
mod report;
mod running;

use std::path::{Path, PathBuf};

use experiments::EXPERIMENTS;

/// Why a run or the report could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    #[error(transparent)]
    Load(#[from] sacm_io::LoadError),
    #[error(transparent)]
    Report(#[from] sacm_report::ReportError),
    #[error("cannot write '{path}': {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

/// What a reproduction produced.
pub struct Reproduction {
    /// One row per reported figure: `section`, `experiment`, `scenario`, `quantity`, `unit`,
    /// `thesis`, `faithful`, `default`, `better`, `why` (reproduction.json).
    pub rows: Vec<serde_json::Value>,
    /// Runs done (two per experiment).
    pub runs: usize,
    /// The runs that failed or did not reach their horizon, and why.
    pub errors: Vec<String>,
    /// `REPRODUCTION.md`.
    pub report: PathBuf,
}

/// The number of runs [`reproduce`] does (two per experiment; `quick`: the reduced form).
pub fn run_count(quick: bool) -> usize {
    2 * EXPERIMENTS.iter().filter(|e| !quick || e.quick).count()
}

/// Runs every experiment (`quick`: the reduced form, one per group and no plots) into
/// `out`; `progress` is called from the worker threads with each finished run's name.
pub fn reproduce(
    out: &Path,
    quick: bool,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Reproduction, ReproduceError> {
    let jobs: Vec<(usize, &str)> = EXPERIMENTS
        .iter()
        .enumerate()
        .filter(|(_, e)| !quick || e.quick)
        .flat_map(|(i, _)| [(i, "faithful"), (i, "default")])
        .collect();
    let results = running::run_all(&jobs, out, !quick, progress);
    report::write(quick, out, &jobs, &results)
}
