//! The adaptive computed-torque laws as a supervisor's adaptive mode ([`AdaptiveLaw`]).

use super::AdaptiveComputedTorque;
use crate::control::{AdaptiveLaw, LawStructure};

impl AdaptiveLaw for AdaptiveComputedTorque {
    fn theta(&self) -> &[f64] {
        &self.theta
    }
    /// The handed-over estimate may give an `H_hat` that is not positive definite (a
    /// supervisor's estimator is not constrained to the physical set): the last estimate that
    /// gave a positive definite one is kept for the guard, which then reverts to it and counts
    /// a guard action, instead of failing the run.
    fn restart_from(&mut self, theta: &[f64]) {
        self.load_estimate(theta);
        // A payload estimate starts physically consistent (its projection).
        if self.par.project_payload(&mut self.theta) {
            self.consistency_projections += 1;
            self.reset_to.copy_from_slice(&self.theta);
            self.par.apply(&self.theta, &mut self.model);
        }
        self.filter_started = false;
    }
    fn set_gain_scale(&mut self, scale: f64) {
        self.gain_scale = scale;
    }
    fn structure(&self) -> LawStructure<'_> {
        LawStructure::ComputedTorque {
            lambda: &self.cfg.lambda,
            gamma: &self.cfg.gamma,
        }
    }
}
