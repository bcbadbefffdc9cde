//! Metrics of a recorded run. Definitions (times are control instants, `T` the period):
//!
//! - tip error `E(t) = |p(q(t)) - p(q_d(t))|` in mm (forward kinematics of the tip frame;
//!   the thesis's "tip path error"); servo errors `e_i = q_d,i - q_i`.
//! - maxima and RMS over the whole run.
//! - steady state: mean and maximum of `E` and of `|e_i|` over the last `steady_window` s.
//! - per event at `t_e`, with the event window `[t_e, t_next)` (`t_next` the next event or the
//!   end) and the pre-event window `[t_e - pre_window, t_e)`:
//!   baseline `E_0` = mean of `E` before; maximum deviation `max (E - E_0)` after (the
//!   thesis's "maximum deviation from the steady state condition"); per joint
//!   `max |e_i - mean_before(e_i)|`; band `B = max(band_floor_mm, band_factor max_before E)`;
//!   re-convergence time `t_r - t_e` with `t_r` the first instant after which `E <= B` until
//!   the end of the event window (`0` if `E` never leaves the band, `None` if it is outside
//!   at the window's end).
//! - peak and RMS applied torque, and saturation time (`T` times the saturated periods).
//! - identification, for every estimated parameter `x` (tape columns `hat_x`, `true_x`): the
//!   error `d = hat_x - true_x`; band `b = max(identification_band |true_x(end)|,
//!   identification_floor max_y |true_y(end)|)` over the parameters `y` of the same unit;
//!   identification time `t_i - t_c`, with `t_c` the last instant the truth changed (an event;
//!   `0` if never) and `t_i` the first instant after which `|d| <= b` until the end (`0` if it
//!   never leaves, `None` if outside at the end); steady-state error mean and spread
//!   (standard deviation) of `d` over the last `steady_window` s.
//! - per injected fault: [`super::fault_metrics`].

use super::tape::{EventRecord, Tape};
use crate::control::{EventData, Mode, SwitchReason};

/// Windows and bands of the metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsConfig {
    pub pre_window: f64,
    pub band_factor: f64,
    pub band_floor_mm: f64,
    pub steady_window: f64,
    /// Relative identification band.
    pub identification_band: f64,
    /// Floor of the band, as a fraction of the largest true value of the same unit.
    pub identification_floor: f64,
    /// How long after an injected fault ends its outcome is read, s (default 2: the time
    /// docs/FAULTS.md asks the estimate to be back within 5 % by).
    pub fault_window: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            pre_window: 0.5,
            band_factor: 1.5,
            band_floor_mm: 0.05,
            steady_window: 1.0,
            identification_band: 0.05,
            identification_floor: 0.01,
            fault_window: 2.0,
        }
    }
}

/// Metrics of one event.
#[derive(Clone, Debug, PartialEq)]
pub struct EventMetrics {
    pub t: f64,
    pub kind: String,
    pub baseline_mm: f64,
    pub max_deviation_mm: f64,
    pub band_mm: f64,
    pub reconverge_time: Option<f64>,
    pub joint_max_deviation: Vec<f64>,
}

/// Identification of one estimated parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentificationMetrics {
    pub param: String,
    pub unit: String,
    pub truth: f64,
    pub estimate: f64,
    pub band: f64,
    /// Since the last change of the truth (see the module doc).
    pub truth_changed_at: f64,
    pub time: Option<f64>,
    pub steady_error_mean: f64,
    pub steady_error_spread: f64,
}

/// Metrics of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub simulated_time: f64,
    pub rows: usize,
    pub tip_error_max_mm: f64,
    pub tip_error_rms_mm: f64,
    pub joint_error_max: Vec<f64>,
    pub joint_error_rms: Vec<f64>,
    pub steady_window: f64,
    pub steady_tip_error_mean_mm: f64,
    pub steady_tip_error_max_mm: f64,
    pub steady_joint_error_mean_abs: Vec<f64>,
    pub steady_joint_error_max_abs: Vec<f64>,
    pub torque_peak: Vec<f64>,
    pub torque_rms: Vec<f64>,
    pub saturation_time: Vec<f64>,
    pub events: Vec<EventMetrics>,
    pub identification: Vec<IdentificationMetrics>,
    /// Mode switches of a supervisor (`None` for other controllers).
    pub switching: Option<SwitchingMetrics>,
    /// Each injected fault's outcome, `fault_window` after it ends.
    pub faults: Vec<super::fault_metrics::FaultMetrics>,
}

