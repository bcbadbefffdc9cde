//! Adaptive computed torque (Eqs. 4.27-4.29, 4.50-4.77): the thesis's law and
//! Craig-Hsu-Sastry (1987).
//!
//! `T = H_hat(q) u + h_hat(q, qd)`, `u = qdd_d + Kv edot + Kp e`, `e = q_d - q`,
//! `Kp = diag(lambda_i^2)`, `Kv = diag(2 lambda_i)`, with the model evaluated at the current
//! estimate `theta` (see [`Parameterization`]). The error obeys
//! `edd + Kv ed + Kp e = H_hat^-1 K(q, qd, qdd) theta_tilde` (Eq. 4.50), and both laws adapt
//!
//! `d/dt theta = Gamma K^T H_hat^-1 sigma`,
//!
//! differing only in the signal `sigma` (per joint, diagonal gains):
//! - thesis (Eqs. 4.55, 4.77, ERRATA): `sigma = Omega x = 4 lambda^3 P_B e + (P_A + 7 lambda^2
//!   P_B) edot`, `Omega = B^T (A^T P + P A) A` with `P = diag(P_A, P_B)`;
//! - Craig-Hsu-Sastry: `sigma = edot + psi e` with `0 < psi < 2 lambda`, so that
//!   `(s + psi) / (s^2 + 2 lambda s + lambda^2)` is strictly positive real (their proof).
//!
//! The thesis's `sigma` is `d_i (edot + psi_i e)` with `d_i = P_A + 7 lambda^2 P_B > 0` and
//! `psi_i = 4 lambda^3 P_B / d_i < 4 lambda / 7 < 2 lambda`: a Craig-Hsu-Sastry law with a
//! joint-wise scaled gain. So although its own derivation (Section 4.4.6) does not hold,
//! the law inherits CHS's stability proof (measured acceleration, `H_hat` bounded and
//! positive definite).
//!
//! Acceleration `qdd` in `K`: measured (when the sensors provide it) or the filtered
//! derivative of the velocity, `qdd_f = d/dt [lambda_a / (s + lambda_a)] qd`, discretised
//! exactly for a velocity held over the period: `qd_F+ = a qd_F + (1 - a) qd`,
//! `qdd_f = lambda_a (qd - qd_F)`, `a = exp(-lambda_a h)` (Section 4.5).
//!
//! Two rates (Section 6.1.3): the model (`H_hat`, `h_hat`) and the adaptation are refreshed
//! every `adapt_every` servo periods; `u` every period. `H_hat` must stay positive definite:
//! when the Cholesky factorisation of a new `H_hat` fails, the estimate goes back to the last
//! one that gave a positive definite `H_hat` (the guard) and the event is reported.
//!
//! Friction columns (optional): `T += b qd + c sign(qd)` from the estimate, and the
//! corresponding columns of `K`.

mod config;
mod law;
mod step;

pub(crate) use config::check_common;
pub use config::{AccelerationSource, AdaptationSignal, AdaptiveConfig};

use nalgebra::DMatrix;

use super::ControlError;
use crate::dynamics::all_terms::AllTermsWs;
use crate::estimation::Parameterization;
use crate::model::Model;

/// Adaptive computed-torque controller (thesis law or Craig-Hsu-Sastry).
pub struct AdaptiveComputedTorque {
    cfg: AdaptiveConfig,
    par: Parameterization,
    model: Model,
    ws: AllTermsWs,
    kp: Vec<f64>,
    kv: Vec<f64>,
    /// `sigma_i = ce_i e_i + ced_i edot_i`.
    ce: Vec<f64>,
    ced: Vec<f64>,
    h_hat: DMatrix<f64>,
    chol: DMatrix<f64>,
    scratch: DMatrix<f64>,
    factor: DMatrix<f64>,
    have_model: bool,
    bias: Vec<f64>,
    u: Vec<f64>,
    y_full: DMatrix<f64>,
    k_ind: DMatrix<f64>,
    z: Vec<f64>,
    qdd: Vec<f64>,
    qd_f: Vec<f64>,
    filter_started: bool,
    theta: Vec<f64>,
    theta_valid: Vec<f64>,
    theta0: Vec<f64>,
    reset_to: Vec<f64>,
    step_count: u64,
    guard_actions: u64,
    bound_actions: u64,
    consistency_projections: u64,
    /// The first guard action is to be reported (formatted when polled, not in the step).
    guard_event: bool,
    gain_scale: f64,
}

impl AdaptiveComputedTorque {
    /// `model`: the controller's a priori model; its estimated bodies' current parameters are
    /// the initial estimate.
    pub fn new(
        cfg: AdaptiveConfig,
        par: Parameterization,
        model: Model,
    ) -> Result<Self, ControlError> {
        let n = model.dof();
        let p = par.count();
        let (ce, ced) = cfg.check(n, p, par.dof())?;
        let mut theta = vec![0.0; p];
        par.theta_of(&model, &mut theta);
        let r = par.rigid_count();
        let np = model.n_parameters();
        let mut s = Self {
            ws: AllTermsWs::new(&model),
            kp: cfg.lambda.iter().map(|l| l * l).collect(),
            kv: cfg.lambda.iter().map(|l| 2.0 * l).collect(),
            ce,
            ced,
            h_hat: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            scratch: DMatrix::zeros(n, n),
            factor: DMatrix::zeros(n, n),
            have_model: false,
            bias: vec![0.0; n],
            u: vec![0.0; n],
            y_full: DMatrix::zeros(n, np),
            k_ind: DMatrix::zeros(n, r),
            z: vec![0.0; n],
            qdd: vec![0.0; n],
            qd_f: vec![0.0; n],
            filter_started: false,
            theta_valid: theta.clone(),
            theta0: theta.clone(),
            reset_to: theta.clone(),
            theta,
            step_count: 0,
            guard_actions: 0,
            bound_actions: 0,
            consistency_projections: 0,
            guard_event: false,
            gain_scale: 1.0,
            cfg,
            par,
            model,
        };
        s.par.apply(&s.theta, &mut s.model);
        Ok(s)
    }

    pub fn estimate(&self) -> &[f64] {
        &self.theta
    }
    /// Hand-over: start adapting from `theta` (it also becomes the reset value).
    pub fn set_estimate(&mut self, theta: &[f64]) {
        self.load_estimate(theta);
        self.theta_valid.copy_from_slice(theta);
    }
    /// The estimate and what the bounds reset to, into the model; the last valid estimate
    /// (for the guard) is left as it is.
    fn load_estimate(&mut self, theta: &[f64]) {
        self.theta.copy_from_slice(theta);
        self.reset_to.copy_from_slice(theta);
        self.par.apply(&self.theta, &mut self.model);
        self.step_count = 0;
    }
    pub fn guard_actions(&self) -> u64 {
        self.guard_actions
    }
    pub fn bound_actions(&self) -> u64 {
        self.bound_actions
    }
    /// The current estimated inertia matrix.
    pub fn inertia_matrix(&self) -> &DMatrix<f64> {
        &self.h_hat
    }
    pub fn parameterization(&self) -> &Parameterization {
        &self.par
    }
    /// The thesis's per-joint `sigma = ce e + ced edot` coefficients.
    pub fn signal_coefficients(&self) -> (&[f64], &[f64]) {
        (&self.ce, &self.ced)
    }
}
