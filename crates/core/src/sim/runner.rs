//! The runner owns the loop. Each control period `T`: apply due events, sample the sensors,
//! evaluate the reference, step the controller, saturate, sample the disturbance, record a
//! row, then integrate the plant over `[t, t + T]` with the torque held (zero-order hold), by
//! RK4, Dormand-Prince or the implicit step ([`IntegratorKind`]).
//! It returns a typed stop reason and everything recorded up to the stop.

use thiserror::Error;

use super::actuators::Actuators;
use super::disturbance::Disturbance;
use super::events::{Drift, Event};
use super::faults::Faults;
use super::implicit::ImplicitEuler;
use super::integrator::{DormandPrince, Rk4};
use super::plant::Plant;
use super::sensors::{SensorKind, Sensors};
use super::tape::{EventRecord, RowBlock, RowSink, Tape};
use super::trajectory::{Trajectory, TrajectoryError};
use crate::control::EventData;
use crate::control::{
    parameter_unit, ControlError, Controller, ControllerCounters, Measurement, Reference,
};
use crate::dynamics::kinematics::{frame_positions_at, KinematicsWs};
use crate::dynamics::DynError;
use crate::model::ModelError;

/// How the plant is integrated between control instants.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorKind {
    /// Classical RK4 with `substeps` equal steps per control period.
    Rk4 { substeps: usize },
    /// Adaptive Dormand-Prince 5(4) (reference solutions).
    DormandPrince { rtol: f64, atol: f64 },
    /// Semi-implicit Euler with the viscous damping and the Coulomb friction implicit
    /// ([`super::implicit`]), `substeps` equal steps per control period: stable for any link
    /// inertia and damping, sticks without chatter.
    Implicit { substeps: usize },
}

/// Rates and limits of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Horizon, s.
    pub duration: f64,
    /// Control period `T`, s.
    pub control_period: f64,
    pub integrator: IntegratorKind,
    /// A run whose joint speed exceeds this bound (rad/s or m/s) has diverged.
    pub max_velocity: f64,
    /// Per-joint bounds replacing `max_velocity` (rad/s or m/s), e.g. the model's velocity
    /// limits (`config::LimitsSpec::velocity`).
    pub velocity_bound: Option<Vec<f64>>,
}

/// Why a run was declared diverged.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Divergence {
    #[error("non-finite {what}")]
    NonFinite { what: &'static str },
    #[error("joint {joint} speed {value} exceeds the bound {bound}")]
    VelocityBound {
        joint: usize,
        value: f64,
        bound: f64,
    },
}