/// A plant change and what the supervisor did about it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChangeResponse {
    pub t: f64,
    pub kind: String,
    /// From the change to the switch to PD (`None`: not detected before the next change).
    pub detection_delay: Option<f64>,
    /// From the change to the return to adaptive mode (`None`: not back before the next
    /// change or the end).
    pub back_to_adaptive_after: Option<f64>,
}

/// Supervisor switches. A switch to PD *detects* the latest plant change before it if no
/// switch to adaptive happened between the two (the first such switch per change); every
/// other switch to PD is a false alarm.
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchingMetrics {
    pub to_pd: usize,
    pub to_adaptive: usize,
    pub false_alarms: usize,
    /// Time of the first switch to adaptive (the end of the initial PD phase).
    pub first_adaptive_at: Option<f64>,
    pub time_in_pd: f64,
    pub changes: Vec<ChangeResponse>,
}

fn switching(tape: &Tape, events: &[EventRecord], period: f64) -> Option<SwitchingMetrics> {
    let mode = tape.column("mode")?;
    let time_in_pd = mode.iter().filter(|m| **m == 0.0).count() as f64 * period;
    let sw: Vec<(f64, bool)> = events
        .iter()
        .filter_map(|e| match e.data {
            // A switch to PD after the guard's safe mode is neither a detection nor a false
            // alarm.
            EventData::Switch {
                reason: SwitchReason::SafeMode,
                ..
            } => None,
            EventData::Switch { to, .. } => Some((e.t, to == Mode::Pd)),
            _ => None,
        })
        .collect();
    let changes: Vec<&EventRecord> = events
        .iter()
        .filter(|e| matches!(e.data, EventData::Plant(_)))
        .collect();
    let mut responses: Vec<ChangeResponse> = changes
        .iter()
        .map(|c| ChangeResponse {
            t: c.t,
            kind: c.kind.clone(),
            detection_delay: None,
            back_to_adaptive_after: None,
        })
        .collect();
    let mut false_alarms = 0;
    for &(ts, _) in sw.iter().filter(|s| s.1) {
        // The latest change at or before the switch, with no return to adaptive in between.
        let k = changes.iter().rposition(|c| c.t <= ts);
        let detected = k.filter(|&k| {
            !sw.iter()
                .any(|&(ta, pd)| !pd && ta > changes[k].t && ta < ts)
                && responses[k].detection_delay.is_none()
        });
        match detected {
            Some(k) => responses[k].detection_delay = Some(ts - changes[k].t),
            None => false_alarms += 1,
        }
    }
    for (k, r) in responses.iter_mut().enumerate() {
        if let Some(d) = r.detection_delay {
            let t_next = changes.get(k + 1).map_or(f64::INFINITY, |c| c.t);
            r.back_to_adaptive_after = sw
                .iter()
                .find(|&&(ta, pd)| !pd && ta > r.t + d && ta < t_next)
                .map(|&(ta, _)| ta - r.t);
        }
    }
    Some(SwitchingMetrics {
        to_pd: sw.iter().filter(|s| s.1).count(),
        to_adaptive: sw.iter().filter(|s| !s.1).count(),
        false_alarms,
        first_adaptive_at: sw.iter().find(|s| !s.1).map(|s| s.0),
        time_in_pd,
        changes: responses,
    })
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Computes the metrics of a tape. `events` are the applied events (kinds `stop` and
/// `controller:*` are ignored).
pub fn summarize(
    tape: &Tape,
    events: &[EventRecord],
    saturated_steps: &[u64],
    period: f64,
    cfg: &MetricsConfig,
) -> Summary {
    let n = tape.joints.len();
    let t = tape.column("t").unwrap_or(&[]);
    let tip = tape.column("tip_error").unwrap_or(&[]);
    let col = |p: &str, i: usize| tape.column(&format!("{p}{}", i + 1)).unwrap_or(&[]);
    let end = t.last().copied().unwrap_or(0.0);
    let range = |a: f64, b: f64| {
        let lo = t.partition_point(|&x| x < a);
        let hi = t.partition_point(|&x| x < b);
        lo..hi
    };
    let steady = range(end - cfg.steady_window + 0.5 * period, end + period);
    // Plant events only (not the stop, not what controllers report).
    let evs: Vec<&EventRecord> = events
        .iter()
        .filter(|e| matches!(e.data, EventData::Plant(_)))
        .collect();
    let mut ems = Vec::new();
    for (k, ev) in evs.iter().enumerate() {
        let t_next = evs.get(k + 1).map_or(end + period, |e| e.t);
        let pre = range(ev.t - cfg.pre_window, ev.t);
        let post = range(ev.t, t_next);
        let baseline = mean(&tip[pre.clone()]);
        let pre_max = tip[pre.clone()].iter().fold(0.0f64, |a, &v| a.max(v));
        let band = cfg.band_floor_mm.max(cfg.band_factor * pre_max);
        let max_dev = tip[post.clone()]
            .iter()
            .fold(f64::NEG_INFINITY, |a, &v| a.max(v - baseline));
        let outside: Vec<usize> = post.clone().filter(|&r| tip[r] > band).collect();
        let reconverge = match outside.last() {
            None => Some(0.0),
            Some(&r) if r + 1 >= post.end => None,
            Some(&r) => Some(t[r + 1] - ev.t),
        };
        let joint_dev = (0..n)
            .map(|i| {
                let e = col("e", i);
                let m0 = mean(&e[pre.clone()]);
                e[post.clone()]
                    .iter()
                    .fold(0.0f64, |a, &v| a.max((v - m0).abs()))
            })
            .collect();
        ems.push(EventMetrics {
            t: ev.t,
            kind: ev.kind.clone(),
            baseline_mm: baseline,
            max_deviation_mm: if max_dev.is_finite() { max_dev } else { 0.0 },
            band_mm: band,
            reconverge_time: reconverge,
            joint_max_deviation: joint_dev,
        });
    }
    Summary {
        simulated_time: end,
        rows: t.len(),
        tip_error_max_mm: max_abs(tip),
        tip_error_rms_mm: rms(tip),
        joint_error_max: (0..n).map(|i| max_abs(col("e", i))).collect(),
        joint_error_rms: (0..n).map(|i| rms(col("e", i))).collect(),
        steady_window: cfg.steady_window,
        steady_tip_error_mean_mm: mean(&tip[steady.clone()]),
        steady_tip_error_max_mm: max_abs(&tip[steady.clone()]),
        steady_joint_error_mean_abs: (0..n)
            .map(|i| {
                mean(
                    &col("e", i)[steady.clone()]
                        .iter()
                        .map(|v| v.abs())
                        .collect::<Vec<_>>(),
                )
            })
            .collect(),
        steady_joint_error_max_abs: (0..n)
            .map(|i| max_abs(&col("e", i)[steady.clone()]))
            .collect(),
        torque_peak: (0..n).map(|i| max_abs(col("tau", i))).collect(),
        torque_rms: (0..n).map(|i| rms(col("tau", i))).collect(),
        saturation_time: saturated_steps.iter().map(|&s| s as f64 * period).collect(),
        events: ems,
        identification: identification(tape, t, steady, cfg),
        switching: switching(tape, events, period),
        faults: super::fault_metrics::fault_metrics(tape, events, period, cfg.fault_window),
    }
}

fn identification(
    tape: &Tape,
    t: &[f64],
    steady: std::ops::Range<usize>,
    cfg: &MetricsConfig,
) -> Vec<IdentificationMetrics> {
    let pairs: Vec<(&str, &[f64], &[f64], &str)> = tape
        .columns
        .iter()
        .filter_map(|c| {
            let name = c.name.strip_prefix("hat_")?;
            let truth = tape.column(&format!("true_{name}"))?;
            Some((name, c.values.as_slice(), truth, c.unit.as_str()))
        })
        .collect();
    let last = t.len().saturating_sub(1);
    if t.is_empty() {
        return Vec::new();
    }
    pairs
        .iter()
        .map(|&(name, hat, truth, unit)| {
            let scale = pairs
                .iter()
                .filter(|p| p.3 == unit)
                .fold(0.0f64, |a, p| a.max(p.2[last].abs()));
            let band =
                (cfg.identification_band * truth[last].abs()).max(cfg.identification_floor * scale);
            let changed = (1..t.len())
                .rev()
                .find(|&k| truth[k] != truth[k - 1])
                .unwrap_or(0);
            let outside = (changed..t.len())
                .rev()
                .find(|&k| (hat[k] - truth[k]).abs() > band || hat[k].is_nan());
            let time = match outside {
                None => Some(0.0),
                Some(k) if k == last => None,
                Some(k) => Some(t[k + 1] - t[changed]),
            };
            let d: Vec<f64> = steady.clone().map(|k| hat[k] - truth[k]).collect();
            let m = mean(&d);
            let spread = if d.is_empty() {
                0.0
            } else {
                (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / d.len() as f64).sqrt()
            };
            IdentificationMetrics {
                param: name.to_string(),
                unit: unit.to_string(),
                truth: truth[last],
                estimate: hat[last],
                band,
                truth_changed_at: t[changed],
                time,
                steady_error_mean: m,
                steady_error_spread: spread,
            }
        })
        .collect()
}
