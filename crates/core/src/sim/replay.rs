//! Replay: a controller (the supervisor with its estimator and change detector, or any other)
//! driven open loop by a robot log. No plant: each sample's measured `q`, `qd` (and `qdd` where
//! logged) are the measurement, the torque logged over the previous period (the drives'
//! `tau_m` where logged, else `tau`) is the applied torque the estimator sees, and the reference comes from the log (or from a trajectory the caller
//! gives). The controller's commands are recorded, not applied. What it shows: whether the
//! detector would have fired, and what the estimator converged to, on real data.

use super::runner::{Divergence, RunOutput, StopReason};
use super::tape::{EventRecord, Tape};
use super::trajectory::Trajectory;
use crate::control::Controller;
use crate::identification::{IdentError, RobotLog};
use crate::signals::{Measurement, Reference};

/// Where the reference comes from.
pub enum ReplayReference<'a> {
    /// The log's `q_d`, `qd_d`, `qdd_d` columns.
    Log,
    /// A trajectory evaluated at the log's times (less the first).
    Trajectory(&'a mut dyn Trajectory),
}

/// Relative difference allowed between the log's median sample interval and the controller's
/// period: the controller integrates over exactly its period, so a log at another rate would
/// replay another controller.
pub const PERIOD_TOLERANCE: f64 = 0.01;

/// Replays `log` through `controller` (built for period `period`, s). The tape holds `t`, the
/// log's `q{i}`, `qd{i}`, `tau{i}`, the reference `q_d{i}`, `qd_d{i}`, the controller's would-be
/// command `tau_cmd{i}`, and its view columns; the events are the controller's. `joints`: each
/// joint's name and whether it is prismatic (the units). A failing step
/// stops the replay with the time and the reason and keeps what was computed.
pub fn replay(
    controller: &mut dyn Controller,
    joints: &[(String, bool)],
    log: &RobotLog,
    period: f64,
    reference: ReplayReference,
) -> Result<RunOutput, IdentError> {
    let n = log.dof();
    log.check(n)?;
    let len = log.len();
    if len < 2 {
        return Err(IdentError::Length {
            what: "the log".into(),
            got: len,
            expected: "at least 2 samples".into(),
        });
    }
    let mut dts: Vec<f64> = log.t.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    let h = dts[dts.len() / 2];
    if h.is_nan() || h <= 0.0 || ((h - period) / period).abs() > PERIOD_TOLERANCE {
        return Err(IdentError::Config {
            field: "the log's sample interval".into(),
            value: format!("{h} s (median)"),
            expected: format!(
                "the controller's period {period} s within {:.0} % (set the scenario's rates to the log's)",
                PERIOD_TOLERANCE * 100.0
            ),
        });
    }
    let mut reference = reference;
    if matches!(reference, ReplayReference::Log) && log.reference.is_none() {
        return Err(IdentError::Config {
            field: "the log's reference".into(),
            value: "(no q_d1.., qd_d1.., qdd_d1.. columns)".into(),
            expected: "the reference the arm followed (the detector compares with it), or a scenario trajectory (--reference scenario)".into(),
        });
    }
    let derived: Vec<Vec<f64>>;
    let qd_log: &[Vec<f64>] = match &log.qd {
        Some(v) => v,
        None => {
            // Velocities by central differences (replay is off-line).
            derived = log
                .q
                .iter()
                .map(|q| {
                    let mut d = vec![0.0; len];
                    crate::identification::signal::derivative(q, h, &mut d).map(|_| d)
                })
                .collect::<Result<_, _>>()?;
            &derived
        }
    };
    controller.reset();
    if joints.len() != n {
        return Err(IdentError::Length {
            what: "the joints of the replayed model".into(),
            got: joints.len(),
            expected: format!("{n} (the log's)"),
        });
    }
    let unit = |i: usize, u: usize| match joints[i].1 {
        true => ["m", "m/s", "N"][u],
        false => ["rad", "rad/s", "N m"][u],
    };
    let mut cols: Vec<(String, String)> = vec![("t".into(), "s".into())];
    for (prefix, u) in [
        ("q", 0),
        ("qd", 1),
        ("tau", 2),
        ("q_d", 0),
        ("qd_d", 1),
        ("tau_cmd", 2),
    ] {
        for i in 0..n {
            cols.push((format!("{prefix}{}", i + 1), unit(i, u).into()));
        }
    }
    let extra = controller.view_columns();
    let extra_at = cols.len();
    cols.extend(extra.iter().cloned());
    let names = joints.iter().map(|j| j.0.clone()).collect();
    let mut tape = Tape::with_columns(names, &cols, len);
    let mut row = vec![0.0; cols.len()];
    let (mut q, mut qd, mut qdd, mut tau_prev) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // The estimator's applied torque: the drives' report where logged, else the joints'.
    let applied = log.tau_m.as_ref().unwrap_or(&log.tau);
    let (mut qr, mut qdr, mut qddr, mut cmd) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut events = Vec::new();
    let mut stop = StopReason::Horizon;
    let t0 = log.t[0];
    for k in 0..len {
        let t = log.t[k];
        RobotLog::row(&log.q, k, &mut q);
        RobotLog::row(qd_log, k, &mut qd);
        if let Some(a) = &log.qdd {
            RobotLog::row(a, k, &mut qdd);
        }
        match &mut reference {
            ReplayReference::Log => {
                let [a, b, c] = log.reference.as_ref().expect("checked above");
                RobotLog::row(a, k, &mut qr);
                RobotLog::row(b, k, &mut qdr);
                RobotLog::row(c, k, &mut qddr);
            }
            ReplayReference::Trajectory(tr) => {
                if let Err(e) = tr.eval(t - t0, &mut qr, &mut qdr, &mut qddr) {
                    stop = StopReason::Failed { t, error: e.into() };
                    break;
                }
            }
        }
        let meas = Measurement {
            q: &q,
            qd: &qd,
            qdd: log.qdd.as_ref().map(|_| qdd.as_slice()),
            tau: if k == 0 { None } else { Some(&tau_prev) },
        };
        let r = Reference {
            q: &qr,
            qd: &qdr,
            qdd: &qddr,
        };
        if let Err(e) = controller.step(t - t0, &meas, &r, &mut cmd) {
            stop = StopReason::Failed { t, error: e.into() };
            break;
        }
        while let Some(ev) = controller.poll_event() {
            events.push(EventRecord {
                t,
                kind: format!("controller:{}", ev.kind),
                detail: ev.detail,
                data: ev.data,
            });
        }
        row[0] = t;
        for i in 0..n {
            row[1 + i] = q[i];
            row[1 + n + i] = qd[i];
            row[1 + 2 * n + i] = log.tau[i][k];
            row[1 + 3 * n + i] = qr[i];
            row[1 + 4 * n + i] = qdr[i];
            row[1 + 5 * n + i] = cmd[i];
        }
        controller.view(&mut row[extra_at..]);
        tape.push_row(&row);
        if cmd.iter().any(|v| !v.is_finite()) {
            stop = StopReason::Diverged {
                t,
                why: Divergence::NonFinite {
                    what: "controller output",
                },
            };
            break;
        }
        RobotLog::row(applied, k, &mut tau_prev);
    }
    Ok(RunOutput {
        stop,
        tape,
        events,
        saturated_steps: Vec::new(),
        control_period: period,
        counters: controller.counters(),
    })
}
