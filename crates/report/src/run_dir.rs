//! A run's folder, as `sacm run --out DIR` leaves it and any host (the Python package's
//! `sacm.run(..., out=DIR)`) writes it: `scenario.toml`, `summary.json`, `events.json`,
//! `timeseries.parquet` and `timeseries.csv` where asked, `log.parquet` (what a robot would
//! have logged: [`crate::robot_log`]), and the figures.
//!
//! [`RunDirStream`] writes the time series as the run goes (a [`RowSink`]): the files grow a
//! batch of rows at a time and the figures keep each column's decimated runs, so that what a
//! run holds does not grow with its horizon. [`write_run_dir`] writes a finished run's folder
//! through the same stream.

use std::ops::Range;
use std::path::{Path, PathBuf};

use sacm_core::sim::tape::{EventRecord, RowSink, Tape};
use sacm_core::sim::RunOutput;

use crate::error::ReportError;
use crate::plots::PlotStream;
use crate::writers::CsvStream;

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
    /// Record every k-th control instant in the files (the figures and the metrics see
    /// every instant).
    pub record_every: usize,
}

/// When `timeseries.csv` is written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CsvRule {
    Always,
    Never,
    /// When the recorded values (rows times columns) are at most this many.
    UpTo(u64),
}

impl CsvRule {
    /// Whether a series of `values` values is written as CSV.
    pub fn writes(self, values: u64) -> bool {
        match self {
            CsvRule::Always => true,
            CsvRule::Never => false,
            CsvRule::UpTo(max) => values <= max,
        }
    }
}

/// How a streamed run's folder records it.
#[derive(Clone, Debug)]
pub struct Recording {
    pub csv: CsvRule,
    pub parquet: bool,
    pub plots: bool,
    /// Every k-th control instant goes to the files (`1`: all).
    pub record_every: usize,
    /// The rows the run will give if it reaches its horizon (for [`CsvRule::UpTo`]).
    pub planned_rows: usize,
    /// The run's planned time axis, its first and last instant (the figures' decimation
    /// buckets divide it).
    pub span: (f64, f64),
}

/// Writes a run's time series into its folder as the rows arrive.
pub struct RunDirStream {
    dir: PathBuf,
    rec: Recording,
    started: bool,
    /// The run's index of the next row to arrive.
    next: usize,
    /// [`RunDirStream::planned_values`].
    values: u64,
    csv: Option<CsvStream>,
    #[cfg(feature = "parquet")]
    timeseries: Option<crate::writers::ParquetStream<std::fs::File>>,
    #[cfg(feature = "parquet")]
    log: Option<crate::writers::ParquetStream<std::fs::File>>,
    plots: Option<PlotStream>,
    error: Option<ReportError>,
    /// The recorded rows of the current batch.
    picked: Vec<usize>,
}

fn text(path: &Path, s: &str) -> Result<(), ReportError> {
    std::fs::write(path, s).map_err(|e| ReportError::io(path, e))
}

impl RunDirStream {
    /// Creates `dir` (with its parents); the files are created with the first rows.
    pub fn create(dir: &Path, rec: Recording) -> Result<Self, ReportError> {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
        let plots = rec
            .plots
            .then(|| PlotStream::new(crate::plots::time_span(rec.span)));
        Ok(Self {
            dir: dir.to_path_buf(),
            rec,
            started: false,
            next: 0,
            values: 0,
            csv: None,
            #[cfg(feature = "parquet")]
            timeseries: None,
            #[cfg(feature = "parquet")]
            log: None,
            plots,
            error: None,
            picked: Vec::new(),
        })
    }

    /// Whether `timeseries.csv` is being written (decided with the first rows).
    pub fn writes_csv(&self) -> bool {
        self.csv.is_some()
    }

    /// The values the recorded series has if the run reaches its horizon (rows kept times
    /// columns; known with the first rows): what [`CsvRule::UpTo`] is judged on.
    pub fn planned_values(&self) -> u64 {
        self.values
    }

