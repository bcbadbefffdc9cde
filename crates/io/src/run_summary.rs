//! A run's `summary.json`: the stop reason, every metric and, when the controller's
//! estimate is a payload (`estimate = "payload"` or `"payload-point-mass"`), the `payload`
//! key. Shared by `sacm run`, `sacm reproduce` and `sacm sweep` (and any host running a
//! scenario).
//!
//! The payload: with a supervisor that returned to adaptive mode, the estimator's estimate it
//! handed to the adaptive law at the last return (the tape's `hat_*` row before that switch:
//! the identification the PD mode ended with; afterwards the adaptive law keeps moving its
//! own copy to track, not to identify); otherwise the final estimate (the last row). Reported
//! in the model's tip frame and exported in each consumer's frame
//! (sacm_core::model::payload_export).

use sacm_core::estimation::{payload_report, PayloadReport};
use sacm_core::sim::metrics::{MetricsAccumulator, Summary};
use sacm_core::sim::tape::{EventRecord, RowSink, Tape, Tee};
use sacm_core::sim::{RunOutput, Simulation};
use serde_json::{json, Value};

use crate::scenario::Scenario;
use crate::LoadError;

/// The run's payload estimate: its report, the row's time and what it is; `None` when the
/// controller estimates no payload.
pub struct RunPayload {
    pub report: PayloadReport,
    pub t: f64,
    pub value: &'static str,
}

/// The columns of `t`, `mode` (if any) and each `hat_*`.
type EstimateColumns = (usize, Option<usize>, Vec<usize>);

/// The estimate a payload report reads (module doc), captured as the rows arrive: the
/// `hat_*` values of the row before the latest switch from PD (`mode` 0) to adaptive (1), and
/// of the last row.
pub struct ReportedEstimate {
    names: Vec<String>,
    /// Columns of `t`, `mode` and each `hat_*`, found with the first rows (the inner `None`:
    /// one is missing, nothing to report).
    cols: Option<Option<EstimateColumns>>,
    prev: Option<(f64, f64, Vec<f64>)>,
    returned: Option<(f64, Vec<f64>)>,
}

impl ReportedEstimate {
    /// For the parameters `names` (the columns `hat_NAME`).
    pub fn new(names: Vec<String>) -> Self {
        Self {
            names,
            cols: None,
            prev: None,
            returned: None,
        }
    }

    /// The reported row's time, estimate and what it is.
    pub fn finish(self) -> Option<(f64, Vec<f64>, &'static str)> {
        match (self.returned, self.prev) {
            (Some((t, v)), _) => Some((
                t,
                v,
                "estimate handed to the adaptive law at the last return to adaptive mode",
            )),
            (None, Some((t, _, v))) => Some((t, v, "final estimate")),
            (None, None) => None,
        }
    }
}

impl RowSink for ReportedEstimate {
    fn rows(&mut self, tape: &Tape, rows: std::ops::Range<usize>, _: &[EventRecord]) {
        let cols = self.cols.get_or_insert_with(|| {
            let hat: Option<Vec<usize>> = self
                .names
                .iter()
                .map(|n| tape.index(&format!("hat_{n}")))
                .collect();
            tape.index("t")
                .zip(hat)
                .map(|(t, h)| (t, tape.index("mode"), h))
        });
        let Some((it, mode, hat)) = &*cols else {
            return;
        };
        for r in rows {
            let m = mode.map_or(f64::NAN, |k| tape.columns[k].values[r]);
            let t = tape.columns[*it].values[r];
            let prev = self
                .prev
                .get_or_insert_with(|| (t, f64::NAN, vec![0.0; hat.len()]));
            if prev.1 == 0.0 && m == 1.0 {
                self.returned = Some((prev.0, prev.2.clone()));
            }
            prev.0 = t;
            prev.1 = m;
            for (v, &k) in prev.2.iter_mut().zip(hat) {
                *v = tape.columns[k].values[r];
            }
        }
    }
}

