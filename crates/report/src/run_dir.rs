//! A run's folder, as `sacm run --out DIR` leaves it and any host (the Python package's
//! `sacm.run(..., out=DIR)`) writes it: `scenario.toml`, `summary.json`, `events.json`,
//! `timeseries.parquet` and `timeseries.csv` where asked, `log.parquet` (what a robot would
//! have logged: [`crate::robot_log`]), and the figures.

use std::path::Path;

use sacm_core::sim::RunOutput;

use crate::error::ReportError;

/// What goes into a run's folder besides the run's output.
pub struct RunFiles<'a> {
    /// The scenario's name (the figures' title).
    pub name: &'a str,
    /// The resolved scenario as TOML (`scenario.toml`).
    pub scenario_toml: &'a str,
    /// The `summary.json` value.
    pub summary: &'a serde_json::Value,
    /// Write `timeseries.csv`.
    pub csv: bool,
    /// Write `timeseries.parquet` (feature `parquet`).
    pub parquet: bool,
    /// Write the figures.
    pub plots: bool,
}

fn text(path: &Path, s: &str) -> Result<(), ReportError> {
    std::fs::write(path, s).map_err(|e| ReportError::io(path, e))
}

/// Writes the folder `dir` (created with its parents).
pub fn write_run_dir(dir: &Path, f: &RunFiles, out: &RunOutput) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    text(&dir.join("scenario.toml"), f.scenario_toml)?;
    let summary = serde_json::to_string_pretty(f.summary).expect("a JSON value serialises");
    text(&dir.join("summary.json"), &(summary + "\n"))?;
    crate::write_events_json(&out.events, dir.join("events.json"))?;
    if f.csv {
        crate::write_csv(&out.tape, dir.join("timeseries.csv"))?;
    }
    #[cfg(feature = "parquet")]
    {
        if f.parquet {
            crate::write_parquet(&out.tape, dir.join("timeseries.parquet"))?;
        }
        // What a robot would have logged (`sacm identify`, `sacm replay` read it).
        crate::write_log_parquet(&out.tape, dir.join("log.parquet"))?;
    }
    if f.plots {
        crate::plot_run(&out.tape, &out.events, dir, f.name)?;
    }
    Ok(())
}
