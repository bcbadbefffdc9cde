//! The estimators' innovation gate (`controller.estimator.gate`) and its defaults derived
//! from the estimator's filter and row count (docs/FAULTS.md, `estimation::GateConfig`).
//!
//! - **`false_refusal`**: the probability that a quiet sample is refused, `1e-3` per sample
//!   (stated, as a significance level is: at 1 kHz about one sample a second is lost by
//!   chance, a thousandth of the data).
//! - **`persistence`**: `k tau_c`, `tau_c = max(2 / lambda_f, T)` the rows' correlation time
//!   (the estimator's [`crate::estimation::Estimator::covariance_time`]). Quiet samples
//!   about `tau_c` apart are nearly independent, and each is refused with probability
//!   `alpha`, so a quiet refusal lasting `k tau_c` comes about `alpha^k / tau_c` times a
//!   second; `k` is the least integer that keeps that within `false_restart_rate`
//!   (`k = ceil(ln(r tau_c) / ln alpha)`: 3 at the defaults, 192 ms at `filter_hz` = 5).
//!   A refusal beyond it is data that disagrees with the estimate.
//! - **`level_time`**: the quiet level is a mean of `d^2 / m`, whose relative spread over `N`
//!   independent samples is `sqrt(2 / (m N))`; samples are independent about every `tau_c`.
//!   A level within `eps = 20 %` (the refusal probability then stays within a factor of
//!   about 3 of `false_refusal`) needs `N = 2 / (m eps^2)`, so `level_time = N tau_c` (at
//!   least `tau_c`).
//! - **`relative_floor`**: `(omega_T T)^2 / 12`, the trapezoidal rule's relative error over a
//!   period on motion at `omega_T` ([`super::sampling_bandwidth`], the fastest servo the
//!   control rate supports; 6.4e-3 at any rate, as `omega_T T` is a constant): the rows are
//!   integrated by that rule, so an innovation within that share of the rows is their own
//!   discretisation error in some motion the loop may make, never a fault. Without it a
//!   level learnt on smooth motion (1e-7 of the rows on the Panda with ideal sensors) would
//!   refuse the rows of any brisker motion.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use super::positive;
use crate::control::ControlError;
use crate::estimation::GateConfig;

/// The relative accuracy of the learnt quiet level (module doc).
const LEVEL_ACCURACY: f64 = 0.2;

/// The innovation gate of an estimator: every field derived when absent (module doc).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GateSpec {
    /// Default true; false: every row reaches the estimate (the thesis's estimators).
    pub enabled: bool,
    /// Probability per sample that a quiet sample is refused (default 1e-3).
    pub false_refusal: f64,
    /// Quiet refusals long enough to restart the identification, per hour (default 0.01,
    /// the change detector's false-alarm rate).
    pub false_restart_rate: f64,
    /// Time constant of the learnt quiet level, s (module doc).
    pub level_time: Option<f64>,
    /// A refusal longer than this restarts the identification, s (module doc).
    pub persistence: Option<f64>,
    /// The rows' relative precision below which nothing is refused (module doc).
    pub relative_floor: Option<f64>,
}

impl Default for GateSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            false_refusal: 1e-3,
            false_restart_rate: 0.01,
            level_time: None,
            persistence: None,
            relative_floor: None,
        }
    }
}

impl GateSpec {
    /// The gate of an estimator with `rows` rows per sample and filter bandwidth `lambda_f`
    /// (rad/s) sampled every `period`, its absent fields filled; `None` when disabled. Errors
    /// name `path.gate.field`.
    pub fn resolve(
        &mut self,
        rows: usize,
        lambda_f: f64,
        period: f64,
        path: &str,
    ) -> Result<Option<GateConfig>, ControlError> {
        let tau_c = (2.0 / lambda_f).max(period);
        let n = 2.0 / (rows.max(1) as f64 * LEVEL_ACCURACY * LEVEL_ACCURACY);
        let level_time = *self.level_time.get_or_insert((n * tau_c).max(tau_c));
        positive(
            &format!("{path}.gate.false_restart_rate"),
            self.false_restart_rate,
        )?;
        let alpha = self.false_refusal;
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(super::build::err(
                format!("{path}.gate.false_refusal"),
                alpha,
                "a probability in (0, 1)",
            ));
        }
        let r = self.false_restart_rate / 3600.0 * tau_c;
        let k = if r < 1.0 {
            (r.ln() / alpha.ln()).ceil().max(1.0)
        } else {
            1.0
        };
        let persistence = *self.persistence.get_or_insert(k * tau_c);
        let wh = super::sampling_bandwidth(period) * period;
        let relative_floor = *self.relative_floor.get_or_insert(wh * wh / 12.0);
        positive(&format!("{path}.gate.level_time"), level_time)?;
        positive(&format!("{path}.gate.persistence"), persistence)?;
        let cfg = GateConfig {
            false_refusal: self.false_refusal,
            level_time,
            persistence,
            correlation_time: tau_c,
            relative_floor,
        };
        cfg.check().map_err(|e| super::build::rooted(e, path))?;
        Ok(self.enabled.then_some(cfg))
    }
}
