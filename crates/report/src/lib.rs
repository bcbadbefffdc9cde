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
//! - [`error`]: [`ReportError`], which names the file involved.

pub mod error;
pub mod plots;
#[cfg(feature = "parquet")]
pub mod table;
pub mod writers;

pub use error::ReportError;
pub use plots::{plot_boxes, plot_run, BoxGroup, FIGURES};
#[cfg(feature = "parquet")]
pub use table::write_rows_parquet;
#[cfg(feature = "parquet")]
pub use writers::write_parquet;
pub use writers::{write_csv, write_events_json};