/// The report of the run's payload estimate (`reported`: [`ReportedEstimate::finish`]);
/// `None` when the controller estimates no payload.
pub fn final_payload(
    sim: &Simulation,
    reported: Option<(f64, Vec<f64>, &'static str)>,
) -> Result<Option<RunPayload>, LoadError> {
    let Some(par) = sim.controller.parameterization() else {
        return Ok(None);
    };
    if par.payload().is_none() {
        return Ok(None);
    }
    let Some((t, theta, value)) = reported else {
        return Ok(None);
    };
    if theta.len() != par.names().len() {
        return Ok(None);
    }
    let report =
        payload_report(par, &sim.plant.model, &theta, None).map_err(|e| LoadError::Field {
            field: "payload report".into(),
            value: e.to_string(),
            expected: "a payload estimate on the model's tip body".into(),
        })?;
    Ok(report.map(|report| RunPayload { report, t, value }))
}

fn matrix(m: &nalgebra::Matrix3<f64>) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

/// A payload report as JSON: what it is, the tip body and frame, mass, centre of mass and
/// inertia about it (tip frame), consistency, identifiability and the exports (libfranka,
/// UR, URDF): the `payload` value of `summary.json` without the run's own keys, and what a
/// host reports of a controller's estimate.
pub fn payload_report_json(r: &PayloadReport) -> Value {
    let e = &r.exports;
    let t = &e.tip;
    json!({
        "estimate": r.kind.name(),
        "body": r.body,
        "frame": e.tip_frame,
        "mass": t.mass,
        "com": [t.com.x, t.com.y, t.com.z],
        "inertia": matrix(&t.inertia_com),
        "consistent": r.consistent,
        "projected_for_report": !r.consistent,
        "identifiable": r.identifiable,
        "not_identifiable": r.not_identifiable,
        "franka": {
            "frame": e.franka_frame,
            "mass": e.franka.load_mass,
            "F_x_Cload": e.franka.f_x_cload,
            "load_inertia": e.franka.load_inertia,
        },
        "ur": {
            "frame": e.ur_frame,
            "mass": e.ur.mass,
            "cog": e.ur.cog,
            "inertia": e.ur.inertia,
        },
        "urdf_frame": e.urdf_frame,
        "urdf": e.urdf,
    })
}

/// The `payload` value of `summary.json`: [`payload_report_json`] with the row it reports
/// (`value`, `t`) and the run's consistency projections (`projected`).
pub fn payload_json(p: &RunPayload, out: &RunOutput) -> Value {
    let mut v = payload_report_json(&p.report);
    v["value"] = json!(p.value);
    v["t"] = json!(p.t);
    v["projected"] = json!(out.counters.consistency_projections);
    v
}

/// `summary.json`: the stop reason and every metric (deterministic: no wall-clock figures).
pub fn summary_json(s: &Scenario, out: &RunOutput, m: &Summary) -> Value {
    let (stopped_at, reason) = match &out.stop {
        sacm_core::sim::StopReason::Horizon => (m.simulated_time, "horizon".to_string()),
        sacm_core::sim::StopReason::Diverged { t, .. } => (*t, "diverged".into()),
        sacm_core::sim::StopReason::Failed { t, .. } => (*t, "failed".into()),
        _ => (m.simulated_time, "other".into()),
    };
    json!({
        "scenario": s.name,
        "controller": s.controller.kind(),
        "stop": {"reason": reason, "t": stopped_at, "detail": out.stop.describe()},
        "simulated_time_s": m.simulated_time,
        "rows": m.rows,
        "control_period_s": out.control_period,
        "tip_error_mm": {"max": m.tip_error_max_mm, "rms": m.tip_error_rms_mm},
        "joint_error_rad": {"max": m.joint_error_max, "rms": m.joint_error_rms},
        "steady_state": {
            "window_s": m.steady_window,
            "tip_error_mean_mm": m.steady_tip_error_mean_mm,
            "tip_error_max_mm": m.steady_tip_error_max_mm,
            "joint_error_mean_abs_rad": m.steady_joint_error_mean_abs,
            "joint_error_max_abs_rad": m.steady_joint_error_max_abs,
        },
        "torque_nm": {"peak": m.torque_peak, "rms": m.torque_rms},
        "saturation_time_s": m.saturation_time,
        "events": m.events.iter().map(|e| json!({
            "t": e.t, "kind": e.kind,
            "baseline_tip_error_mm": e.baseline_mm,
            "max_deviation_mm": e.max_deviation_mm,
            "band_mm": e.band_mm,
            "reconverge_time_s": e.reconverge_time,
            "joint_max_deviation_rad": e.joint_max_deviation,
        })).collect::<Vec<_>>(),
        "identification": m.identification.iter().map(|i| json!({
            "param": i.param, "unit": i.unit,
            "truth": i.truth, "estimate": i.estimate, "band": i.band,
            "truth_changed_at_s": i.truth_changed_at,
            "identification_time_s": i.time,
            "steady_error_mean": i.steady_error_mean,
            "steady_error_spread": i.steady_error_spread,
        })).collect::<Vec<_>>(),
        "switching": m.switching.as_ref().map(|s| json!({
            "to_pd": s.to_pd, "to_adaptive": s.to_adaptive,
            "false_alarms": s.false_alarms,
            "first_adaptive_at_s": s.first_adaptive_at,
            "time_in_pd_s": s.time_in_pd,
            "changes": s.changes.iter().map(|c| json!({
                "t": c.t, "kind": c.kind,
                "detection_delay_s": c.detection_delay,
                "back_to_adaptive_after_s": c.back_to_adaptive_after,
            })).collect::<Vec<_>>(),
        })),
        "faults": m.faults.iter().map(|f| json!({
            "kind": f.kind, "joint": f.joint.map(|j| j + 1),
            "t": f.t, "end": f.end,
            "refused_stretches": f.refused_stretches,
            "safe_mode_s": f.safe_mode_s,
            "tip_error_max_mm": f.tip_error_max_mm,
            "estimate_error_percent": f.estimates.iter()
                .map(|e| (e.param.clone(), json!(e.percent)))
                .collect::<serde_json::Map<_, _>>(),
        })).collect::<Vec<_>>(),
        "controller_counters": {
            "guard_actions": out.counters.guard_actions,
            "bound_actions": out.counters.bound_actions,
            "skipped_updates": out.counters.skipped_updates,
            "consistency_projections": out.counters.consistency_projections,
            "refused_samples": out.counters.refused_samples,
            "gate_restarts": out.counters.gate_restarts,
            "gate_restores": out.counters.gate_restores,
        },
    })
}

/// What a run gives: its output, its metrics and its `summary.json` value (with the
/// `payload` key when the controller estimates one).
pub struct RunReport {
    pub output: RunOutput,
    pub summary: Summary,
    pub json: Value,
    pub payload: Option<RunPayload>,
    /// The scenario's `output.record_every` (what a host writing the time series keeps).
    pub record_every: usize,
}

impl RunReport {
    /// The time series as a run's files keep it: every `output.record_every`-th row (the
    /// output's tape itself when that is every row).
    pub fn recorded_tape(&self) -> std::borrow::Cow<'_, Tape> {
        if self.record_every > 1 {
            std::borrow::Cow::Owned(self.output.tape.every(self.record_every))
        } else {
            std::borrow::Cow::Borrowed(&self.output.tape)
        }
    }
}

