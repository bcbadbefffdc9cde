//! The plausibility check of one measurement against the last valid one (docs/FAULTS.md).
//!
//! Per joint `j`, a sample is refused when
//! - any of its values is not finite (`q_j`, `qd_j`, and `qdd_j`, `tau_j` when given):
//!   [`Invalid::NonFinite`];
//! - its velocity is beyond the joint's speed limit by more than three standard deviations of
//!   the velocity noise, `|qd_j| > v_max,j + 3 sigma_v,j` ([`Invalid::Speed`]: the plant
//!   cannot move that fast, so a velocity-only glitch out of range is refused; one within it
//!   is no larger than a sample of real motion);
//! - its position moved farther from the last valid one than the joint can move in the time
//!   between them: `|q_j - q_j,valid| > v_max,j (t - t_valid) + 2 tol_j` ([`Invalid::Jump`],
//!   an encoder glitch);
//! - its position is bit for bit the last valid one while the measured velocity says it moved
//!   by more than the encoder resolves and the velocity noise explains: `|d_j + s_j| >
//!   2 tol_j + 3 sigma_v,j T sqrt(k_j + 1)`, with `d_j` the least displacement the velocities
//!   at both ends allow (`(t - t_valid) min(|qd_j|, |qd_j,valid|)` with their sign when they
//!   agree, else zero: a joint that sticks by friction stops within a period) and `s_j`,
//!   `k_j` the displacement and samples accumulated while `q_j` kept its value
//!   ([`Invalid::Frozen`], a stuck sensor);
//!
//! and the whole sample when every position and velocity is bit for bit the previous sample's
//! while some velocity is not zero ([`Invalid::Stale`]: a moving arm's measurement cannot
//! repeat exactly; a repeat is a sensor that stopped delivering). Allocates nothing.

use crate::signals::Measurement;

/// The least a joint moves over `dt` between velocities `v0` and `v1` if its speed changes
/// monotonically: `dt min(|v0|, |v1|)` with their sign when they agree, else nothing (it may
/// have stopped in between, as a joint that sticks by friction does within one period).
fn least_displacement(dt: f64, v1: f64, v0: f64) -> f64 {
    if v0 * v1 > 0.0 {
        dt * v0.signum() * v0.abs().min(v1.abs())
    } else {
        0.0
    }
}

/// Why a sample was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Invalid {
    NonFinite,
    Speed,
    Jump,
    Frozen,
    Stale,
}

impl Invalid {
    pub fn name(self) -> &'static str {
        match self {
            Invalid::NonFinite => "non-finite",
            Invalid::Speed => "implausible-velocity",
            Invalid::Jump => "implausible-jump",
            Invalid::Frozen => "frozen-position",
            Invalid::Stale => "stale-sample",
        }
    }
}

/// What the check needs to know of the sensors (per joint).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct CheckConfig {
    pub period: f64,
    pub max_speed: Vec<f64>,
    pub tolerance: Vec<f64>,
    pub velocity_noise: Vec<f64>,
}

/// The check's state: the last valid sample, the previous raw sample.
#[derive(Clone, Debug)]
pub(super) struct SampleCheck {
    cfg: CheckConfig,
    valid_q: Vec<f64>,
    valid_qd: Vec<f64>,
    valid_t: f64,
    have_valid: bool,
    prev_q: Vec<f64>,
    prev_qd: Vec<f64>,
    have_prev: bool,
    /// Per joint: the displacement the velocity integrates to while `q_j` kept its value, and
    /// the samples in that stretch.
    still: Vec<f64>,
    still_samples: Vec<u32>,
    /// Per joint: the last sample's verdict on that joint (the safe mode uses valid joints).
    joint_ok: Vec<bool>,
}

impl SampleCheck {
    pub(super) fn new(cfg: CheckConfig) -> Self {
        let n = cfg.max_speed.len();
        Self {
            cfg,
            valid_q: vec![0.0; n],
            valid_qd: vec![0.0; n],
            valid_t: 0.0,
            have_valid: false,
            prev_q: vec![0.0; n],
            prev_qd: vec![0.0; n],
            have_prev: false,
            still: vec![0.0; n],
            still_samples: vec![0; n],
            joint_ok: vec![true; n],
        }
    }

    pub(super) fn reset(&mut self) {
        self.have_valid = false;
        self.have_prev = false;
        self.still.fill(0.0);
        self.still_samples.fill(0);
        self.joint_ok.fill(true);
    }

    pub(super) fn joint_ok(&self) -> &[bool] {
        &self.joint_ok
    }

    /// Checks the sample at `t`; a valid one becomes the reference of the next. Returns the
    /// first reason found and its joint (0-based; `None`: the whole sample).
    pub(super) fn check(&mut self, t: f64, y: &Measurement) -> Option<(Invalid, Option<usize>)> {
        let n = self.joint_ok.len();
        let mut first: Option<(Invalid, Option<usize>)> = None;
        let stale = self.have_prev
            && y.qd.iter().any(|&v| v != 0.0 && v.is_finite())
            && y.q.iter().all(|v| v.is_finite())
            && (0..n).all(|j| {
                y.q[j].to_bits() == self.prev_q[j].to_bits()
                    && y.qd[j].to_bits() == self.prev_qd[j].to_bits()
            });
        self.prev_q.copy_from_slice(y.q);
        self.prev_qd.copy_from_slice(y.qd);
        self.have_prev = true;
        if stale {
            self.joint_ok.fill(false);
            return Some((Invalid::Stale, None));
        }
        let dt = t - self.valid_t;
        for j in 0..n {
            let finite = y.q[j].is_finite()
                && y.qd[j].is_finite()
                && y.qdd.is_none_or(|a| a[j].is_finite())
                && y.tau.is_none_or(|a| a[j].is_finite());
            let verdict = if !finite {
                Some(Invalid::NonFinite)
            } else if y.qd[j].abs() > self.cfg.max_speed[j] + 3.0 * self.cfg.velocity_noise[j] {
                Some(Invalid::Speed)
            } else if !self.have_valid {
                None
            } else if (y.q[j] - self.valid_q[j]).abs()
                > self.cfg.max_speed[j] * dt + 2.0 * self.cfg.tolerance[j]
            {
                Some(Invalid::Jump)
            } else if y.q[j].to_bits() == self.valid_q[j].to_bits() {
                let moved = self.still[j] + least_displacement(dt, y.qd[j], self.valid_qd[j]);
                let k = f64::from(self.still_samples[j] + 1);
                let bound = 2.0 * self.cfg.tolerance[j]
                    + 3.0 * self.cfg.velocity_noise[j] * self.cfg.period * k.sqrt();
                (moved.abs() > bound).then_some(Invalid::Frozen)
            } else {
                None
            };
            self.joint_ok[j] = verdict.is_none();
            if let (Some(v), None) = (verdict, first) {
                first = Some((v, Some(j)));
            }
        }
        if first.is_none() {
            for j in 0..n {
                if self.have_valid && y.q[j].to_bits() == self.valid_q[j].to_bits() {
                    self.still[j] += least_displacement(dt, y.qd[j], self.valid_qd[j]);
                    self.still_samples[j] += 1;
                } else {
                    self.still[j] = 0.0;
                    self.still_samples[j] = 0;
                }
            }
            self.valid_q.copy_from_slice(y.q);
            self.valid_qd.copy_from_slice(y.qd);
            self.valid_t = t;
            self.have_valid = true;
        }
        first
    }
}
