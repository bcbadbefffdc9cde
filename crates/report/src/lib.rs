//! # sacm-report
//!
//! Files a run leaves behind: its [`Tape`](sacm_core::sim::tape::Tape) as CSV or Parquet, its
//! [`EventRecord`](sacm_core::sim::tape::EventRecord)s as JSON, and thesis-style figures as
//! SVG and PNG. Everything written is deterministic (same input, byte-identical files), and
//! nothing needs a system library or font: the PNG text uses an embedded DejaVu Sans.
//!
//! - [`writers`]: [`write_csv`], `write_parquet` (feature `parquet`, on by default),
//!   [`write_events_json`].
//! - `table` (feature `parquet`): `write_rows_parquet`, a sweep's table of flat rows.
//! - [`plots`]: [`plot_run`] (the figures of [`FIGURES`]).
//! - [`robot_log`]: robot logs (CSV, Parquet) for `sacm identify` / `replay`, and a run's
//!   `log.parquet`.
//! - [`run_dir`]: [`write_run_dir`], a run's whole folder (`sacm run --out`, `sacm.run(out=)`).
//! - [`error`]: [`ReportError`], which names the file involved.

pub mod error;
pub mod plots;
pub mod robot_log;
pub mod run_dir;
#[cfg(feature = "parquet")]
pub mod table;
pub mod writers;

pub use error::ReportError;
pub use plots::{
    plot_boxes, plot_identification, plot_run, plot_torque_fit, BoxGroup, PlotStream, FIGURES,
};
#[cfg(feature = "parquet")]
pub use robot_log::{log_sources, write_log_parquet};
pub use robot_log::{read_robot_log, LogOptions};
pub use run_dir::{write_run_dir, CsvRule, Recording, RunDirStream, RunFiles};
#[cfg(feature = "parquet")]
pub use table::{write_rows_parquet, write_rows_parquet_to};
pub use writers::{events_value, write_csv, write_events_json};
#[cfg(feature = "parquet")]
pub use writers::{write_parquet, write_parquet_to};
