//! The measurement guard's configuration (`controller.guard`) and its defaults derived from
//! the arm and the control rate (docs/FAULTS.md).
//!
//! - **`window`**: a run of refused samples is bridged by holding the last command, which
//!   delays the loop by half the hold on average. The loop was designed to keep a 60 degree
//!   phase margin after the sampling's own half-period delay ([`super::sampling_bandwidth`]);
//!   the hold may spend that margin down to 30 degrees at the fastest joint's crossover
//!   `omega_c = r omega_max` (`r` = 2.058, the crossover of a critically damped loop of
//!   natural frequency `omega_max`, [`super::joint_bandwidths`]):
//!   `omega_c (T + W) / 2 = atan(2 r) - pi / 6`, so `W = 2 (atan(2 r) - pi / 6) / omega_c -
//!   T`, and at least one period. A longer fault enters the safe mode.
//! - **`max_speed`**: the model's velocity limits, [`super::LimitsSpec`]'s `max_velocity` (50
//!   rad/s, beyond which a run is divergent anyway) where a joint has none.
//! - **`position_tolerance`**: the encoder step `2 pi / counts_per_rev` of the encoder the arm
//!   is derived to need ([`super::default_counts_per_rev`]); a scenario with realistic sensors
//!   uses its own encoder's step plus three standard deviations of its position noise.
//! - **`velocity_noise`**: that encoder's quantisation noise through the velocity filter
//!   ([`super::quantisation_velocity_noise`]), plus the velocity noise a scenario states.
//! - **`rejoin`**: `2 pi / omega_min`, one period of the slowest joint's servo natural
//!   frequency: the reference's offset at the safe mode's exit fades within the band the
//!   slowest servo follows.
//! - **`safe_rate`**: `kappa = 2 omega_min`, 1/s: the safe mode's damping slows every joint
//!   as a critically damped servo of the slowest joint's natural frequency would
//!   (`qdd = -kappa qd` in the inertia metric, `control::Guarded`).

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use super::derive::CROSSOVER_RATIO;
use super::{
    joint_bandwidths, per_joint, positive, BuildContext, LimitsSpec, SensorLevels, SensorSpec,
};
use crate::control::{ControlError, Controller, GuardConfig, Guarded};
use crate::model::Model;

/// The measurement guard (`controller.guard`): every field derived when absent (module doc).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GuardSpec {
    /// Default true; false: the controller sees every measurement as it comes (and may output
    /// a non-finite torque), as the thesis's loop.
    pub enabled: bool,
    /// Longest fault bridged by holding the last command, s (module doc).
    pub window: Option<f64>,
    /// Per joint, rad/s or m/s (module doc).
    pub max_speed: Vec<f64>,
    /// Per joint, rad or m (module doc).
    pub position_tolerance: Vec<f64>,
    /// Per joint, rad/s or m/s (module doc).
    pub velocity_noise: Vec<f64>,
    /// 1/s (module doc).
    pub safe_rate: Option<f64>,
    /// How long the controller's reference takes to rejoin the host's after the safe mode, s
    /// (module doc).
    pub rejoin: Option<f64>,
}

impl Default for GuardSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            window: None,
            max_speed: Vec::new(),
            position_tolerance: Vec::new(),
            velocity_noise: Vec::new(),
            safe_rate: None,
            rejoin: None,
        }
    }
}

/// `W`, s (module doc), for servo natural frequencies `omega` (rad/s) sampled every `period`.
pub fn default_guard_window(omega: &[f64], period: f64) -> f64 {
    let w_max = omega.iter().copied().fold(0.0, f64::max);
    let wc = CROSSOVER_RATIO * w_max;
    let budget = (2.0 * CROSSOVER_RATIO).atan() - std::f64::consts::PI / 6.0;
    (2.0 * budget / wc - period).max(period)
}

impl GuardSpec {
    /// Fills every absent field for `model` (the controller's model) in `ctx` (written back)
    /// and checks them all; errors name `path.field`.
    pub fn resolve(
        &mut self,
        model: &Model,
        ctx: &BuildContext,
        path: &str,
    ) -> Result<GuardConfig, ControlError> {
        let n = model.dof();
        let (period, q0) = (ctx.period, ctx.q0);
        let (omega, _) = joint_bandwidths(model, q0, period)?;
        let window = *self
            .window
            .get_or_insert_with(|| default_guard_window(&omega, period));
        positive(&format!("{path}.window"), window)?;
        let w_min = omega.iter().copied().fold(f64::INFINITY, f64::min);
        let rejoin = *self.rejoin.get_or_insert(std::f64::consts::TAU / w_min);
        positive(&format!("{path}.rejoin"), rejoin)?;
        if self.max_speed.is_empty() {
            let fallback = LimitsSpec::default().max_velocity;
            self.max_speed = crate::sim::limits::velocity_limits(model, fallback)
                .unwrap_or_else(|| vec![fallback; n]);
        }
        if self.position_tolerance.is_empty() || self.velocity_noise.is_empty() {
            // The encoder the arm is derived to need, noise-free (ideal sensors' levels).
            SensorLevels::of(&SensorSpec::default(), model, q0, period)?.fill_guard(self, n);
        }
        let safe_rate = *self.safe_rate.get_or_insert(2.0 * w_min);
        positive(&format!("{path}.safe_rate"), safe_rate)?;
        for (name, v, zero_ok) in [
            ("max_speed", &self.max_speed, false),
            ("position_tolerance", &self.position_tolerance, true),
            ("velocity_noise", &self.velocity_noise, true),
        ] {
            let field = format!("{path}.{name}");
            per_joint(&field, v, n)?;
            for (i, &x) in v.iter().enumerate() {
                if x < 0.0 || (!zero_ok && x == 0.0) {
                    let expected = if zero_ok {
                        "a number >= 0"
                    } else {
                        "a number > 0"
                    };
                    return Err(super::build::err(format!("{field}[{i}]"), x, expected));
                }
            }
        }
        let torque_limit = model
            .joints()
            .iter()
            .map(|j| j.limits.effort.unwrap_or(f64::INFINITY))
            .collect();
        Ok(GuardConfig {
            period,
            window,
            max_speed: self.max_speed.clone(),
            position_tolerance: self.position_tolerance.clone(),
            velocity_noise: self.velocity_noise.clone(),
            safe_rate,
            torque_limit,
            rejoin,
        })
    }

    /// `inner` behind the guard (as it is when `enabled` is false).
    pub fn wrap(
        &mut self,
        inner: Box<dyn Controller>,
        model: &Model,
        ctx: &BuildContext,
        path: &str,
    ) -> Result<Box<dyn Controller>, ControlError> {
        if !self.enabled {
            return Ok(inner);
        }
        let cfg = self.resolve(model, ctx, path)?;
        Ok(Box::new(Guarded::new(inner, cfg, model.clone())?))
    }
}
