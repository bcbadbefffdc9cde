//! [`MetricsAccumulator`]: the metrics of [`super::metrics`] computed as the rows arrive, so
//! that a run streamed to disk is summarised without being kept. What it holds: running
//! maxima and sums, the state of the open event window and of each estimated parameter, the
//! faults' windows, and the last `max(steady_window, pre_window) + T` seconds of the time,
//! the tip error, the servo errors and the estimation errors (the windows read at an event
//! and at the end).

use std::collections::VecDeque;
use std::ops::Range;

use super::fault_metrics::FaultWindows;
use super::metrics::{switching, EventMetrics, IdentificationMetrics, MetricsConfig, Summary};
use super::tape::{EventRecord, RowSink, Tape};
use crate::control::EventData;

/// Where each column the metrics read sits in the tape.
struct Layout {
    n: usize,
    t: usize,
    tip: Option<usize>,
    e: Vec<Option<usize>>,
    tau: Vec<Option<usize>>,
    mode: Option<usize>,
    safe: Option<usize>,
    /// The estimated parameters (`hat_x` with a `true_x`), in tape order.
    params: Vec<String>,
    units: Vec<String>,
    hat: Vec<usize>,
    truth: Vec<usize>,
    /// Each parameter's unit group (indices into `groups`).
    group: Vec<usize>,
    groups: Vec<Vec<usize>>,
}

impl Layout {
    fn of(tape: &Tape) -> Self {
        let n = tape.joints.len();
        let per_joint = |p: &str| (1..=n).map(|i| tape.index(&format!("{p}{i}"))).collect();
        let (mut params, mut units, mut hat, mut truth) = (vec![], vec![], vec![], vec![]);
        for (k, c) in tape.columns.iter().enumerate() {
            let Some(name) = c.name.strip_prefix("hat_") else {
                continue;
            };
            if let Some(j) = tape.index(&format!("true_{name}")) {
                params.push(name.to_string());
                units.push(c.unit.clone());
                hat.push(k);
                truth.push(j);
            }
        }
        let mut names: Vec<&String> = Vec::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let group = units
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let g = names.iter().position(|v| *v == u).unwrap_or_else(|| {
                    names.push(u);
                    groups.push(Vec::new());
                    groups.len() - 1
                });
                groups[g].push(i);
                g
            })
            .collect();
        Self {
            n,
            t: tape.index("t").unwrap_or(usize::MAX),
            tip: tape.index("tip_error"),
            e: per_joint("e"),
            tau: per_joint("tau"),
            mode: tape.index("mode"),
            safe: tape.index("safe_mode"),
            params,
            units,
            hat,
            truth,
            group,
            groups,
        }
    }
}

/// The last instant a signal was outside its band, as the rows arrive.
#[derive(Clone, Debug, Default)]
struct Outside {
    seen: bool,
    /// The latest row was outside.
    pending: bool,
    /// The time of the row after the last row outside.
    after: f64,
}

impl Outside {
    fn row(&mut self, t: f64, outside: bool) {
        if self.pending {
            self.after = t;
            self.pending = false;
        }
        if outside {
            self.seen = true;
            self.pending = true;
        }
    }
    /// `0` if never outside, `None` if outside at the last row, else the first instant back
    /// inside for good, from `t0`.
    fn time(&self, t0: f64) -> Option<f64> {
        match (self.seen, self.pending) {
            (false, _) => Some(0.0),
            (true, true) => None,
            (true, false) => Some(self.after - t0),
        }
    }
}

/// The event window being read (from a plant event to the next).
struct OpenEvent {
    t: f64,
    kind: String,
    baseline: f64,
    band: f64,
    max_dev: f64,
    m0: Vec<f64>,
    joint_dev: Vec<f64>,
    outside: Outside,
}

/// One estimated parameter's identification state.
#[derive(Clone, Debug, Default)]
struct Param {
    changed_at: f64,
    outside: Outside,
}

