//! What each injected fault did (docs/FAULTS.md's outcome table): the measurement guard's
//! refusals and safe mode, the tip error, and every estimate's error once the run has had
//! `window` seconds after the fault to recover. Computed as the rows arrive
//! ([`FaultWindows`], fed by [`super::metrics::MetricsAccumulator`]): each fault keeps a
//! few numbers, not its rows.

use super::tape::EventRecord;
use crate::control::EventData;

/// One estimated parameter's error after a fault.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateError {
    /// The parameter's name (the time series' `hat_NAME`).
    pub param: String,
    /// `(estimate - truth) / scale`, in percent, with `scale` the truth's magnitude, or where
    /// the truth is zero at that instant its largest magnitude over the run (a payload's mass
    /// before the grasp is judged against the mass grasped); `None` when the truth is zero
    /// throughout.
    pub percent: Option<f64>,
}

/// One injected fault's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultMetrics {
    pub kind: String,
    /// 0-based (`None`: every joint).
    pub joint: Option<usize>,
    /// Start and end, s (the end: the run's when the fault outlasts it).
    pub t: f64,
    pub end: f64,
    /// From the start to `window` after the end: runs of refused samples (`sensor-invalid`
    /// events), the time in the guard's safe mode, s, the largest tip error, mm.
    pub refused_stretches: usize,
    pub safe_mode_s: f64,
    pub tip_error_max_mm: f64,
    /// At `window` after the end (the run's last instant if it ends earlier).
    pub estimates: Vec<EstimateError>,
}

/// One fault being watched: from its start to `window` after its end.
#[derive(Clone, Debug)]
struct Open {
    kind: &'static str,
    joint: Option<usize>,
    t: f64,
    end: Option<f64>,
    safe_rows: usize,
    tip_max: f64,
    /// The estimates and truths at `window` after the end, once reached.
    at: Option<(Vec<f64>, Vec<f64>)>,
}

/// The faults' windows as the rows arrive (one row: its time, tip error, safe-mode flag and
/// the estimated parameters' estimates and truths).
#[derive(Clone, Debug)]
pub struct FaultWindows {
    window: f64,
    period: f64,
    open: Vec<Open>,
}

impl FaultWindows {
    pub fn new(window: f64, period: f64) -> Self {
        Self {
            window,
            period,
            open: Vec::new(),
        }
    }

    /// A recorded event (in the order recorded, before the row at its time).
    pub fn event(&mut self, e: &EventRecord) {
        if let EventData::Fault { kind, joint, start } = e.data {
            if start {
                self.open.push(Open {
                    kind,
                    joint,
                    t: e.t,
                    end: None,
                    safe_rows: 0,
                    tip_max: 0.0,
                    at: None,
                });
            } else {
                // Every earlier start of the same fault that has no end yet ends here.
                for o in self
                    .open
                    .iter_mut()
                    .filter(|o| o.end.is_none() && o.kind == kind && o.joint == joint)
                {
                    o.end = Some(e.t);
                }
            }
        }
    }

    /// One row: time, tip error, whether the guard's safe mode is on, and the estimates and
    /// truths of the estimated parameters.
    pub fn row(&mut self, t: f64, tip: f64, safe: bool, hat: &[f64], truth: &[f64]) {
        let half = 0.5 * self.period;
        for o in &mut self.open {
            if t < o.t {
                continue;
            }
            if let Some(end) = o.end {
                let until = end + self.window;
                if t >= until + half {
                    continue;
                }
                if o.at.is_none() && t >= until - half {
                    o.at = Some((hat.to_vec(), truth.to_vec()));
                }
            }
            o.safe_rows += safe as usize;
            o.tip_max = o.tip_max.max(tip.abs());
        }
    }

    /// The outcome of every fault that began by the last row (`last`: its time, estimates and
    /// truths; `None`: no row), with `params` the estimated parameters' names and `truth_max`
    /// their truths' largest magnitudes over the run; `events` every recorded event (for the
    /// refused stretches).
    pub fn finish(
        self,
        last: Option<(f64, &[f64], &[f64])>,
        params: &[String],
        truth_max: &[f64],
        events: &[EventRecord],
    ) -> Vec<FaultMetrics> {
        let Some((last_t, last_hat, last_truth)) = last else {
            return Vec::new();
        };
        let half = 0.5 * self.period;
        self.open
            .into_iter()
            // A fault that began after the last recorded instant (a run stopped meanwhile)
            // has no outcome to read.
            .filter(|o| o.t <= last_t)
            .map(|o| {
                let end = o.end.unwrap_or(last_t);
                let until = end + self.window;
                let refused_stretches = events
                    .iter()
                    .filter(|r| {
                        matches!(r.data, EventData::SensorInvalid { .. })
                            && r.t >= o.t - half
                            && r.t <= until + half
                    })
                    .count();
                let (hat, truth) = match &o.at {
                    Some((h, tr)) => (&h[..], &tr[..]),
                    None => (last_hat, last_truth),
                };
                let estimates = params
                    .iter()
                    .enumerate()
                    .map(|(i, name)| {
                        let scale = if truth[i] != 0.0 {
                            truth[i].abs()
                        } else {
                            truth_max[i]
                        };
                        EstimateError {
                            param: name.clone(),
                            percent: (scale > 0.0).then(|| 100.0 * (hat[i] - truth[i]) / scale),
                        }
                    })
                    .collect();
                FaultMetrics {
                    kind: o.kind.to_string(),
                    joint: o.joint,
                    t: o.t,
                    end,
                    refused_stretches,
                    safe_mode_s: o.safe_rows as f64 * self.period,
                    tip_error_max_mm: o.tip_max,
                    estimates,
                }
            })
            .collect()
    }
}