/// What stopped a run that did not reach its horizon for numerical reasons.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunError {
    #[error(transparent)]
    Dynamics(#[from] DynError),
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    #[error(transparent)]
    Event(#[from] ModelError),
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StopReason {
    /// Reached the horizon.
    Horizon,
    /// The state blew up at `t`.
    Diverged { t: f64, why: Divergence },
    /// A component failed at `t`.
    Failed { t: f64, error: RunError },
}

impl StopReason {
    pub fn is_horizon(&self) -> bool {
        matches!(self, StopReason::Horizon)
    }
    /// One line for logs and `summary.json`.
    pub fn describe(&self) -> String {
        match self {
            StopReason::Horizon => "horizon".into(),
            StopReason::Diverged { t, why } => format!("diverged at t = {t} s: {why}"),
            StopReason::Failed { t, error } => format!("failed at t = {t} s: {error}"),
        }
    }
}

/// What a run returns.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub stop: StopReason,
    pub tape: Tape,
    pub events: Vec<EventRecord>,
    /// Control periods with saturation, per joint.
    pub saturated_steps: Vec<u64>,
    pub control_period: f64,
    /// The controller's guard and bound counts at the end.
    pub counters: ControllerCounters,
}

/// Rows a streaming run hands to its sink at a time ([`Simulation::run_with`]): 4096 rows of
/// 66 columns are 2.2 MB.
pub const STREAM_ROWS: usize = 4096;

/// A configured closed loop.
pub struct Simulation {
    pub cfg: SimConfig,
    pub plant: Plant,
    pub controller: Box<dyn Controller>,
    pub trajectory: Box<dyn Trajectory>,
    pub sensors: Sensors,
    pub actuators: Actuators,
    pub disturbance: Disturbance,
    pub events: Vec<Event>,
    /// Injected sensor and actuator faults ([`Faults::none`] for none).
    pub faults: Faults,
    /// Initial state.
    pub q0: Vec<f64>,
    pub qd0: Vec<f64>,
}

enum Stepper {
    Rk4(Rk4, usize),
    Dp(DormandPrince),
    Implicit(Box<ImplicitEuler>, usize),
}

impl Simulation {
    /// Number of control periods in the horizon.
    pub fn steps(&self) -> usize {
        (self.cfg.duration / self.cfg.control_period).round() as usize
    }

    /// Runs to the horizon or the first failure. `progress` receives the simulated time now
    /// and then.
    ///
    /// The controller and the trajectory are reset first; the plant's parameters, the
    /// sensors, the disturbance and the actuators are restored at the end (the final truth is
    /// in the tape's `true_*` columns). So running it again gives the same output.
    pub fn run(&mut self, progress: &mut dyn FnMut(f64)) -> RunOutput {
        self.run_with(progress, &mut (), true)
    }

    /// [`Simulation::run`] handing every row to `sink` as it goes, [`STREAM_ROWS`] rows at a
    /// time (and the rest at the end, after the stop event). With `keep` the output's tape
    /// holds the whole run as `run`'s does; without, it is cleared after each hand-over, so
    /// memory does not grow with the horizon and the output's tape ends empty (its columns
    /// named).
    pub fn run_with(
        &mut self,
        progress: &mut dyn FnMut(f64),
        sink: &mut dyn RowSink,
        keep: bool,
    ) -> RunOutput {
        self.controller.reset();
        self.trajectory.reset();
        self.faults.reset();
        // No torque applied before the first instant (the measured acceleration there, with
        // acceleration sensors, is the plant's under zero torque, as on a first run).
        self.plant.tau.fill(0.0);
        let initial = Initial {
            model: self.plant.model.clone(),
            sensors: self.sensors.clone(),
            disturbance: self.disturbance.clone(),
            actuators: self.actuators.clone(),
        };
        let n = self.plant.dof();
        let t_ctl = self.cfg.control_period;
        let steps = self.steps();
        let bound: Vec<f64> = match &self.cfg.velocity_bound {
            Some(b) if b.len() == n => b.clone(),
            _ => vec![self.cfg.max_velocity; n],
        };
        let joints: Vec<String> = self
            .plant
            .model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut cols: Vec<(String, String)> = vec![("t".into(), "s".into())];
        let unit = |i: usize| {
            if self.plant.model.joints()[i].kind.is_prismatic() {
                ("m", "m/s", "N", "m/s^2")
            } else {
                ("rad", "rad/s", "N m", "rad/s^2")
            }
        };
        for (prefix, k) in [
            ("q", 0),
            ("qd", 1),
            ("q_d", 0),
            ("qd_d", 1),
            ("e", 0),
            ("tau", 2),
            ("tau_cmd", 2),
            ("dist", 2),
            ("qdd_d", 3),
        ] {
            for i in 0..n {
                let u = unit(i);
                let u = [u.0, u.1, u.2, u.3][k];
                cols.push((format!("{prefix}{}", i + 1), u.into()));
            }
        }
        // What the sensors reported, where it can differ from the plant's state.
        let measured =
            matches!(self.sensors.kind, SensorKind::Realistic { .. }) || !self.faults.is_empty();
        if measured {
            for (prefix, k) in [("q_m", 0), ("qd_m", 1)] {
                for i in 0..n {
                    let u = unit(i);
                    cols.push((format!("{prefix}{}", i + 1), [u.0, u.1][k].into()));
                }
            }
        }
        // The measured acceleration (where the sensors give one) and the torque the
        // controller measured (where a fault can make it differ from `tau`).
        let accel = self.sensors.has_acceleration();
        if accel {
            for i in 0..n {
                cols.push((format!("qdd_m{}", i + 1), unit(i).3.into()));
            }
        }
        let drive = !self.faults.is_empty();
        if drive {
            for i in 0..n {
                cols.push((format!("tau_m{}", i + 1), unit(i).2.into()));
            }
        }
        for c in ["tip_x", "tip_y", "tip_z", "tip_d_x", "tip_d_y", "tip_d_z"] {
            cols.push((c.into(), "m".into()));
        }
        cols.push(("tip_error".into(), "mm".into()));
        let faults_at = (!self.faults.is_empty()).then(|| {
            cols.push(("faults".into(), "active faults".into()));
            cols.len() - 1
        });
        let extra = self.controller.view_columns();
        let extra_at = cols.len();
        cols.extend(extra.iter().cloned());
        // The true values of what the controller estimates, from the plant (events included).
        let truth = self.controller.parameterization().cloned();
        let truth_at = cols.len();
        if let Some(p) = &truth {
            for name in p.names() {
                cols.push((format!("true_{name}"), parameter_unit(name).into()));
            }
        }
        let capacity = if keep {
            steps + 1
        } else {
            (steps + 1).min(STREAM_ROWS + RowBlock::ROWS)
        };
        let mut tape = Tape::with_columns(joints, &cols, capacity);
        // The first row not yet handed to the sink.
        let mut handed = 0;
        let mut row = vec![0.0; cols.len()];
        let mut block = RowBlock::new(cols.len());
        let mut records = Vec::new();

        let mut x = vec![0.0; 2 * n];
        x[..n].copy_from_slice(&self.q0);
        x[n..].copy_from_slice(&self.qd0);
        let (mut qdd_true, mut qr, mut qdr, mut qddr) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut tau_cmd, mut tau, mut dist) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        // What the drives report: their output after the limits (`tau` is what the joints
        // get, after any torque loss; measured instead with joint torque sensors).
        let mut tau_drive = vec![0.0; n];
        let mut kin = KinematicsWs::new(&self.plant.model);
        let tip = self.plant.model.tip_frame();
        let mut stepper = match self.cfg.integrator {
            IntegratorKind::Rk4 { substeps } => Stepper::Rk4(Rk4::new(2 * n), substeps.max(1)),
            IntegratorKind::DormandPrince { rtol, atol } => {
                Stepper::Dp(DormandPrince::new(2 * n, rtol, atol))
            }
            IntegratorKind::Implicit { substeps } => Stepper::Implicit(
                Box::new(ImplicitEuler::new(&self.plant.model)),
                substeps.max(1),
            ),
        };
        let mut order: Vec<usize> = (0..self.events.len()).collect();
        order.sort_by(|&a, &b| self.events[a].t.total_cmp(&self.events[b].t));
        let mut next_event = 0;
        let mut drifts: Vec<Drift> = Vec::new();
        let report_every = (steps / 100).max(1);
        let mut stop = StopReason::Horizon;

        for k in 0..=steps {
            let t = k as f64 * t_ctl;
            // Events due by now (allowing for round-off of a millionth of a period).
            while next_event < order.len() && self.events[order[next_event]].t <= t + 1e-6 * t_ctl {
                let ev = &self.events[order[next_event]];
                match ev.apply(&mut self.plant.model) {
                    Ok((detail, drift, change)) => {
                        records.push(EventRecord {
                            t,
                            kind: event_kind_name(ev),
                            detail,
                            data: EventData::Plant(change),
                        });
                        drifts.extend(drift);
                    }
                    Err(e) => {
                        stop = StopReason::Failed { t, error: e.into() };
                        break;
                    }
                }
                next_event += 1;
            }
            if !stop.is_horizon() {
                break;
            }
            for d in &drifts {
                if let Err(e) = d.apply(&mut self.plant.model, t) {
                    stop = StopReason::Failed { t, error: e.into() };
                }
            }
            if !stop.is_horizon() {
                break;
            }
            let (q, qd) = x.split_at(n);
            if self.sensors.has_acceleration() {
                if let Err(e) = self.plant.acceleration(q, qd, &mut qdd_true) {
                    stop = StopReason::Failed { t, error: e.into() };
                    break;
                }
            }
            self.sensors.measure(q, qd, &qdd_true);
            self.faults.sensors(
                t,
                t_ctl,
                &mut self.sensors.q,
                &mut self.sensors.qd,
                &mut records,
            );
            if let Err(e) = self.trajectory.eval(t, &mut qr, &mut qdr, &mut qddr) {
                stop = StopReason::Failed { t, error: e.into() };
                break;
            }
            let meas = Measurement {
                q: &self.sensors.q,
                qd: &self.sensors.qd,
                tau: match (k, self.sensors.joint_torque) {
                    (0, _) => None,
                    (_, true) => Some(&tau),
                    (_, false) => Some(&tau_drive),
                },
                qdd: if self.sensors.has_acceleration() {
                    Some(&self.sensors.qdd)
                } else {
                    None
                },
            };
            let reference = Reference {
                q: &qr,
                qd: &qdr,
                qdd: &qddr,
            };
            if let Err(e) = self.controller.step(t, &meas, &reference, &mut tau_cmd) {
                stop = StopReason::Failed { t, error: e.into() };
                break;
            }
            while let Some(ev) = self.controller.poll_event() {
                records.push(EventRecord {
                    t,
                    kind: format!("controller:{}", ev.kind),
                    detail: ev.detail,
                    data: ev.data,
                });
            }
            self.actuators.apply(&tau_cmd, &mut tau);
            tau_drive.copy_from_slice(&tau);
            self.faults.actuators(&mut tau);
            self.disturbance.sample(t, qd, &mut dist);
            // Tip of the actual and of the desired configuration (kinematics are exact).
            let model = &self.plant.model;
            let [p, pd] = frame_positions_at(model, &mut kin, q, &qr, tip).unwrap_or_default();
            row[0] = t;
            for i in 0..n {
                row[1 + i] = q[i];
                row[1 + n + i] = qd[i];
                row[1 + 2 * n + i] = qr[i];
                row[1 + 3 * n + i] = qdr[i];
                row[1 + 4 * n + i] = qr[i] - q[i];
                row[1 + 5 * n + i] = tau[i];
                row[1 + 6 * n + i] = tau_cmd[i];
                row[1 + 7 * n + i] = dist[i];
                row[1 + 8 * n + i] = qddr[i];
            }
            let mut b = 1 + 9 * n;
            if measured {
                row[b..b + n].copy_from_slice(&self.sensors.q);
                row[b + n..b + 2 * n].copy_from_slice(&self.sensors.qd);
                b += 2 * n;
            }
            if accel {
                row[b..b + n].copy_from_slice(&self.sensors.qdd);
                b += n;
            }
            if drive {
                // What the controller reads at the next instant as the applied torque.
                let m = if self.sensors.joint_torque {
                    &tau
                } else {
                    &tau_drive
                };
                row[b..b + n].copy_from_slice(m);
                b += n;
            }
            row[b..b + 3].copy_from_slice(p.as_slice());
            row[b + 3..b + 6].copy_from_slice(pd.as_slice());
            row[b + 6] = (p - pd).norm() * 1e3;
            if let Some(c) = faults_at {
                row[c] = self.faults.active_count() as f64;
            }
            self.controller.view(&mut row[extra_at..truth_at]);
            if let Some(p) = &truth {
                p.theta_of(&self.plant.model, &mut row[truth_at..]);
            }
            block.push(&row, &mut tape);
            if tape.len() - handed >= STREAM_ROWS {
                sink.rows(&tape, handed..tape.len(), &records);
                handed = tape.len();
                if !keep {
                    tape.clear();
                    handed = 0;
                }
            }
            if k % report_every == 0 {
                progress(t);
            }
            if k == steps {
                break;
            }
            for i in 0..n {
                self.plant.tau[i] = tau[i] + dist[i];
            }
            let res = match &mut stepper {
                Stepper::Rk4(rk, sub) => {
                    let h = t_ctl / *sub as f64;
                    let mut r = Ok(());
                    for s in 0..*sub {
                        r = rk.step(&mut self.plant, t + s as f64 * h, &mut x, h);
                        if r.is_err() {
                            break;
                        }
                    }
                    r
                }
                Stepper::Dp(dp) => dp.integrate(&mut self.plant, t, t + t_ctl, &mut x),
                Stepper::Implicit(im, sub) => {
                    let h = t_ctl / *sub as f64;
                    let mut r = Ok(());
                    for _ in 0..*sub {
                        r = im.step(&self.plant.model, &self.plant.tau, &mut x, h);
                        if r.is_err() {
                            break;
                        }
                    }
                    r
                }
            };
            let t1 = t + t_ctl;
            if let Err(e) = res {
                stop = StopReason::Failed {
                    t: t1,
                    error: e.into(),
                };
                break;
            }
            if x.iter().any(|v| !v.is_finite()) {
                stop = StopReason::Diverged {
                    t: t1,
                    why: Divergence::NonFinite {
                        what: "plant state",
                    },
                };
                break;
            }
            if let Some(j) = (0..n).find(|&j| x[n + j].abs() > bound[j]) {
                stop = StopReason::Diverged {
                    t: t1,
                    why: Divergence::VelocityBound {
                        joint: j + 1,
                        value: x[n + j],
                        bound: bound[j],
                    },
                };
                break;
            }
        }
        block.flush(&mut tape);
        if !stop.is_horizon() {
            let t = match &stop {
                StopReason::Diverged { t, .. } | StopReason::Failed { t, .. } => *t,
                StopReason::Horizon => 0.0,
            };
            records.push(EventRecord {
                t,
                kind: "stop".into(),
                detail: stop.describe(),
                data: EventData::Stop {
                    diverged: matches!(stop, StopReason::Diverged { .. }),
                },
            });
        }
        sink.rows(&tape, handed..tape.len(), &records);
        if !keep {
            tape.clear();
        }
        let out = RunOutput {
            stop,
            tape,
            events: records,
            saturated_steps: self.actuators.saturated_steps.clone(),
            control_period: t_ctl,
            counters: self.controller.counters(),
        };
        // The plant, the sensors and the disturbance back to their state before the run (the
        // events changed the plant; the generators moved on); the controller keeps its final
        // state for the caller to read and is reset when the next run starts.
        self.plant.model = initial.model;
        self.sensors = initial.sensors;
        self.disturbance = initial.disturbance;
        self.actuators = initial.actuators;
        out
    }
}

/// What a run changes and restores at its end.
struct Initial {
    model: crate::model::Model,
    sensors: Sensors,
    disturbance: Disturbance,
    actuators: Actuators,
}

fn event_kind_name(e: &Event) -> String {
    use super::events::EventKind::*;
    match e.kind {
        ThesisPayload { .. } => "payload-change",
        Attach(_) => "payload-attach",
        Detach { .. } => "payload-drop",
        MassDrift { .. } => "mass-drift",
        Friction { .. } => "friction-change",
    }
    .into()
}
