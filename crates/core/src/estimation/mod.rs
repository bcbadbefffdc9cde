//! On-line estimators of the PD mode (Chapter 5) and what they share with the adaptive laws:
//! the parameterization (which parameters, their base combinations, the friction columns, the
//! units, the estimate's view), the least-squares gain with forgetting, and the bounds.
//!
//! - [`EnergyLs`]: the thesis's estimator, one scalar power equation per sample
//!   (Eqs. 5.1-5.22, 5.36-5.38).
//! - [`TorqueLs`]: the filtered torque-regressor estimator, `n` equations per sample.
//!
//! Both are driven by the caller: each control period, [`Estimator::update`] with the
//! measurement and the torque applied over the period that just ended. Nothing allocates.

mod bounds;
pub mod consistency;
mod energy_ls;
mod held;
mod least_squares;
mod ls_state;
mod parameterization;
mod payload_report;
mod payload_unknowns;
mod torque_ls;

pub use bounds::{Bounds, BoundsMode};
pub use energy_ls::{EnergyDiscretisation, EnergyLs};
pub use least_squares::{
    Forgetting, GateConfig, GateCounters, LeastSquares, LsGainConfig, Verdict,
};
pub(crate) use parameterization::estimate_accessors;
pub use parameterization::{
    parameter_unit, FrictionChoice, FrictionColumns, Parameterization, Unknowns,
};
pub use payload_report::{payload_report, PayloadReport};
pub use payload_unknowns::{PayloadConsistency, PayloadKind, PayloadUnknowns};
pub use torque_ls::TorqueLs;

use crate::signals::{ControlError, Measurement};

/// Configuration shared by the estimators, fixed at construction.
#[derive(Clone, Debug)]
pub struct EstimatorConfig {
    /// Bandwidth `lambda_f` of the first-order filter `1 / (s + lambda_f)`, rad/s.
    pub filter_bandwidth: f64,
    pub gain: LsGainConfig,
    /// Sample period, s.
    pub period: f64,
    pub bounds: Bounds,
    /// The innovation gate on the rows (docs/FAULTS.md); `None`: every row is taken, as in
    /// the thesis.
    pub gate: Option<GateConfig>,
}

impl EstimatorConfig {
    pub(crate) fn check(&self, p: usize) -> Result<(), ControlError> {
        let pos = |field: &str, v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::Config {
                    field: field.into(),
                    value: v.to_string(),
                    expected: what.into(),
                })
            }
        };
        pos("filter_hz", self.filter_bandwidth, "a filter bandwidth > 0")?;
        pos("period", self.period, "> 0 s")?;
        if self.bounds.lower.len() != p {
            return Err(ControlError::Config {
                field: "bounds".into(),
                value: format!("{} entries", self.bounds.lower.len()),
                expected: format!("{p} (one per estimated parameter)"),
            });
        }
        Ok(())
    }
}

/// An on-line parameter estimator.
pub trait Estimator: Send + Sync {
    fn name(&self) -> &str;
    /// One sample: the measurement at this instant and the torque applied over the control
    /// period that just ended. No allocation.
    fn update(&mut self, y: &Measurement, tau_applied: &[f64]) -> Result<(), ControlError>;
    /// `theta`: base parameters, then friction coefficients (see
    /// [`Parameterization::names`]).
    fn estimate(&self) -> &[f64];
    /// The estimate as reported and applied: [`Estimator::estimate`], a payload's projected
    /// onto the physically consistent payloads (docs/FAULTS.md). `estimate` itself is the
    /// least-squares solution, which the statistics of a supervisor read.
    fn consistent_estimate(&self) -> &[f64] {
        self.estimate()
    }
    /// Sets the estimate (hand-over from another controller); it becomes the reset value of
    /// the bounds.
    fn set_estimate(&mut self, theta: &[f64]);
    fn parameterization(&self) -> &Parameterization;
    /// `||Gamma||_F`.
    fn gain_norm(&self) -> f64;
    /// The least-squares gain `Gamma = (int W^T W dt)^-1` (with its prior and forgetting):
    /// with the prediction error's variance `sigma^2`, `sigma^2 tau_c Gamma` approximates the
    /// covariance of the estimate, `tau_c` its [`Estimator::covariance_time`].
    fn gain(&self) -> &nalgebra::DMatrix<f64>;
    /// `tau_c`, s: the integral of the prediction error's autocorrelation over its variance.
    /// A residual `e(t)` with `int e e^T` correlated over `tau_c` gives the continuous
    /// least-squares estimate the covariance `sigma^2 tau_c Gamma`; a first-order filter of
    /// bandwidth `lambda_f` correlates a broadband residual over `2 / lambda_f` (white
    /// samples: one period).
    fn covariance_time(&self) -> f64;
    /// Forgetting rate of the last update, 1/s.
    fn forgetting_rate(&self) -> f64;
    /// Last prediction error `W theta - y` (before the update), per row, root mean square.
    fn prediction_error(&self) -> f64;
    /// Last prediction error `W theta - y` per row (one per joint for the torque estimator,
    /// one for the energy estimator); empty when the estimator has no rows.
    fn prediction_error_rows(&self) -> &[f64] {
        &[]
    }
    /// The last sample's rows `(W, y)` (`W theta` predicts `y`), when the estimator has a
    /// regression form; a change detector evaluates them against a reference estimate.
    fn rows(&self) -> Option<(&nalgebra::DMatrix<f64>, &[f64])> {
        None
    }
    /// How many times the bounds acted so far.
    fn bound_actions(&self) -> u64;
    /// How many times a payload estimate was projected onto the physically consistent
    /// payloads so far.
    fn consistency_projections(&self) -> u64 {
        0
    }
    /// The innovation gate's counts (refused samples, restarts).
    fn gate_counters(&self) -> GateCounters {
        GateCounters::default()
    }
    /// Forgets the data (filters, gain) but keeps the estimate: a new identification.
    fn restart(&mut self);
    /// Samples were missed or refused since the last update: the next update starts new
    /// increments (no row spans the gap); the filters' sums, the gain and the estimate are
    /// kept (each row is an equation of its own, so leaving one out keeps them consistent).
    fn gap(&mut self);
    /// Back to the initial estimate and gain.
    fn reset(&mut self);
}

/// Checks an estimator sample's slices against its `n` joints: the measurement's `q`, `qd`
/// (and `qdd` when given) and the applied torque. Allocates nothing, also when it fails.
pub(crate) fn check_sample(n: usize, y: &Measurement, tau: &[f64]) -> Result<(), ControlError> {
    crate::signals::check_lengths(
        n,
        &[
            ("measurement.q", Some(y.q)),
            ("measurement.qd", Some(y.qd)),
            ("measurement.qdd", y.qdd),
            ("tau_applied", Some(tau)),
        ],
    )
}

/// Whether every value of an estimator's sample is finite. A sample that is not is left out
/// (the estimator's update pauses and the next sample starts new increments, as after
/// [`Estimator::gap`]): one bad sample must not reach the estimate.
pub(crate) fn finite_sample(y: &Measurement, tau: &[f64]) -> bool {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    finite(y.q) && finite(y.qd) && y.qdd.is_none_or(finite) && finite(tau)
}

/// `sign(x)` with `sign(0) = 0` (Coulomb friction columns).
pub(crate) use crate::model::sign;

/// Exact discretisation of the filter `1 / (s + lambda)` over a period `h`: `a = exp(-lambda h)`.
pub(crate) fn filter_pole(lambda: f64, h: f64) -> f64 {
    (-lambda * h).exp()
}
