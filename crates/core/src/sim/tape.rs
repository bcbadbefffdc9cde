//! The time series a run records: named columns of equal length, preallocated for the whole
//! horizon so that recording a step allocates nothing.
//!
//! Column names (joints numbered from 1, as in the thesis): `t` (s); per joint `i`:
//! `q{i}`, `qd{i}` (measured by the plant, rad or m), `q_d{i}`, `qd_d{i}` (desired),
//! `e{i} = q_d{i} - q{i}` (servo error), `tau{i}` (applied, after saturation), `tau_cmd{i}`
//! (commanded), `dist{i}` (disturbance torque), `qdd_d{i}` (desired acceleration); `q_m{i}`,
//! `qd_m{i}` (what the sensors reported, faults included; only with realistic sensors or
//! faults, otherwise equal to `q{i}`, `qd{i}`); and `tip_x`, `tip_y`, `tip_z`, `tip_d_x`,
//! `tip_d_y`, `tip_d_z` (m), `tip_error` (mm, distance between actual and desired tip).
//! Controllers may add columns of their own (`Controller::view_columns`): estimators and
//! adaptive laws add `hat_<param>` (the estimate), and the runner then adds `true_<param>`
//! (the plant's true value in the same base coordinates, events included).

/// One named column with its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// Equal-length columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tape {
    pub columns: Vec<Column>,
    /// Joint names, in model order (for legends).
    pub joints: Vec<String>,
}

/// Something that happened at a time (an event applied, a saturation onset, a stop).
#[derive(Clone, Debug, PartialEq)]
pub struct EventRecord {
    pub t: f64,
    /// `payload-change`, ..., `controller:switch`, `controller:tracking`, `controller:guard`,
    /// `stop`.
    pub kind: String,
    /// Human-readable; programs read [`EventRecord::data`].
    pub detail: String,
    pub data: crate::control::EventData,
}

/// Receives a run's rows as they are recorded: every row, in order, a chunk at a time
/// ([`super::Simulation::run_with`]). Metrics, file writers and plots that must not hold the
/// whole run are sinks.
pub trait RowSink {
    /// The rows `rows` of `tape` are new since the last call (a streaming run clears the tape
    /// after each call, a kept one does not); `events` is every event recorded so far (those
    /// at the new rows' instants included).
    fn rows(&mut self, tape: &Tape, rows: std::ops::Range<usize>, events: &[EventRecord]);
}

/// A sink that drops everything.
impl RowSink for () {
    fn rows(&mut self, _: &Tape, _: std::ops::Range<usize>, _: &[EventRecord]) {}
}

/// Several sinks fed in turn.
pub struct Tee<'a>(pub Vec<&'a mut dyn RowSink>);

impl RowSink for Tee<'_> {
    fn rows(&mut self, tape: &Tape, rows: std::ops::Range<usize>, events: &[EventRecord]) {
        for s in &mut self.0 {
            s.rows(tape, rows.clone(), events);
        }
    }
}

impl Tape {
    /// An empty tape with the given columns, each with room for `capacity` rows.
    pub fn with_columns(
        joints: Vec<String>,
        columns: &[(String, String)],
        capacity: usize,
    ) -> Self {
        Self {
            columns: columns
                .iter()
                .map(|(n, u)| Column {
                    name: n.clone(),
                    unit: u.clone(),
                    values: Vec::with_capacity(capacity),
                })
                .collect(),
            joints,
        }
    }
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
    /// A copy with every `k`-th row from the first (`output.record_every`).
    pub fn every(&self, k: usize) -> Tape {
        let k = k.max(1);
        Tape {
            columns: self
                .columns
                .iter()
                .map(|c| Column {
                    name: c.name.clone(),
                    unit: c.unit.clone(),
                    values: c.values.iter().step_by(k).copied().collect(),
                })
                .collect(),
            joints: self.joints.clone(),
        }
    }
    /// Drops every row, keeping the columns and their capacity.
    pub fn clear(&mut self) {
        for c in &mut self.columns {
            c.values.clear();
        }
    }
    /// Appends one row (values in column order); allocation-free while within capacity.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.values.push(*v);
        }
    }
}

/// Rows gathered row-major and moved into a [`Tape`]'s columns a block at a time. Pushing a
/// row straight into the tape touches every column's vector (its length, capacity and end)
/// once per row; the block touches them once per [`RowBlock::ROWS`] rows, so that recording
/// a step costs a copy of one contiguous row. [`RowBlock::flush`] moves what is left.
#[derive(Clone, Debug)]
pub struct RowBlock {
    cols: usize,
    buf: Vec<f64>,
}

impl RowBlock {
    /// Rows per block (a block of 32 columns is 16 KiB).
    pub const ROWS: usize = 64;
    pub fn new(cols: usize) -> Self {
        Self {
            cols,
            buf: Vec::with_capacity(cols * Self::ROWS),
        }
    }
    /// Appends one row (values in column order); a full block goes to `tape`. Allocation-free.
    #[inline]
    pub fn push(&mut self, row: &[f64], tape: &mut Tape) {
        debug_assert_eq!(row.len(), self.cols);
        self.buf.extend_from_slice(row);
        if self.buf.len() == self.cols * Self::ROWS {
            self.flush(tape);
        }
    }
    /// Moves the gathered rows into `tape`'s columns.
    pub fn flush(&mut self, tape: &mut Tape) {
        if self.cols > 0 {
            for (j, c) in tape.columns.iter_mut().enumerate() {
                c.values
                    .extend(self.buf.iter().skip(j).step_by(self.cols).copied());
            }
        }
        self.buf.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tape(cols: usize, rows: usize) -> Tape {
        let names: Vec<(String, String)> =
            (0..cols).map(|j| (format!("c{j}"), "u".into())).collect();
        Tape::with_columns(vec![], &names, rows)
    }

    /// `every(k)` keeps rows 0, k, 2k, ... of every column (and everything for k = 0 or 1).
    #[test]
    fn every_keeps_each_kth_row_from_the_first() {
        let mut t = tape(2, 10);
        for r in 0..10 {
            t.push_row(&[r as f64, -(r as f64)]);
        }
        let e = t.every(4);
        assert_eq!(e.column("c0").unwrap(), &[0.0, 4.0, 8.0]);
        assert_eq!(e.column("c1").unwrap(), &[-0.0, -4.0, -8.0]);
        assert_eq!(t.every(1), t);
        assert_eq!(t.every(0), t);
    }

    /// The block gives the tape `push_row` gives, for row counts around the block size (the
    /// last, partial block moved by `flush`, as the runner does when a run stops early).
    #[test]
    fn row_block_records_what_push_row_records() {
        for rows in [0, 1, 63, 64, 65, 200] {
            let cols = 5;
            let (mut direct, mut blocked) = (tape(cols, rows), tape(cols, rows));
            let mut block = RowBlock::new(cols);
            for r in 0..rows {
                let row: Vec<f64> = (0..cols).map(|j| (r * 10 + j) as f64 * 0.5).collect();
                direct.push_row(&row);
                block.push(&row, &mut blocked);
            }
            block.flush(&mut blocked);
            assert_eq!(direct, blocked, "{rows} rows");
            assert_eq!(blocked.len(), rows);
        }
    }
}
