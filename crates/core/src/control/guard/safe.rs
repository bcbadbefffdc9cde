//! The safe mode's torque: damping with gravity compensation from the last valid estimate,
//! within the torque limits (docs/FAULTS.md): `tau = g_hat(q_bar) - s H_hat(q_bar) kappa
//! qd_bar`, the damping in the inertia metric (every joint's velocity decays at the rate
//! `kappa` whatever the coupling; per-joint gains on a coupled arm can make the sampled loop
//! unstable), scaled by the largest `s <= 1` that keeps every joint within its torque limit
//! (a uniform scale keeps the damping's power `-s kappa qd^T H qd` negative, which clipping
//! each joint would not).
//!
//! `q_bar`, `qd_bar` are the measurement on the joints whose sample is valid and, on the
//! others, the state predicted from the last valid sample by the controller's model under the
//! torque the guard applied (`qdd = ABA(q_bar, qd_bar, tau)`, semi-implicit Euler each
//! period): without the sensors the arm is still damped on the velocity it is predicted to
//! have, not left to coast on gravity compensation alone.

use crate::control::Controller;
use nalgebra::DMatrix;

use crate::dynamics::aba::{aba, AbaWs};
use crate::dynamics::crba::{crba, CrbaWs};
use crate::dynamics::rnea::{gravity_torque, RneaWs};
use crate::dynamics::DynError;
use crate::model::Model;

/// The safe mode's model (the controller's a priori model with its estimate at the fault),
/// the predicted state and buffers.
pub(super) struct SafeTorque {
    model: Model,
    ws: RneaWs,
    aba: AbaWs,
    crba: CrbaWs,
    h: DMatrix<f64>,
    /// `kappa`, 1/s.
    rate: f64,
    limit: Vec<f64>,
    damp: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    g: Vec<f64>,
}

impl SafeTorque {
    pub(super) fn new(model: Model, rate: f64, limit: Vec<f64>) -> Self {
        let n = model.dof();
        Self {
            ws: RneaWs::new(&model),
            aba: AbaWs::new(&model),
            crba: CrbaWs::new(&model),
            h: DMatrix::zeros(n, n),
            model,
            rate,
            limit,
            damp: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            g: vec![0.0; n],
        }
    }

    /// Takes the inner controller's current estimate into the model (no allocation).
    pub(super) fn take_estimate(&mut self, inner: &dyn Controller) {
        if let (Some(par), Some(theta)) = (inner.parameterization(), inner.estimate()) {
            if theta.len() == par.count() && theta.iter().all(|x| x.is_finite()) {
                par.apply(theta, &mut self.model);
            }
        }
    }

    /// One period: the valid joints take the measurement, the others advance under the
    /// torque `tau` applied over the period that ended.
    pub(super) fn advance(
        &mut self,
        period: f64,
        q: &[f64],
        qd: &[f64],
        ok: &[bool],
        tau: &[f64],
    ) -> Result<(), DynError> {
        if ok.iter().all(|&o| o) {
            self.q.copy_from_slice(q);
            self.qd.copy_from_slice(qd);
            return Ok(());
        }
        aba(
            &self.model,
            &mut self.aba,
            &self.q,
            &self.qd,
            tau,
            &mut self.qdd,
        )?;
        for j in 0..self.q.len() {
            if ok[j] {
                self.q[j] = q[j];
                self.qd[j] = qd[j];
            } else if self.qdd[j].is_finite() {
                self.qd[j] += period * self.qdd[j];
                self.q[j] += period * self.qd[j];
            }
        }
        Ok(())
    }

    /// The torque at the current state (see [`SafeTorque::advance`]).
    pub(super) fn torque(&mut self, tau: &mut [f64]) -> Result<(), DynError> {
        let n = self.q.len();
        gravity_torque(&self.model, &mut self.ws, &self.q, &mut self.g)?;
        crba(&self.model, &mut self.crba, &self.q, &mut self.h)?;
        for i in 0..n {
            self.damp[i] = -self.rate * (0..n).map(|j| self.h[(i, j)] * self.qd[j]).sum::<f64>();
        }
        // The largest s <= 1 with |g_j + s d_j| <= limit_j on every joint (gravity alone
        // beyond a limit is clipped).
        let mut s: f64 = 1.0;
        for j in 0..n {
            let (g, d, l) = (self.g[j], self.damp[j], self.limit[j]);
            if d != 0.0 && l.is_finite() {
                let room = if d > 0.0 { l - g } else { l + g };
                s = s.min((room / d.abs()).max(0.0));
            }
        }
        for j in 0..n {
            let t = self.g[j] + s * self.damp[j];
            tau[j] = if t.is_finite() {
                t.clamp(-self.limit[j], self.limit[j])
            } else {
                0.0
            };
        }
        Ok(())
    }
}
