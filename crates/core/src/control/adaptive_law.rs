//! What the supervisor needs from an adaptive law beyond [`Controller`]: the hand-over of
//! estimates, a gain scale for the identification phase, and the structure of the law's
//! Lyapunov function (for the switch-back criterion).

use super::Controller;

/// The structure of an adaptive law's error dynamics and Lyapunov function.
#[derive(Clone, Copy, Debug)]
pub enum LawStructure<'a> {
    /// Slotine-Li family: `s = qd - qd_r`, `qd_r = qd_d + Lambda e`,
    /// `H sdot + C s + K_D s = Y theta_tilde + d`, Lyapunov function
    /// `V = 1/2 s^T H s + 1/2 theta_tilde^T Gamma^-1 theta_tilde`.
    Sliding {
        lambda: &'a [f64],
        kd: &'a [f64],
        gamma: &'a [f64],
    },
    /// Computed-torque family (thesis law, Craig-Hsu-Sastry):
    /// `edd + 2 Lambda edot + Lambda^2 e = H_hat^-1 (K theta_tilde + d)`.
    ComputedTorque { lambda: &'a [f64], gamma: &'a [f64] },
}

/// An adaptive controller the supervisor can hold.
pub trait AdaptiveLaw: Controller {
    /// The current estimate (the [`Controller::estimate`] of an adaptive law is never `None`).
    fn theta(&self) -> &[f64];
    /// Starts again from `theta`: filters, least-squares gains and rate counters back to
    /// their initial state; the counters of guard and bound actions are kept.
    fn restart_from(&mut self, theta: &[f64]);
    /// Multiplies the adaptation gain (1 = as configured; the identification phase uses more).
    fn set_gain_scale(&mut self, scale: f64);
    fn structure(&self) -> LawStructure<'_>;
    /// The law's own prediction error, when it has one (composite adaptation: the filtered
    /// torque rows' innovation, the same quantity as [`crate::estimation::Estimator::prediction_error`]
    /// of the torque estimator).
    fn prediction_error(&self) -> Option<f64> {
        None
    }
    /// The same per row, with the factor that brings the rows to the estimator's scale
    /// (multiply each row by it).
    fn prediction_error_rows(&self) -> Option<(&[f64], f64)> {
        None
    }
    /// The rows `(W, y)` of the law's prediction error, at the estimator's scale (composite
    /// adaptation: the filtered torque rows of its last sample).
    fn prediction_rows(&self) -> Option<(&nalgebra::DMatrix<f64>, &[f64])> {
        None
    }
}
