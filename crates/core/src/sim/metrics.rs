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
//!   error `d = hat_x - true_x`; at each instant the band `b(t) = max(identification_band
//!   |true_x(t)|, identification_floor max_y |true_y(t)|)` over the parameters `y` of the same
//!   unit (the truths in force then; the reported `band` is the last instant's);
//!   identification time `t_i - t_c`, with `t_c` the last instant the truth changed (an event;
//!   `0` if never) and `t_i` the first instant after which `|d| <= b` until the end (`0` if it
//!   never leaves, `None` if outside at the end); steady-state error mean and spread
//!   (standard deviation) of `d` over the last `steady_window` s.
//! - per injected fault: [`super::fault_metrics`].
//!
//! Every figure is computed as the rows arrive ([`MetricsAccumulator`], a [`RowSink`]): a run
//! that streams its rows to disk keeps the last `max(steady_window, pre_window)` seconds of a
//! few columns, not the run. (Until issue 17 the band was the truths' at the end for every
//! instant; that needs the whole run kept. The two differ only where another parameter of
//! the same unit changed its truth after `x` last changed its own.)

pub use super::metrics_acc::MetricsAccumulator;
use super::tape::{EventRecord, RowSink, Tape};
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

/// The switching metrics from the events, with `pd_rows` the rows in PD mode (`None`: the
/// tape has no `mode` column).
pub(super) fn switching(
    events: &[EventRecord],
    pd_rows: Option<usize>,
    period: f64,
) -> Option<SwitchingMetrics> {
    let time_in_pd = pd_rows? as f64 * period;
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

/// Computes the metrics of a whole tape. `events` are the applied events (kinds `stop` and
/// `controller:*` are ignored). The same as feeding the tape's rows to a
/// [`MetricsAccumulator`] as a run records them.
pub fn summarize(
    tape: &Tape,
    events: &[EventRecord],
    saturated_steps: &[u64],
    period: f64,
    cfg: &MetricsConfig,
) -> Summary {
    let mut acc = MetricsAccumulator::new(cfg.clone(), period);
    acc.rows(tape, 0..tape.len(), events);
    acc.finish(events, saturated_steps)
}