/// The metrics of a run as its rows arrive (a [`RowSink`]); [`MetricsAccumulator::finish`]
/// gives the [`Summary`], the same as [`super::metrics::summarize`] of the whole tape.
pub struct MetricsAccumulator {
    cfg: MetricsConfig,
    period: f64,
    layout: Option<Layout>,
    rows: usize,
    /// Events handled so far (an index into the recorded events).
    seen: usize,
    tip_max: f64,
    tip_sq: f64,
    e_max: Vec<f64>,
    e_sq: Vec<f64>,
    tau_max: Vec<f64>,
    tau_sq: Vec<f64>,
    pd_rows: usize,
    params: Vec<Param>,
    truth_max: Vec<f64>,
    last_t: f64,
    last_hat: Vec<f64>,
    last_truth: Vec<f64>,
    scale: Vec<f64>,
    event: Option<OpenEvent>,
    events: Vec<EventMetrics>,
    faults: FaultWindows,
    /// Recent rows, `width` values each: `t`, the tip error, `e_1..e_n`, `d_1..d_p`.
    recent: VecDeque<f64>,
    width: usize,
}

impl MetricsAccumulator {
    pub fn new(cfg: MetricsConfig, period: f64) -> Self {
        let faults = FaultWindows::new(cfg.fault_window, period);
        Self {
            cfg,
            period,
            layout: None,
            rows: 0,
            seen: 0,
            tip_max: 0.0,
            tip_sq: 0.0,
            e_max: vec![],
            e_sq: vec![],
            tau_max: vec![],
            tau_sq: vec![],
            pd_rows: 0,
            params: vec![],
            truth_max: vec![],
            last_t: 0.0,
            last_hat: vec![],
            last_truth: vec![],
            scale: vec![],
            event: None,
            events: vec![],
            faults,
            recent: VecDeque::new(),
            width: 0,
        }
    }

    fn init(&mut self, tape: &Tape) {
        let l = Layout::of(tape);
        let (n, p) = (l.n, l.params.len());
        self.e_max = vec![0.0; n];
        self.e_sq = vec![0.0; n];
        self.tau_max = vec![0.0; n];
        self.tau_sq = vec![0.0; n];
        self.params = vec![Param::default(); p];
        self.truth_max = vec![0.0; p];
        self.last_hat = vec![0.0; p];
        self.last_truth = vec![0.0; p];
        self.scale = vec![0.0; l.groups.len()];
        self.width = 2 + n + p;
        self.layout = Some(l);
    }

