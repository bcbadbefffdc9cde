//! The measurement guard every feedback controller runs behind (docs/FAULTS.md): it checks
//! each measurement before the controller sees it, and never lets a non-finite torque out.
//!
//! - A valid sample ([`check`]) goes to the controller as it is.
//! - An invalid one does not: the controller is not stepped (its estimator, monitor and
//!   adaptation pause, so one glitch neither corrupts an estimate nor switches a mode) and the
//!   last valid command is held, as a drive holds its set point over a missed sample.
//! - A fault that lasts longer than `window` enters the safe mode ([`safe`]): damping with
//!   gravity compensation from the controller's estimate at the fault, within the torque
//!   limits. It is left once the sensors have been valid for `window` again.
//! - When the controller resumes after refused samples it is told so
//!   ([`Controller::sensor_gap`]: filters that difference successive samples start again);
//!   after the safe mode the reference it sees rejoins the host's from where the arm is
//!   ([`rejoin`]).
//! - A non-finite torque from the controller is replaced by the safe mode's.
//!
//! Each refused stretch, its end and each safe-mode entry and exit are events; the view adds
//! `sensor_valid` and `safe_mode` columns.

mod check;
mod rejoin;
mod safe;

pub use check::Invalid;

use check::{CheckConfig, SampleCheck};
use rejoin::Rejoin;
use safe::SafeTorque;

use super::{
    ControlError, Controller, ControllerCounters, ControllerEvent, EventData, Measurement,
    Reference,
};
use crate::estimation::Parameterization;
use crate::model::Model;

/// The guard's settings, per joint where a vector (the builder derives them,
/// `config::GuardSpec`).
#[derive(Clone, Debug, PartialEq)]
pub struct GuardConfig {
    /// Control period, s.
    pub period: f64,
    /// Longest run of refused samples bridged by holding the last command, s; a longer one
    /// enters the safe mode, which is left after valid samples for as long.
    pub window: f64,
    /// The fastest each joint can move, rad/s or m/s.
    pub max_speed: Vec<f64>,
    /// The largest error of a valid position sample (encoder step and noise), rad or m.
    pub position_tolerance: Vec<f64>,
    /// The standard deviation of a valid velocity sample's noise, rad/s or m/s.
    pub velocity_noise: Vec<f64>,
    /// The rate at which the safe mode's damping slows every joint, 1/s (`kappa`, [`safe`]).
    pub safe_rate: f64,
    /// The safe mode's torque limits, N m or N (infinite where none).
    pub torque_limit: Vec<f64>,
    /// How long the reference the controller sees takes to rejoin the host's after the safe
    /// mode, s.
    pub rejoin: f64,
}

