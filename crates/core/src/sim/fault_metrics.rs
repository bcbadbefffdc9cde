//! What each injected fault did (docs/FAULTS.md's outcome table): the measurement guard's
//! refusals and safe mode, the tip error, and every estimate's error once the run has had
//! `window` seconds after the fault to recover.

use super::tape::{EventRecord, Tape};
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

/// The outcome of every fault in `events` (their start and end events), `window` s after
/// each ends.
pub fn fault_metrics(
    tape: &Tape,
    events: &[EventRecord],
    period: f64,
    window: f64,
) -> Vec<FaultMetrics> {
    let t = tape.column("t").unwrap_or(&[]);
    let Some(&last) = t.last() else {
        return Vec::new();
    };
    let tip = tape.column("tip_error").unwrap_or(&[]);
    let safe = tape.column("safe_mode");
    let range = |a: f64, b: f64| t.partition_point(|&x| x < a)..t.partition_point(|&x| x < b);
    let estimated: Vec<(&str, &[f64], &[f64])> = tape
        .columns
        .iter()
        .filter_map(|c| {
            let name = c.name.strip_prefix("hat_")?;
            let truth = tape.column(&format!("true_{name}"))?;
            Some((name, &c.values[..], truth))
        })
        .collect();
    let mut out = Vec::new();
    for (k, e) in events.iter().enumerate() {
        let EventData::Fault {
            kind,
            joint,
            start: true,
        } = e.data
        else {
            continue;
        };
        // A fault that began after the last recorded instant (a run stopped meanwhile) has
        // no outcome to read.
        if e.t > last {
            continue;
        }
        let end = events[k + 1..]
            .iter()
            .find(|f| {
                matches!(f.data, EventData::Fault { kind: k2, joint: j2, start: false }
                    if k2 == kind && j2 == joint)
            })
            .map_or(last, |f| f.t);
        let until = end + window;
        let span = range(e.t, until + 0.5 * period);
        let refused_stretches = events
            .iter()
            .filter(|r| {
                matches!(r.data, EventData::SensorInvalid { .. })
                    && r.t >= e.t - 0.5 * period
                    && r.t <= until + 0.5 * period
            })
            .count();
        let safe_mode_s = safe.and_then(|s| s.get(span.clone())).map_or(0.0, |s| {
            s.iter().filter(|v| **v != 0.0).count() as f64 * period
        });
        let tip_error_max_mm = tip
            .get(span.clone())
            .map_or(0.0, |v| v.iter().fold(0.0f64, |a, &x| a.max(x.abs())));
        let at = t
            .partition_point(|&x| x < until - 0.5 * period)
            .min(t.len() - 1);
        let estimates = estimated
            .iter()
            .map(|(name, hat, truth)| {
                let scale = if truth[at] != 0.0 {
                    truth[at].abs()
                } else {
                    truth.iter().fold(0.0f64, |a, &x| a.max(x.abs()))
                };
                EstimateError {
                    param: name.to_string(),
                    percent: (scale > 0.0).then(|| 100.0 * (hat[at] - truth[at]) / scale),
                }
            })
            .collect();
        out.push(FaultMetrics {
            kind: kind.to_string(),
            joint,
            t: e.t,
            end,
            refused_stretches,
            safe_mode_s,
            tip_error_max_mm,
            estimates,
        });
    }
    out
}