    /// The recent rows with `t` in `[a, b)`, as `(t, tip, e, d)` slices.
    fn recent_in(&self, a: f64, b: f64) -> impl Iterator<Item = Vec<f64>> + '_ {
        let w = self.width.max(1);
        let rows = self.recent.len() / w;
        (0..rows)
            .map(move |r| {
                self.recent
                    .range(r * w..(r + 1) * w)
                    .copied()
                    .collect::<Vec<f64>>()
            })
            .filter(move |row| row[0] >= a && row[0] < b)
    }

    /// Handles the recorded events up to time `t` (all with `t = inf`).
    fn events_until(&mut self, t: f64, events: &[EventRecord]) {
        while self.seen < events.len() && events[self.seen].t <= t {
            let e = &events[self.seen];
            self.seen += 1;
            self.faults.event(e);
            if matches!(e.data, EventData::Plant(_)) {
                self.close_event();
                self.open_event(e);
            }
        }
    }

    fn open_event(&mut self, e: &EventRecord) {
        let n = self.layout.as_ref().map_or(0, |l| l.n);
        let pre: Vec<Vec<f64>> = self.recent_in(e.t - self.cfg.pre_window, e.t).collect();
        let tip: Vec<f64> = pre.iter().map(|r| r[1]).collect();
        let pre_max = tip.iter().fold(0.0f64, |a, &v| a.max(v));
        let m0 = (0..n)
            .map(|i| mean(&pre.iter().map(|r| r[2 + i]).collect::<Vec<_>>()))
            .collect();
        self.event = Some(OpenEvent {
            t: e.t,
            kind: e.kind.clone(),
            baseline: mean(&tip),
            band: self.cfg.band_floor_mm.max(self.cfg.band_factor * pre_max),
            max_dev: f64::NEG_INFINITY,
            m0,
            joint_dev: vec![0.0; n],
            outside: Outside::default(),
        });
    }

    fn close_event(&mut self) {
        if let Some(ev) = self.event.take() {
            self.events.push(EventMetrics {
                t: ev.t,
                kind: ev.kind,
                baseline_mm: ev.baseline,
                max_deviation_mm: if ev.max_dev.is_finite() {
                    ev.max_dev
                } else {
                    0.0
                },
                band_mm: ev.band,
                reconverge_time: ev.outside.time(ev.t),
                joint_max_deviation: ev.joint_dev,
            });
        }
    }

    fn row(&mut self, tape: &Tape, r: usize, events: &[EventRecord]) {
        let it = self.layout.as_ref().map_or(usize::MAX, |l| l.t);
        let t = tape.columns.get(it).map_or(f64::NAN, |c| c.values[r]);
        self.events_until(t, events);
        let l = self
            .layout
            .take()
            .expect("initialised before the first row");
        let v = |k: usize| tape.columns[k].values[r];
        let tip = l.tip.map(v);
        if let Some(x) = tip {
            self.tip_max = self.tip_max.max(x.abs());
            self.tip_sq += x * x;
        }
        for i in 0..l.n {
            if let Some(x) = l.e[i].map(v) {
                self.e_max[i] = self.e_max[i].max(x.abs());
                self.e_sq[i] += x * x;
            }
            if let Some(x) = l.tau[i].map(v) {
                self.tau_max[i] = self.tau_max[i].max(x.abs());
                self.tau_sq[i] += x * x;
            }
        }
        if l.mode.map(v) == Some(0.0) {
            self.pd_rows += 1;
        }
        if let Some(ev) = &mut self.event {
            if let Some(x) = tip {
                ev.max_dev = ev.max_dev.max(x - ev.baseline);
                ev.outside.row(t, x > ev.band);
            }
            for i in 0..l.n {
                if let Some(x) = l.e[i].map(v) {
                    ev.joint_dev[i] = ev.joint_dev[i].max((x - ev.m0[i]).abs());
                }
            }
        }
        // Identification: each parameter against the band of the truths in force.
        for (g, members) in l.groups.iter().enumerate() {
            self.scale[g] = members
                .iter()
                .fold(0.0f64, |a, &i| a.max(v(l.truth[i]).abs()));
        }
        for (i, p) in self.params.iter_mut().enumerate() {
            let (hat, truth) = (v(l.hat[i]), v(l.truth[i]));
            if self.rows > 0 && truth != self.last_truth[i] {
                *p = Param {
                    changed_at: t,
                    outside: Outside::default(),
                };
            } else if self.rows == 0 {
                p.changed_at = t;
            }
            let band = (self.cfg.identification_band * truth.abs())
                .max(self.cfg.identification_floor * self.scale[l.group[i]]);
            p.outside.row(t, (hat - truth).abs() > band || hat.is_nan());
            self.truth_max[i] = self.truth_max[i].max(truth.abs());
            self.last_hat[i] = hat;
            self.last_truth[i] = truth;
        }
        let safe = l.safe.map(v).is_some_and(|s| s != 0.0);
        self.faults.row(
            t,
            tip.unwrap_or(0.0),
            safe,
            &self.last_hat,
            &self.last_truth,
        );
        // The recent rows (the windows read at an event and at the end).
        self.recent.push_back(t);
        self.recent.push_back(tip.unwrap_or(0.0));
        for i in 0..l.n {
            self.recent.push_back(l.e[i].map_or(0.0, v));
        }
        for i in 0..l.params.len() {
            self.recent.push_back(self.last_hat[i] - self.last_truth[i]);
        }
        let keep = self.cfg.steady_window.max(self.cfg.pre_window) + self.period;
        while self.recent.front().is_some_and(|&t0| t0 < t - keep) {
            self.recent.drain(..self.width);
        }
        self.last_t = t;
        self.rows += 1;
        self.layout = Some(l);
    }

    /// The summary of every row received, with `events` every recorded event and
    /// `saturated_steps` the actuators' saturated periods per joint.
    pub fn finish(mut self, events: &[EventRecord], saturated_steps: &[u64]) -> Summary {
        // Plant events after the last row (a run that stopped at them) and the last window.
        let plant_after = |e: &&EventRecord| matches!(e.data, EventData::Plant(_));
        let rest: Vec<EventRecord> = events[self.seen.min(events.len())..]
            .iter()
            .filter(plant_after)
            .cloned()
            .collect();
        for e in &rest {
            self.close_event();
            self.open_event(e);
        }
        self.close_event();
        let l = self
            .layout
            .take()
            .unwrap_or_else(|| Layout::of(&Tape::default()));
        let (n, period, cfg) = (l.n, self.period, &self.cfg);
        let end = if self.rows > 0 { self.last_t } else { 0.0 };
        let rows = self.rows.max(1) as f64;
        let rms = |sq: f64| {
            if self.rows == 0 {
                0.0
            } else {
                (sq / rows).sqrt()
            }
        };
        let steady: Vec<Vec<f64>> = self
            .recent_in(end - cfg.steady_window + 0.5 * period, end + period)
            .collect();
        let col = |k: usize| steady.iter().map(|r| r[k]).collect::<Vec<f64>>();
        let tip = col(1);
        let identification = if self.rows == 0 {
            Vec::new()
        } else {
            (0..l.params.len())
                .map(|i| {
                    let truth = self.last_truth[i];
                    let scale = l.groups[l.group[i]]
                        .iter()
                        .fold(0.0f64, |a, &j| a.max(self.last_truth[j].abs()));
                    let band = (cfg.identification_band * truth.abs())
                        .max(cfg.identification_floor * scale);
                    let d = col(2 + n + i);
                    let m = mean(&d);
                    let spread = if d.is_empty() {
                        0.0
                    } else {
                        (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / d.len() as f64).sqrt()
                    };
                    let p = &self.params[i];
                    IdentificationMetrics {
                        param: l.params[i].clone(),
                        unit: l.units[i].clone(),
                        truth,
                        estimate: self.last_hat[i],
                        band,
                        truth_changed_at: p.changed_at,
                        time: p.outside.time(p.changed_at),
                        steady_error_mean: m,
                        steady_error_spread: spread,
                    }
                })
                .collect()
        };
        let last =
            (self.rows > 0).then_some((self.last_t, &self.last_hat[..], &self.last_truth[..]));
        let windows = std::mem::replace(&mut self.faults, FaultWindows::new(0.0, period));
        let faults = windows.finish(last, &l.params, &self.truth_max, events);
        Summary {
            simulated_time: end,
            rows: self.rows,
            tip_error_max_mm: self.tip_max,
            tip_error_rms_mm: rms(self.tip_sq),
            joint_error_max: self.e_max.clone(),
            joint_error_rms: self.e_sq.iter().map(|&s| rms(s)).collect(),
            steady_window: cfg.steady_window,
            steady_tip_error_mean_mm: mean(&tip),
            steady_tip_error_max_mm: max_abs(&tip),
            steady_joint_error_mean_abs: (0..n)
                .map(|i| mean(&col(2 + i).iter().map(|v| v.abs()).collect::<Vec<_>>()))
                .collect(),
            steady_joint_error_max_abs: (0..n).map(|i| max_abs(&col(2 + i))).collect(),
            torque_peak: self.tau_max.clone(),
            torque_rms: self.tau_sq.iter().map(|&s| rms(s)).collect(),
            saturation_time: saturated_steps.iter().map(|&s| s as f64 * period).collect(),
            events: std::mem::take(&mut self.events),
            identification,
            switching: switching(events, l.mode.map(|_| self.pd_rows), period),
            faults,
        }
    }
}

impl RowSink for MetricsAccumulator {
    fn rows(&mut self, tape: &Tape, rows: Range<usize>, events: &[EventRecord]) {
        if self.layout.is_none() {
            self.init(tape);
        }
        for r in rows {
            self.row(tape, r, events);
        }
    }
}

pub(super) fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

pub(super) fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

#[cfg(test)]
#[path = "metrics_acc_tests.rs"]
mod tests;
