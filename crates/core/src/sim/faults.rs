//! Injected faults (the scenario's `[[fault]]`s, docs/FAULTS.md): what the sensors deliver
//! is corrupted after the sensor model, what the actuators deliver after their limits.
//!
//! - `Nan`: the position and velocity read NaN.
//! - `Dropout`: the sensors repeat the last sample they delivered (stale data).
//! - `Spike`: an encoder glitch of `magnitude` rad (or m) on the position, one sample.
//! - `Stuck`: the position reads the value it had when the fault started; the velocity
//!   channel (the drive's own) goes on.
//! - `NoiseBurst`: zero-mean Gaussian noise of `magnitude` times the sensors' noise level
//!   (`base_q`, `base_qd` per joint) added to the position and velocity.
//! - `TorqueLoss`: the actuator outputs zero whatever is commanded. The drive still reports
//!   the torque it was told to apply, unless the joint's torque is measured (the runner).
//!
//! Each fault acts on one joint or on all (`joint: None`) over `[t, t + duration)` (a spike
//! on the first control instant at or after `t`); its start and end are events.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::tape::EventRecord;
use crate::control::EventData;

/// What a fault does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    Nan,
    Dropout,
    Spike { magnitude: f64 },
    Stuck,
    NoiseBurst { magnitude: f64 },
    TorqueLoss,
}

impl FaultKind {
    /// The scenario's name of the kind.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Nan => "nan",
            FaultKind::Dropout => "dropout",
            FaultKind::Spike { .. } => "spike",
            FaultKind::Stuck => "stuck",
            FaultKind::NoiseBurst { .. } => "noise-burst",
            FaultKind::TorqueLoss => "torque-loss",
        }
    }
}

/// One fault: `kind` on `joint` (0-based; `None`: every joint) from `t` for `duration` s.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    pub kind: FaultKind,
    pub t: f64,
    pub duration: f64,
    pub joint: Option<usize>,
}

/// The faults of a run and their state.
#[derive(Clone, Debug)]
pub struct Faults {
    faults: Vec<Fault>,
    active: Vec<bool>,
    /// A spike has fired.
    fired: Vec<bool>,
    /// Per fault, the positions a stuck sensor reads (taken when it starts).
    frozen: Vec<Vec<f64>>,
    last_q: Vec<f64>,
    last_qd: Vec<f64>,
    base_q: Vec<f64>,
    base_qd: Vec<f64>,
    rng: ChaCha8Rng,
    seed: u64,
}

impl Faults {
    /// No faults on `n` joints.
    pub fn none(n: usize) -> Self {
        Self::new(Vec::new(), vec![0.0; n], vec![0.0; n], 0)
    }

    /// `faults` with the sensors' noise levels `base_q`, `base_qd` (the noise burst's unit)
    /// and the burst's generator seeded by `seed`.
    pub fn new(faults: Vec<Fault>, base_q: Vec<f64>, base_qd: Vec<f64>, seed: u64) -> Self {
        let (k, n) = (faults.len(), base_q.len());
        Self {
            active: vec![false; k],
            fired: vec![false; k],
            frozen: vec![vec![0.0; n]; k],
            last_q: vec![0.0; n],
            last_qd: vec![0.0; n],
            faults,
            base_q,
            base_qd,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seed,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Back to the state before a run.
    pub fn reset(&mut self) {
        self.active.fill(false);
        self.fired.fill(false);
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
    }

    /// How many faults act at the last instant given to [`Faults::sensors`].
    pub fn active_count(&self) -> usize {
        self.active.iter().filter(|a| **a).count()
    }

    fn joints(&self, f: &Fault) -> std::ops::Range<usize> {
        match f.joint {
            Some(j) => j..j + 1,
            None => 0..self.last_q.len(),
        }
    }

    /// Starts and ends the faults due at `t` (their events into `events`), then corrupts the
    /// sensors' outputs `q`, `qd` in place.
    pub fn sensors(
        &mut self,
        t: f64,
        period: f64,
        q: &mut [f64],
        qd: &mut [f64],
        events: &mut Vec<EventRecord>,
    ) {
        let eps = 1e-6 * period;
        for (i, f) in self.faults.iter().enumerate() {
            let on = match f.kind {
                FaultKind::Spike { .. } => !self.fired[i] && t >= f.t - eps,
                _ => t >= f.t - eps && t < f.t + f.duration - eps,
            };
            if on != self.active[i] {
                self.active[i] = on;
                if on && f.kind == FaultKind::Stuck {
                    self.frozen[i].copy_from_slice(q);
                }
                let joint = match f.joint {
                    Some(j) => format!("joint={}", j + 1),
                    None => "joint=all".into(),
                };
                events.push(EventRecord {
                    t,
                    kind: "fault".into(),
                    detail: format!(
                        "{} {joint} {}",
                        f.kind.name(),
                        if on { "start" } else { "end" }
                    ),
                    data: EventData::Fault {
                        kind: f.kind.name(),
                        joint: f.joint,
                        start: on,
                    },
                });
            }
        }
        for i in 0..self.faults.len() {
            if !self.active[i] {
                continue;
            }
            let f = &self.faults[i];
            let js = self.joints(f);
            match f.kind {
                FaultKind::Stuck => {
                    for j in js {
                        q[j] = self.frozen[i][j];
                    }
                }
                FaultKind::Spike { magnitude } => {
                    for j in js {
                        q[j] += magnitude;
                    }
                    self.fired[i] = true;
                }
                FaultKind::NoiseBurst { magnitude } => {
                    for j in js {
                        let (a, b): (f64, f64) = (
                            StandardNormal.sample(&mut self.rng),
                            StandardNormal.sample(&mut self.rng),
                        );
                        q[j] += magnitude * self.base_q[j] * a;
                        qd[j] += magnitude * self.base_qd[j] * b;
                    }
                }
                FaultKind::Nan => {
                    for j in js {
                        q[j] = f64::NAN;
                        qd[j] = f64::NAN;
                    }
                }
                FaultKind::Dropout => {
                    for j in js {
                        q[j] = self.last_q[j];
                        qd[j] = self.last_qd[j];
                    }
                }
                FaultKind::TorqueLoss => {}
            }
        }
        self.last_q.copy_from_slice(q);
        self.last_qd.copy_from_slice(qd);
    }

    /// Zeroes the output of every actuator with a torque loss active.
    pub fn actuators(&self, tau: &mut [f64]) {
        for (i, f) in self.faults.iter().enumerate() {
            if self.active[i] && f.kind == FaultKind::TorqueLoss {
                for j in self.joints(f) {
                    tau[j] = 0.0;
                }
            }
        }
    }
}
