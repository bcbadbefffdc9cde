//! A run's figures drawn from what the rows leave as they pass: each column's runs, decimated
//! online ([`RunsBuilder`]), so that plotting an hour's run holds a few thousand points per
//! column, not the run.

use std::ops::Range;
use std::path::{Path, PathBuf};

use sacm_core::sim::tape::{EventRecord, RowSink, Tape};

use super::series::{finite_range, RunsBuilder};
use crate::error::ReportError;

/// A line's finite runs of `(t, y)` points.
pub(super) type Runs = Vec<Vec<(f64, f64)>>;

/// Every column's decimated runs (what [`super::figures::figures`] draws from).
pub(super) struct Decimated {
    /// Name and unit of each column, in tape order.
    pub(super) columns: Vec<(String, String)>,
    pub(super) joints: Vec<String>,
    /// Each column's runs (`None`: not drawn, [`super::figures::drawn`]).
    pub(super) runs: Vec<Option<Runs>>,
    /// Rows seen.
    pub(super) samples: usize,
}

impl Decimated {
    pub(super) fn column(&self, name: &str) -> Option<&[Vec<(f64, f64)>]> {
        self.columns
            .iter()
            .position(|c| c.0 == name)
            .and_then(|k| self.runs[k].as_deref())
    }
}

/// The figures of [`super::plot_run`] built as a run's rows arrive (a [`RowSink`]), then
/// drawn by [`PlotStream::finish`].
pub struct PlotStream {
    /// The span the decimation buckets divide (the run's planned time axis).
    buckets: (f64, f64),
    columns: Vec<(String, String)>,
    joints: Vec<String>,
    t: Option<usize>,
    builders: Vec<Option<RunsBuilder>>,
    samples: usize,
    t_seen: Option<(f64, f64)>,
}

impl PlotStream {
    /// Buckets over `buckets` (the run's time axis: its first and last instant).
    pub fn new(buckets: (f64, f64)) -> Self {
        Self {
            buckets,
            columns: Vec::new(),
            joints: Vec::new(),
            t: None,
            builders: Vec::new(),
            samples: 0,
            t_seen: None,
        }
    }

    /// Draws the figures into `out_dir` as [`super::plot_run`] does and returns their paths.
    pub fn finish(
        self,
        events: &[EventRecord],
        out_dir: impl AsRef<Path>,
        title: &str,
    ) -> Result<Vec<PathBuf>, ReportError> {
        let out_dir = out_dir.as_ref();
        let Some(t_range) = self.t_seen else {
            return Ok(Vec::new());
        };
        let Some(t_range) = super::time_axis(t_range, out_dir)? else {
            return Ok(Vec::new());
        };
        let d = Decimated {
            columns: self.columns,
            joints: self.joints,
            runs: self
                .builders
                .into_iter()
                .map(|b| b.map(RunsBuilder::finish))
                .collect(),
            samples: self.samples,
        };
        let mut written = Vec::new();
        for fig in super::figures(&d, title) {
            let svg = out_dir.join(format!("{}.svg", fig.stem));
            super::write_svg(&svg, &fig, events, t_range)?;
            written.push(svg);
            let png = out_dir.join(format!("{}.png", fig.stem));
            super::write_png(&png, &fig, events, t_range)?;
            written.push(png);
        }
        Ok(written)
    }
}

impl RowSink for PlotStream {
    fn rows(&mut self, tape: &Tape, rows: Range<usize>, _: &[EventRecord]) {
        if self.t.is_none() {
            self.t = Some(tape.index("t").unwrap_or(usize::MAX));
            self.columns = tape
                .columns
                .iter()
                .map(|c| (c.name.clone(), c.unit.clone()))
                .collect();
            self.joints = tape.joints.clone();
            self.builders = tape
                .columns
                .iter()
                .map(|c| super::figures::drawn(&c.name).then(|| RunsBuilder::new(self.buckets)))
                .collect();
        }
        let Some(t) = self.t.and_then(|k| tape.columns.get(k)) else {
            return;
        };
        let t = &t.values[rows.clone()];
        if let Some((lo, hi)) = finite_range(t.iter().copied()) {
            self.t_seen = Some(match self.t_seen {
                None => (lo, hi),
                Some((a, b)) => (a.min(lo), b.max(hi)),
            });
        }
        for (b, c) in self.builders.iter_mut().zip(&tape.columns) {
            let Some(b) = b else {
                continue;
            };
            for (&ti, &yi) in t.iter().zip(&c.values[rows.clone()]) {
                b.push(ti, yi);
            }
        }
        self.samples += rows.len();
    }
}