/// Runs a resolved scenario (`progress` gets the simulated time now and then) and summarises
/// it: the one path of `sacm run`, `sacm reproduce` and `sacm sweep`. The output keeps the
/// whole time series.
pub fn run_resolved(
    r: &mut crate::resolve::Resolved,
    progress: &mut dyn FnMut(f64),
) -> Result<RunReport, LoadError> {
    run_resolved_with(r, progress, &mut (), true)
}

/// [`run_resolved`] handing every row to `sink` as the run goes
/// (`Simulation::run_with`); without `keep` the output's tape ends empty and memory does not
/// grow with the horizon (the metrics and the payload's row are read as the rows pass).
pub fn run_resolved_with(
    r: &mut crate::resolve::Resolved,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn RowSink,
    keep: bool,
) -> Result<RunReport, LoadError> {
    let mut metrics = MetricsAccumulator::new(r.metrics.clone(), r.simulation.cfg.control_period);
    let names = r
        .simulation
        .controller
        .parameterization()
        .map(|p| p.names().iter().map(|s| s.to_string()).collect())
        .unwrap_or_default();
    let mut reported = ReportedEstimate::new(names);
    let output = r.simulation.run_with(
        progress,
        &mut Tee(vec![&mut metrics, &mut reported, sink]),
        keep,
    );
    let summary = metrics.finish(&output.events, &output.saturated_steps);
    let mut json = summary_json(&r.scenario, &output, &summary);
    let payload = final_payload(&r.simulation, reported.finish())?;
    if let Some(p) = &payload {
        json["payload"] = payload_json(p, &output);
    }
    Ok(RunReport {
        output,
        summary,
        json,
        payload,
        record_every: r.scenario.output.record_every,
    })
}
