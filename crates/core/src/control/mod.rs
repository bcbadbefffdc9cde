//! Controllers: one interface, configuration fixed at construction, evolving state explicit.
//!
//! The caller (the simulator, or a user's own loop) drives the steps: each control period it
//! passes a [`Measurement`] and a [`Reference`] and receives the torque. Nothing allocates
//! inside [`Controller::step`].

mod adaptive_computed_torque;
mod adaptive_law;
mod change_detector;
mod computed_torque;
mod event;
mod guard;
mod open_loop;
mod pd;
mod periodic;
mod slotine_li;
mod supervisor;
mod switch_criterion;
mod with_estimator;

/// Re-exported from the parameterisation, where the estimate's names and units live.
pub use crate::estimation::parameter_unit;
pub use adaptive_computed_torque::{
    AccelerationSource, AdaptationSignal, AdaptiveComputedTorque, AdaptiveConfig,
};
pub use adaptive_law::{AdaptiveLaw, LawStructure};
pub use change_detector::{
    normal_upper_quantile, z_for_false_alarm_rate, ChangeDetector, DetectorConfig, Threshold,
};
pub use computed_torque::{ComputedTorque, ComputedTorqueConfig};
pub use event::{ControllerEvent, EventData, PlantChange, SwitchReason};
pub use guard::{GuardConfig, Guarded, Invalid};
pub use open_loop::{OpenLoop, OpenLoopConfig};
pub use pd::{Pd, PdConfig};
pub use periodic::Periodic;
pub use slotine_li::{CompositeConfig, SlotineLi, SlotineLiConfig};
pub use supervisor::{
    DetectionSignal, HandBack, IdentificationPhase, Mode, SafeModeExit, StationarityMeasure,
    Supervisor, SupervisorConfig,
};
pub use switch_criterion::{
    evaluate as evaluate_criterion, CriterionInput, CriterionValue, CriterionWs, SwitchCriterion,
};
pub use with_estimator::WithEstimator;

pub(crate) use crate::signals::AppliedTorque;
pub use crate::signals::{check_gains, check_step, ControlError, Measurement, Reference};

use crate::estimation::Parameterization;

/// Running counts a controller keeps for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerCounters {
    /// Times the positive-definiteness guard of `H_hat` reverted the estimate.
    pub guard_actions: u64,
    /// Estimate components reset or projected by the bounds.
    pub bound_actions: u64,
    /// Estimator updates skipped (innovation not positive definite).
    pub skipped_updates: u64,
    /// Times the consistency projection of a payload estimate acted: when an adaptive law
    /// takes the estimator's estimate over, and on every estimator sample whose reported
    /// estimate it projects.
    pub consistency_projections: u64,
    /// Samples the estimator's innovation gate refused.
    pub refused_samples: u64,
    /// Identifications the gate restarted (a refusal beyond its persistence).
    pub gate_restarts: u64,
    /// Estimates the gate gave back after a restart (the rows fitted them again).
    pub gate_restores: u64,
}

impl ControllerCounters {
    /// Adds an estimator's counts (bounds, consistency projections, the gate's).
    pub fn add_estimator(&mut self, e: &dyn crate::estimation::Estimator) {
        self.bound_actions += e.bound_actions();
        self.consistency_projections += e.consistency_projections();
        let g = e.gate_counters();
        self.refused_samples += g.refusals;
        self.gate_restarts += g.restarts;
        self.gate_restores += g.restores;
    }
}

/// A feedback law `tau = k(t, y, r)` with internal state.
pub trait Controller: Send + Sync {
    /// Short name for logs and plots.
    fn name(&self) -> &str;
    /// One control period: read measurement and reference, write the torque. No allocation.
    ///
    /// The contract: `step` is called once per period `T` (the period the controller was
    /// built for), at `t = t0 + k T`; every integration inside assumes exactly `T`.
    /// [`Periodic`] checks it for a host's loop.
    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError>;
    /// Back to the initial state (integrators, estimates, modes).
    fn reset(&mut self);
    /// The samples since the last step were refused ([`Guarded`]): filters that difference or
    /// integrate successive samples start again at the next step; estimates and gains are
    /// kept. `safe_mode`: the guard's safe mode drove the arm meanwhile, so the controller
    /// resumes from a state it did not steer (the supervisor resumes in its robust PD mode).
    fn sensor_gap(&mut self, _safe_mode: bool) {}
    /// Names and units of the extra columns this controller records (state worth plotting).
    fn view_columns(&self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// Writes the current values of [`Controller::view_columns`] into `out`.
    fn view(&self, _out: &mut [f64]) {}
    /// The parameterization of the estimate, for controllers that estimate parameters.
    fn parameterization(&self) -> Option<&Parameterization> {
        None
    }
    /// The current estimate (see [`Parameterization::names`]).
    fn estimate(&self) -> Option<&[f64]> {
        None
    }
    /// An event that happened in the last step, if any (polled after every step).
    fn poll_event(&mut self) -> Option<ControllerEvent> {
        None
    }
    fn counters(&self) -> ControllerCounters {
        ControllerCounters::default()
    }
}

/// A boxed controller is a controller (so wrappers such as [`Periodic`] take either).
impl<T: Controller + ?Sized> Controller for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        (**self).step(t, y, r, tau)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn sensor_gap(&mut self, safe_mode: bool) {
        (**self).sensor_gap(safe_mode)
    }
    fn view_columns(&self) -> Vec<(String, String)> {
        (**self).view_columns()
    }
    fn view(&self, out: &mut [f64]) {
        (**self).view(out)
    }
    fn parameterization(&self) -> Option<&Parameterization> {
        (**self).parameterization()
    }
    fn estimate(&self) -> Option<&[f64]> {
        (**self).estimate()
    }
    fn poll_event(&mut self) -> Option<ControllerEvent> {
        (**self).poll_event()
    }
    fn counters(&self) -> ControllerCounters {
        (**self).counters()
    }
}