    fn start(&mut self, tape: &Tape) -> Result<(), ReportError> {
        self.started = true;
        let k = self.rec.record_every.max(1);
        self.values = self.rec.planned_rows.div_ceil(k) as u64 * tape.columns.len() as u64;
        if self.rec.csv.writes(self.values) {
            self.csv = Some(CsvStream::create(&self.dir.join("timeseries.csv"), tape)?);
        }
        #[cfg(feature = "parquet")]
        {
            use crate::robot_log::{log_sources, TORQUE_TIMING_KEY};
            use crate::writers::ParquetStream;
            let file = |name: &str| {
                let path = self.dir.join(name);
                std::fs::File::create(&path)
                    .map(|f| (f, path.clone()))
                    .map_err(|e| ReportError::io(&path, e))
            };
            if self.rec.parquet {
                let (f, path) = file("timeseries.parquet")?;
                let names = tape
                    .columns
                    .iter()
                    .map(|c| (c.name.as_str(), c.unit.as_str()));
                self.timeseries = Some(ParquetStream::new(names, &tape.joints, &[], f, &path)?);
            }
            // What a robot would have logged (`sacm identify`, `sacm replay` read it): the
            // torque held over each period, or sampled when only every k-th instant is kept.
            let (f, path) = file("log.parquet")?;
            let sources = log_sources(tape);
            let names = sources.iter().map(|c| (c.name.as_str(), c.unit.as_str()));
            let timing = if k == 1 { "zero-order-hold" } else { "sampled" };
            self.log = Some(ParquetStream::new(
                names,
                &tape.joints,
                &[(TORQUE_TIMING_KEY, timing)],
                f,
                &path,
            )?);
        }
        Ok(())
    }

    fn write(
        &mut self,
        tape: &Tape,
        rows: Range<usize>,
        events: &[EventRecord],
    ) -> Result<(), ReportError> {
        if let Some(p) = &mut self.plots {
            p.rows(tape, rows.clone(), events);
        }
        if !self.started {
            self.start(tape)?;
        }
        let k = self.rec.record_every.max(1);
        let first = self.next;
        self.next += rows.len();
        self.picked.clear();
        self.picked.extend(
            rows.clone()
                .filter(|r| (first + r - rows.start).is_multiple_of(k)),
        );
        if self.picked.is_empty() {
            return Ok(());
        }
        if let Some(c) = &mut self.csv {
            c.rows(tape, self.picked.iter().copied())?;
        }
        #[cfg(feature = "parquet")]
        {
            let picked = &self.picked;
            // The sum of a column's parts at the recorded rows.
            let gather = |parts: &[&[f64]]| -> Vec<f64> {
                picked
                    .iter()
                    .map(|&r| parts[1..].iter().fold(parts[0][r], |a, p| a + p[r]))
                    .collect()
            };
            if let Some(w) = &mut self.timeseries {
                w.write(tape.columns.iter().map(|c| gather(&[&c.values])).collect())?;
            }
            if let Some(w) = &mut self.log {
                let sources = crate::robot_log::log_sources(tape);
                w.write(sources.iter().map(|c| gather(&c.parts)).collect())?;
            }
        }
        Ok(())
    }

    /// Closes the time series, draws the figures and writes `scenario.toml`, `summary.json`
    /// and `events.json`: the folder complete. The first error met while streaming, if any,
    /// is returned here.
    pub fn finish(mut self, f: &RunFiles, events: &[EventRecord]) -> Result<(), ReportError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let dir = self.dir.clone();
        text(&dir.join("scenario.toml"), f.scenario_toml)?;
        let summary = serde_json::to_string_pretty(f.summary).expect("a JSON value serialises");
        text(&dir.join("summary.json"), &(summary + "\n"))?;
        crate::write_events_json(events, dir.join("events.json"))?;
        if let Some(c) = self.csv.take() {
            c.close()?;
        }
        #[cfg(feature = "parquet")]
        {
            if let Some(w) = self.timeseries.take() {
                w.close()?;
            }
            if let Some(w) = self.log.take() {
                w.close()?;
            }
        }
        if let Some(p) = self.plots.take() {
            p.finish(events, &dir, f.name)?;
        }
        Ok(())
    }
}

impl RowSink for RunDirStream {
    fn rows(&mut self, tape: &Tape, rows: Range<usize>, events: &[EventRecord]) {
        if self.error.is_none() {
            if let Err(e) = self.write(tape, rows, events) {
                self.error = Some(e);
            }
        }
    }
}

/// Writes the folder `dir` (created with its parents) of a finished run.
pub fn write_run_dir(dir: &Path, f: &RunFiles, out: &RunOutput) -> Result<(), ReportError> {
    crate::writers::checked_len(&out.tape, dir)?;
    let t = out.tape.column("t").unwrap_or(&[]);
    let seen = crate::plots::finite_span(t).unwrap_or((0.0, 0.0));
    let mut s = RunDirStream::create(
        dir,
        Recording {
            csv: if f.csv {
                CsvRule::Always
            } else {
                CsvRule::Never
            },
            parquet: f.parquet,
            plots: f.plots,
            record_every: f.record_every,
            planned_rows: out.tape.len(),
            span: seen,
        },
    )?;
    s.rows(&out.tape, 0..out.tape.len(), &out.events);
    s.finish(f, &out.events)
}
