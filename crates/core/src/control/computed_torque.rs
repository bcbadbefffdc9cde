//! Computed torque, Eqs. 4.20-4.26: `T = H_hat(q) u + V_hat(q, qd) + G_hat(q)` with
//! `u = qdd_d + Kv edot + Kp e`, `Kp = diag(lambda_i^2)`, `Kv = diag(2 lambda_i)`. With an exact
//! model the error obeys `edd + Kv ed + Kp e = 0` (Eq. 4.25), critically damped. The whole law
//! is one Newton-Euler pass on the controller's own model: `T = RNEA_hat(q, qd, u)`, plus the
//! model's own joint friction when it has any (`b qd + c sign(qd_d)`: the viscous part on the
//! measured velocity, which cancels it exactly; the Coulomb part on the reference's, so that
//! the compensation does not chatter where a joint reverses).

use super::{check_gains, ControlError, Controller, Measurement, Reference};
use crate::dynamics::rnea::{rnea, RneaWs};
use crate::model::Model;

/// Gains, fixed at construction.
#[derive(Clone, Debug)]
pub struct ComputedTorqueConfig {
    /// Natural frequencies `lambda_i`, rad/s.
    pub lambda: Vec<f64>,
}

/// Computed-torque controller holding its own (possibly mismatched) model.
pub struct ComputedTorque {
    model: Model,
    ws: RneaWs,
    kp: Vec<f64>,
    kv: Vec<f64>,
    u: Vec<f64>,
}

impl ComputedTorque {
    pub fn new(cfg: ComputedTorqueConfig, model: Model) -> Result<Self, ControlError> {
        let n = model.dof();
        check_gains("lambda", &cfg.lambda, n, false)?;
        let ws = RneaWs::new(&model);
        Ok(Self {
            kp: cfg.lambda.iter().map(|l| l * l).collect(),
            kv: cfg.lambda.iter().map(|l| 2.0 * l).collect(),
            model,
            ws,
            u: vec![0.0; n],
        })
    }
    /// The controller's model (its parameters are what it believes).
    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &str {
        "computed-torque"
    }
    fn step(
        &mut self,
        _t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        super::check_step(self.u.len(), y, r, tau)?;
        for i in 0..self.u.len() {
            self.u[i] =
                r.qdd[i] + self.kv[i] * (r.qd[i] - y.qd[i]) + self.kp[i] * (r.q[i] - y.q[i]);
        }
        rnea(&self.model, &mut self.ws, y.q, y.qd, &self.u, tau)?;
        self.model
            .add_friction_compensation(Some(y.qd), Some(r.qd), tau);
        Ok(())
    }
    fn reset(&mut self) {}
}
