//! The plant's implicit step: semi-implicit Euler with the joints' viscous damping and
//! Coulomb friction taken at the end of the step (docs/PLANT.md).
//!
//! Over a step of size `h` from `(q, v)` with the torque `tau` held, the mass matrix `M(q)`
//! (armature included) and the bias `c = C(q, v) v + g(q)` are frozen at the start, and the
//! dissipative forces are evaluated at the new velocity `w`:
//!
//! ```text
//!     M (w - v) = h (tau - c - D w + f),      f_i ∈ -Fc_i ∂|w_i|,
//!     q' = q + h w.
//! ```
//!
//! In two stages: the linear damping gives `(M + h D) (v* - v) = h (tau - c - D v)` (MuJoCo's
//! `implicitfast` and Euler-with-damping step, exactly), and the Coulomb friction is then the
//! friction-loss problem `(M + h D) (w - v*) = h f` of [`super::friction_loss`], solved in the
//! same metric. `M + h D` is positive definite for any inertia and any damping, and the
//! velocity update is a contraction of the dissipative part (its eigenvalues for `D` alone are
//! `1 / (1 + h lambda)`), so the step is stable for light links with stiff damping; a stuck
//! joint's velocity is exactly zero while the torque that would move it stays inside `Fc`.
//! First order (like every time-stepping scheme through stick-slip, where the solution's
//! acceleration jumps); RK4 stays the better choice for smooth, lightly damped plants
//! ([`super::integrator_choice`]). Nothing allocates in [`ImplicitEuler::step`].

use nalgebra::DMatrix;

use super::friction_loss::{FrictionLoss, SolveStats};
use crate::dynamics::crba::{crba, CrbaWs};
use crate::dynamics::rnea::{rnea, RneaWs};
use crate::dynamics::DynError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::model::Model;

/// What the last step did, for diagnostics and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Work of the Coulomb friction impulse `h f = (M + h D) (w - v*)` on the new velocity,
    /// `h f . w` (J; `-h sum Fc_i |w_i| <= 0` at the solution).
    pub friction_work: f64,
    /// Work of the viscous damping on the new velocity, `-h w^T D w` (J; `<= 0`).
    pub damping_work: f64,
    /// The friction-loss solve (zero sweeps when no joint has Coulomb friction).
    pub solve: SolveStats,
}

/// Workspaces of the implicit step for one model.
#[derive(Clone, Debug)]
pub struct ImplicitEuler {
    crba: CrbaWs,
    rnea: RneaWs,
    /// `M + h D`.
    a: DMatrix<f64>,
    /// Its Cholesky factor.
    factor: DMatrix<f64>,
    bias: Vec<f64>,
    zero: Vec<f64>,
    vstar: Vec<f64>,
    w: Vec<f64>,
    bound: Vec<f64>,
    friction: FrictionLoss,
    report: StepReport,
}

impl ImplicitEuler {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            crba: CrbaWs::new(model),
            rnea: RneaWs::new(model),
            a: DMatrix::zeros(n, n),
            factor: DMatrix::zeros(n, n),
            bias: vec![0.0; n],
            zero: vec![0.0; n],
            vstar: vec![0.0; n],
            w: vec![0.0; n],
            bound: vec![0.0; n],
            friction: FrictionLoss::new(n),
            report: StepReport::default(),
        }
    }

    /// What the last [`ImplicitEuler::step`] did.
    pub fn report(&self) -> StepReport {
        self.report
    }

    /// One step of size `h` of the state `x = [q; qd]` in place, under the joint torque `tau`
    /// held over the step, with the model's friction (read at every step, so friction events
    /// apply at once).
    pub fn step(
        &mut self,
        model: &Model,
        tau: &[f64],
        x: &mut [f64],
        h: f64,
    ) -> Result<(), DynError> {
        let n = model.dof();
        if self.w.len() != n {
            return Err(DynError::Workspace {
                got: self.w.len(),
                expected: n,
            });
        }
        crate::dynamics::check_len("tau", tau, n)?;
        if x.len() != 2 * n {
            return Err(DynError::Dimension {
                what: "plant state [q; qd]",
                got: x.len().to_string(),
                expected: (2 * n).to_string(),
            });
        }
        let (q, v) = x.split_at_mut(n);
        crba(model, &mut self.crba, q, &mut self.a)?;
        rnea(model, &mut self.rnea, q, v, &self.zero, &mut self.bias)?;
        let joints = model.joints();
        let mut coulomb = false;
        for i in 0..n {
            let f = joints[i].friction;
            self.a[(i, i)] += h * f.viscous;
            self.bound[i] = h * f.coulomb;
            coulomb |= f.coulomb > 0.0;
            self.vstar[i] = h * (tau[i] - self.bias[i] - f.viscous * v[i]);
        }
        self.factor.copy_from(&self.a);
        if let Err(j) = cholesky_in_place(&mut self.factor, 0.0) {
            return Err(DynError::Singular {
                what: "implicit step: M + h D",
                joint: joints[j].name.clone(),
                value: self.factor[(j, j)],
            });
        }
        cholesky_solve_in_place(&self.factor, &mut self.vstar);
        for i in 0..n {
            self.vstar[i] += v[i];
        }
        self.report.solve = if coulomb {
            self.friction
                .solve(&self.a, &self.vstar, &self.bound, &mut self.w)
        } else {
            self.w.copy_from_slice(&self.vstar);
            SolveStats {
                sweeps: 0,
                exact: true,
            }
        };
        // Work of the friction impulse p = (M + h D) (w - v*) on w (zero without friction).
        let (mut friction_work, mut damping_work) = (0.0, 0.0);
        if coulomb {
            // The joints with friction (the others' impulses are zero to rounding).
            for i in (0..n).filter(|&i| self.bound[i] > 0.0) {
                let mut p = 0.0;
                for j in 0..n {
                    p += self.a[(i, j)] * (self.w[j] - self.vstar[j]);
                }
                friction_work += p * self.w[i];
            }
        }
        for i in 0..n {
            let w = self.w[i];
            damping_work -= h * joints[i].friction.viscous * w * w;
            v[i] = w;
            q[i] += h * w;
        }
        self.report.friction_work = friction_work;
        self.report.damping_work = damping_work;
        Ok(())
    }
}
