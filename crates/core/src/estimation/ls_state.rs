//! The evolving state every least-squares estimator shares: the estimate, the values it
//! resets to, the gain, the last prediction error and the bound counter; and the one-sample
//! step (prediction error, least-squares update, bounds).

use nalgebra::DMatrix;

use super::held::HeldEstimates;
use super::{Bounds, LeastSquares, Parameterization, Verdict};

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
    /// Times the reported payload estimate was projected onto the consistent payloads.
    pub consistency_projections: u64,
    /// The estimate reported ([`super::Estimator::consistent_estimate`]): `theta`, a payload's
    /// projected onto the physically consistent payloads. The least squares go on
    /// unconstrained in `theta`, and the supervisor's statistics read it: projecting the
    /// state every sample fought the data at the set's boundary (measured: the Panda's
    /// identification after its drop, truth 0 kg, never settled for the switch-back), and a
    /// payload near zero mass projects discontinuously (the xArm7's first hand-over came at
    /// 5.86 s instead of 2.09 s on the projected estimate's movement).
    pub view: Vec<f64>,
    held: HeldEstimates,
}

impl LsState {
    pub fn new(ls: LeastSquares, theta: Vec<f64>) -> Self {
        let p = theta.len();
        Self {
            held: HeldEstimates::new(p),
            view: theta.clone(),
            theta0: theta.clone(),
            reset_to: theta.clone(),
            theta,
            ls,
            last_error: 0.0,
            bound_actions: 0,
            consistency_projections: 0,
        }
    }

    /// One sample of rows `w` (the first `y.len()` rows) and targets `y` over a period `h`:
    /// the update, the bounds, then the reported estimate (`view`, `par`'s payload
    /// projection). Returns whether the innovation gate asks for a new
    /// identification (a persistent refusal: the caller restarts).
    pub fn step(
        &mut self,
        w: &DMatrix<f64>,
        y: &[f64],
        h: f64,
        bounds: &Bounds,
        par: &Parameterization,
    ) -> bool {
        if self.held.active() && self.held.restore(w, y, h, &mut self.theta, &mut self.ls) {
            self.last_error = self.ls.innovation();
            self.reset_to.copy_from_slice(&self.theta);
            self.refresh_view(par);
            return false;
        }
        if self.ls.update(w, y, h, &mut self.theta) {
            self.bound_actions += bounds.enforce(&mut self.theta, &self.reset_to) as u64;
            self.refresh_view(par);
        }
        self.last_error = self.ls.innovation();
        if self.ls.gate_armed() {
            // The new identification is established: the held estimate is let go.
            self.held.release();
        }
        self.ls.verdict() == Verdict::Restart
    }

    /// A new identification: the gain restarts, the estimate is kept; once the gate has its
    /// level the estimate and gain of before are held (module doc of `least_squares::gate`).
    pub fn restart(&mut self) {
        if self.ls.gate_learnt() {
            self.held
                .hold(&self.theta, self.ls.gamma(), self.ls.gate_armed());
        }
        self.ls.restart();
    }

    /// `view` = `theta`, a payload's projected (counted when it acts).
    pub fn refresh_view(&mut self, par: &Parameterization) {
        self.view.copy_from_slice(&self.theta);
        if par.project_payload(&mut self.view) {
            self.consistency_projections += 1;
        }
    }

    /// Sets the estimate (a hand-over); the view is its projection.
    pub fn set_estimate(&mut self, theta: &[f64], par: &Parameterization) {
        self.theta.copy_from_slice(theta);
        self.reset_to.copy_from_slice(theta);
        self.refresh_view(par);
    }

    /// Back to the initial estimate and gain.
    pub fn reset(&mut self) {
        self.ls.reset();
        self.held.release();
        self.theta.copy_from_slice(&self.theta0);
        self.view.copy_from_slice(&self.theta0);
        self.reset_to.copy_from_slice(&self.theta0);
        self.last_error = 0.0;
        self.bound_actions = 0;
        self.consistency_projections = 0;
    }
}

/// The [`super::Estimator`] methods that only read or set the shared state (`self.st`,
/// `self.par`).
macro_rules! ls_estimator_accessors {
    () => {
        fn estimate(&self) -> &[f64] {
            &self.st.theta
        }
        fn consistent_estimate(&self) -> &[f64] {
            &self.st.view
        }
        fn set_estimate(&mut self, theta: &[f64]) {
            self.st.set_estimate(theta, &self.par);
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
        fn consistency_projections(&self) -> u64 {
            self.st.consistency_projections
        }
        fn gate_counters(&self) -> $crate::estimation::GateCounters {
            self.st.ls.gate_counters()
        }
    };
}
pub(crate) use ls_estimator_accessors;
