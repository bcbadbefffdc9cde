//! The plant: a model with its own true parameters and friction, driven by the held torque
//! (applied + disturbance). State `x = [q; qd]`; `xdot = [qd; ABA(q, qd, tau - f(qd))]`,
//! i.e. `M qdd + C qd + g + f(qd) = tau + d` (Eq. 4.19 with `D = -d`). [`aba`] runs the
//! generated kernel of the model's structure when it has one (the thesis arm's is 6 times
//! faster than the generic recursion, BENCHMARKS.md), unless the model's
//! [`set_generated_kernels`](Model::set_generated_kernels) turned that off.

use crate::dynamics::aba::{aba, AbaWs};
use crate::dynamics::DynError;
use crate::model::Model;
use crate::sim::integrator::Rhs;

/// The simulated arm.
pub struct Plant {
    pub model: Model,
    ws: AbaWs,
    /// Torque held over the current control period (applied + disturbance), N m.
    pub tau: Vec<f64>,
    fric: Vec<f64>,
    input: Vec<f64>,
}

impl Plant {
    pub fn new(model: Model) -> Self {
        let n = model.dof();
        let ws = AbaWs::new(&model);
        Self {
            model,
            ws,
            tau: vec![0.0; n],
            fric: vec![0.0; n],
            input: vec![0.0; n],
        }
    }
    pub fn dof(&self) -> usize {
        self.model.dof()
    }
    /// Joint accelerations at state `(q, qd)` under the held torque.
    pub fn acceleration(&mut self, q: &[f64], qd: &[f64], qdd: &mut [f64]) -> Result<(), DynError> {
        self.prepare_input(qd, None);
        aba(&self.model, &mut self.ws, q, qd, &self.input, qdd)
    }
    /// `input = tau - f(qd)` (no friction pass for a frictionless model), and `qd` copied
    /// into `copy` in the same pass (a bare copy of a few numbers would be a `memcpy` call).
    #[inline(always)]
    fn prepare_input(&mut self, qd: &[f64], mut copy: Option<&mut [f64]>) {
        let frictionless = self.model.frictionless();
        if !frictionless {
            self.model.friction_torque(qd, &mut self.fric);
        }
        for i in 0..qd.len() {
            if let Some(c) = copy.as_deref_mut() {
                c[i] = qd[i];
            }
            self.input[i] = if frictionless {
                self.tau[i]
            } else {
                self.tau[i] - self.fric[i]
            };
        }
    }
}

impl Rhs for Plant {
    type Error = DynError;
    /// `dx = [qd; qdd]`.
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), DynError> {
        let n = self.dof();
        let (q, qd) = x.split_at(n);
        let (dq, dqd) = dx.split_at_mut(n);
        self.prepare_input(qd, Some(dq));
        aba(&self.model, &mut self.ws, q, qd, &self.input, dqd)
    }
}
