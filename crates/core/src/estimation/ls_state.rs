//! The evolving state every least-squares estimator shares: the estimate, the values it
//! resets to, the gain, the last prediction error and the bound counter; and the one-sample
//! step (prediction error, least-squares update, bounds).

use nalgebra::DMatrix;

use super::{Bounds, LeastSquares};

#[derive(Clone, Debug)]
pub(crate) struct LsState {
    pub theta: Vec<f64>,
    /// The initial estimate ([`LsState::reset`] returns to it).
    pub theta0: Vec<f64>,
    /// What the bounds reset to (the estimate this identification started from).
    pub reset_to: Vec<f64>,
    pub ls: LeastSquares,
    pub last_error: f64,
    pub bound_actions: u64,
}

impl LsState {
    pub fn new(ls: LeastSquares, theta: Vec<f64>) -> Self {
        Self {
            theta0: theta.clone(),
            reset_to: theta.clone(),
            theta,
            ls,
            last_error: 0.0,
            bound_actions: 0,
        }
    }

    /// One sample of rows `w` (the first `y.len()` rows) and targets `y` over a period `h`.
    pub fn step(&mut self, w: &DMatrix<f64>, y: &[f64], h: f64, bounds: &Bounds) {
        if self.ls.update(w, y, h, &mut self.theta) {
            self.bound_actions += bounds.enforce(&mut self.theta, &self.reset_to) as u64;
        }
        self.last_error = self.ls.innovation();
    }

    pub fn set_estimate(&mut self, theta: &[f64]) {
        self.theta.copy_from_slice(theta);
        self.reset_to.copy_from_slice(theta);
    }

    /// Back to the initial estimate and gain.
    pub fn reset(&mut self) {
        self.ls.restart();
        self.theta.copy_from_slice(&self.theta0);
        self.reset_to.copy_from_slice(&self.theta0);
        self.last_error = 0.0;
        self.bound_actions = 0;
    }
}

/// The [`super::Estimator`] methods that only read or set the shared state (`self.st`,
/// `self.par`).
macro_rules! ls_estimator_accessors {
    () => {
        fn estimate(&self) -> &[f64] {
            &self.st.theta
        }
        fn set_estimate(&mut self, theta: &[f64]) {
            self.st.set_estimate(theta);
        }
        fn parameterization(&self) -> &Parameterization {
            &self.par
        }
        fn gain_norm(&self) -> f64 {
            self.st.ls.norm()
        }
        fn gain(&self) -> &nalgebra::DMatrix<f64> {
            self.st.ls.gamma()
        }
        fn covariance_time(&self) -> f64 {
            (2.0 / self.cfg.filter_bandwidth).max(self.cfg.period)
        }
        fn forgetting_rate(&self) -> f64 {
            self.st.ls.forgetting_rate()
        }
        fn prediction_error(&self) -> f64 {
            self.st.last_error
        }
        fn prediction_error_rows(&self) -> &[f64] {
            self.st.ls.innovation_rows()
        }
        fn bound_actions(&self) -> u64 {
            self.st.bound_actions
        }
    };
}
pub(crate) use ls_estimator_accessors;