impl GuardConfig {
    fn check(&self, n: usize) -> Result<(), ControlError> {
        let bad = |field: &str, value: String, expected: &str| ControlError::Config {
            field: field.into(),
            value,
            expected: expected.into(),
        };
        for (field, v) in [
            ("period", self.period),
            ("window", self.window),
            ("rejoin", self.rejoin),
            ("safe_rate", self.safe_rate),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v.to_string(), "a finite time > 0 (s)"));
            }
        }
        for (field, v, inf_ok) in [
            ("max_speed", &self.max_speed, false),
            ("position_tolerance", &self.position_tolerance, false),
            ("velocity_noise", &self.velocity_noise, false),
            ("torque_limit", &self.torque_limit, true),
        ] {
            if v.len() != n {
                return Err(bad(
                    field,
                    format!("{v:?}"),
                    &format!("{n} entries (one per joint)"),
                ));
            }
            if let Some(x) = v
                .iter()
                .find(|x| x.is_nan() || **x < 0.0 || (!inf_ok && x.is_infinite()))
            {
                return Err(bad(field, x.to_string(), "numbers >= 0"));
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Normal,
    /// Refused samples since `since`, the last command held.
    Holding {
        since: f64,
    },
    /// The safe mode; valid samples since `valid_since`.
    Safe {
        valid_since: Option<f64>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Note {
    Invalid {
        t: f64,
        why: Invalid,
        joint: Option<usize>,
    },
    Valid {
        t: f64,
        invalid_for: f64,
    },
    Safe {
        t: f64,
        entered: bool,
        reason: &'static str,
    },
}

/// A controller behind the measurement guard.
pub struct Guarded {
    inner: Box<dyn Controller>,
    period: f64,
    window: f64,
    /// The last sample's verdict.
    last_ok: bool,
    check: SampleCheck,
    safe: SafeTorque,
    state: State,
    /// The controller has given a finite command (there is one to hold).
    have_tau: bool,
    /// The torque output at the last step (zero before the first): while holding, the last
    /// valid command.
    out: Vec<f64>,
    invalid_since: Option<f64>,
    notes: [Option<Note>; 4],
    inner_columns: usize,
    rejoin: Rejoin,
}

impl Guarded {
    /// `model`: the controller's a priori model (the safe mode's gravity, with the
    /// controller's estimate taken at the fault).
    pub fn new(
        inner: Box<dyn Controller>,
        cfg: GuardConfig,
        model: Model,
    ) -> Result<Self, ControlError> {
        let n = model.dof();
        cfg.check(n)?;
        let inner_columns = inner.view_columns().len();
        Ok(Self {
            inner,
            period: cfg.period,
            window: cfg.window,
            last_ok: true,
            check: SampleCheck::new(CheckConfig {
                period: cfg.period,
                max_speed: cfg.max_speed,
                tolerance: cfg.position_tolerance,
                velocity_noise: cfg.velocity_noise,
            }),
            safe: SafeTorque::new(model, cfg.safe_rate, cfg.torque_limit),
            state: State::Normal,
            have_tau: false,
            out: vec![0.0; n],
            invalid_since: None,
            notes: [None; 4],
            inner_columns,
            rejoin: Rejoin::new(n, cfg.rejoin),
        })
    }

    pub fn inner(&self) -> &dyn Controller {
        self.inner.as_ref()
    }
    /// Whether the safe mode is on.
    pub fn in_safe_mode(&self) -> bool {
        matches!(self.state, State::Safe { .. })
    }

    fn note(&mut self, n: Note) {
        if let Some(slot) = self.notes.iter_mut().find(|s| s.is_none()) {
            *slot = Some(n);
        }
    }

    fn enter_safe(&mut self, t: f64, reason: &'static str) {
        self.safe.take_estimate(self.inner.as_ref());
        self.state = State::Safe { valid_since: None };
        self.note(Note::Safe {
            t,
            entered: true,
            reason,
        });
    }

    fn safe_torque(&mut self, tau: &mut [f64]) -> Result<(), ControlError> {
        Ok(self.safe.torque(tau)?)
    }

    /// The controller's step on a valid sample (after refused ones when `gap`).
    fn resume(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        if let Some(since) = self.invalid_since.take() {
            let safe = self.in_safe_mode();
            self.inner.sensor_gap(safe);
            if safe {
                self.rejoin.start(t, y, r);
            }
            self.note(Note::Valid {
                t,
                invalid_for: t - since,
            });
        }
        self.state = State::Normal;
        let r = self.rejoin.reference(t, r);
        self.inner.step(t, y, &r, tau)?;
        if tau.iter().all(|x| x.is_finite()) {
            self.have_tau = true;
        } else {
            self.enter_safe(t, "non-finite-torque");
            self.invalid_since = Some(t);
            self.safe_torque(tau)?;
        }
        Ok(())
    }
}

impl Controller for Guarded {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        super::check_step(self.out.len(), y, r, tau)?;
        let verdict = self.check.check(t, y);
        self.last_ok = verdict.is_none();
        // The state the safe mode acts on: measured where valid, predicted elsewhere under
        // the torque output over the period that ended.
        self.safe
            .advance(self.period, y.q, y.qd, self.check.joint_ok(), &self.out)?;
        match (verdict, self.state) {
            (None, State::Normal | State::Holding { .. }) => self.resume(t, y, r, tau)?,
            (None, State::Safe { valid_since }) => {
                let since = valid_since.unwrap_or(t);
                if t - since >= self.window - 0.5 * self.period {
                    self.note(Note::Safe {
                        t,
                        entered: false,
                        reason: "sensors-valid",
                    });
                    self.resume(t, y, r, tau)?;
                } else {
                    self.state = State::Safe {
                        valid_since: Some(since),
                    };
                    self.safe_torque(tau)?;
                }
            }
            (Some((why, joint)), state) => {
                if self.invalid_since.is_none() {
                    self.invalid_since = Some(t);
                    self.note(Note::Invalid { t, why, joint });
                }
                match state {
                    State::Normal => self.state = State::Holding { since: t },
                    State::Holding { since } if t - since >= self.window - 0.5 * self.period => {
                        self.enter_safe(t, why.name())
                    }
                    State::Safe { .. } => self.state = State::Safe { valid_since: None },
                    State::Holding { .. } => {}
                }
                if matches!(self.state, State::Holding { .. }) && self.have_tau {
                    tau.copy_from_slice(&self.out);
                } else {
                    if !self.in_safe_mode() {
                        // Refused before any command: nothing to hold.
                        self.enter_safe(t, why.name());
                    }
                    self.safe_torque(tau)?;
                }
            }
        }
        self.out.copy_from_slice(tau);
        Ok(())
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.check.reset();
        self.rejoin.reset();
        self.state = State::Normal;
        self.last_ok = true;
        self.have_tau = false;
        self.out.fill(0.0);
        self.invalid_since = None;
        self.notes = [None; 4];
    }

    fn sensor_gap(&mut self, safe_mode: bool) {
        self.inner.sensor_gap(safe_mode);
    }

    fn view_columns(&self) -> Vec<(String, String)> {
        let mut c = self.inner.view_columns();
        c.push(("sensor_valid".into(), "1 valid, 0 refused".into()));
        c.push(("safe_mode".into(), "1 on".into()));
        c
    }

    fn view(&self, out: &mut [f64]) {
        let k = self.inner_columns;
        self.inner.view(&mut out[..k]);
        out[k] = if self.last_ok { 1.0 } else { 0.0 };
        out[k + 1] = if self.in_safe_mode() { 1.0 } else { 0.0 };
    }

    fn parameterization(&self) -> Option<&Parameterization> {
        self.inner.parameterization()
    }
    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn poll_event(&mut self) -> Option<ControllerEvent> {
        if let Some(n) = self.notes.iter_mut().find_map(|s| s.take()) {
            return Some(match n {
                Note::Invalid { t, why, joint } => ControllerEvent {
                    kind: "sensor-invalid",
                    detail: match joint {
                        Some(j) => format!("t={t:.4} reason={} joint={}", why.name(), j + 1),
                        None => format!("t={t:.4} reason={} joint=all", why.name()),
                    },
                    data: EventData::SensorInvalid {
                        reason: why.name(),
                        joint,
                    },
                },
                Note::Valid { t, invalid_for } => ControllerEvent {
                    kind: "sensor-valid",
                    detail: format!("t={t:.4} invalid_for={invalid_for:.4}"),
                    data: EventData::SensorValid { invalid_for },
                },
                Note::Safe { t, entered, reason } => ControllerEvent {
                    kind: "safe-mode",
                    detail: format!(
                        "t={t:.4} {} reason={reason}",
                        if entered { "entered" } else { "left" }
                    ),
                    data: EventData::SafeMode { entered, reason },
                },
            });
        }
        self.inner.poll_event()
    }

    fn counters(&self) -> ControllerCounters {
        self.inner.counters()
    }
}
