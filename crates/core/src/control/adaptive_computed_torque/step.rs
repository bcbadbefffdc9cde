//! One servo period of the adaptive computed-torque laws: the model refresh with the guard on
//! `H_hat`, the torque, and the adaptation every `adapt_every` periods.

use super::{AccelerationSource, AdaptationSignal, AdaptiveComputedTorque};
use crate::control::{
    Controller, ControllerCounters, ControllerEvent, EventData, Measurement, Reference,
};
use crate::dynamics::all_terms::{all_terms, nonlinear_effects_at_poses, Terms};
use crate::estimation::{estimate_accessors, sign};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::signals::ControlError;

impl AdaptiveComputedTorque {
    /// Refreshes `H_hat` (with the guard) and `h_hat` at `(q, qd)`.
    ///
    /// Guard: when the new `H_hat` is not positive definite, the estimate goes back to the
    /// last one that gave a positive definite `H_hat`; if that one fails too at this
    /// configuration, the last positive definite `H_hat` (and its factor) is kept for this
    /// period. Each action is counted; the first is reported as an event.
    fn refresh_model(&mut self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), ControlError> {
        self.par.apply(&self.theta, &mut self.model);
        // H_hat and the regressor K(q, qd, qdd) of the estimated bodies, sharing the joint
        // transforms; K does not depend on the estimate.
        all_terms(
            &self.model,
            &mut self.ws,
            q,
            qd,
            Terms {
                mass_matrix: Some(&mut self.scratch),
                nonlinear: None,
                regressor: Some((qdd, self.par.body_mask(), &mut self.y_full)),
            },
        )?;
        self.par.independent_columns(&self.y_full, &mut self.k_ind);
        self.factor.copy_from(&self.scratch);
        let mut ok = cholesky_in_place(&mut self.factor, 1e-12).is_ok();
        if ok {
            self.theta_valid.copy_from_slice(&self.theta);
        } else {
            self.guard_actions += 1;
            if self.guard_actions == 1 {
                self.guard_event = true;
            }
            self.theta.copy_from_slice(&self.theta_valid);
            self.par.apply(&self.theta, &mut self.model);
            all_terms(
                &self.model,
                &mut self.ws,
                q,
                qd,
                Terms {
                    mass_matrix: Some(&mut self.scratch),
                    nonlinear: None,
                    regressor: None,
                },
            )?;
            self.factor.copy_from(&self.scratch);
            ok = cholesky_in_place(&mut self.factor, 1e-12).is_ok();
        }
        if ok {
            self.h_hat.copy_from(&self.scratch);
            self.chol.copy_from(&self.factor);
        } else if !self.have_model {
            return Err(ControlError::NotPositiveDefinite {
                what:
                    "the estimated inertia matrix H_hat at the first step (no valid model to keep)",
            });
        }
        self.have_model = true;
        nonlinear_effects_at_poses(&self.model, &mut self.ws, qd, &mut self.bias)?;
        Ok(())
    }

    /// The estimated friction on the measured velocity; where it is not estimated, the
    /// model's own as computed torque compensates it (`b qd + c sign(qd_d)`).
    fn friction_torque(&self, qd: &[f64], qd_d: &[f64], tau: &mut [f64]) {
        let n = qd.len();
        let fr = self.par.friction();
        self.model.add_friction_compensation(
            (!fr.viscous).then_some(qd),
            (!fr.coulomb).then_some(qd_d),
            tau,
        );
        let mut k = self.par.rigid_count();
        if fr.viscous {
            for i in 0..n {
                tau[i] += self.theta[k] * qd[i];
                k += 1;
            }
        }
        if fr.coulomb {
            for i in 0..n {
                tau[i] += self.theta[k] * sign(qd[i]);
                k += 1;
            }
        }
    }
}

impl Controller for AdaptiveComputedTorque {
    fn name(&self) -> &str {
        match self.cfg.signal {
            AdaptationSignal::Thesis { .. } => "adaptive-thesis",
            AdaptationSignal::CraigHsuSastry { .. } => "craig-hsu-sastry",
        }
    }

    fn step(
        &mut self,
        _t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        crate::control::check_step(self.u.len(), y, r, tau)?;
        let n = self.u.len();
        // Velocity filter for the acceleration estimate runs every servo period.
        if let AccelerationSource::Filtered { bandwidth } = self.cfg.acceleration {
            if !self.filter_started {
                self.qd_f.copy_from_slice(y.qd);
                self.filter_started = true;
            }
            let a = (-bandwidth * self.cfg.period).exp();
            for i in 0..n {
                self.qd_f[i] = a * self.qd_f[i] + (1.0 - a) * y.qd[i];
                self.qdd[i] = bandwidth * (y.qd[i] - self.qd_f[i]);
            }
        }
        let slow = self.step_count.is_multiple_of(self.cfg.adapt_every as u64);
        self.step_count += 1;
        if slow {
            // The acceleration in K: measured, or the filtered estimate already in self.qdd.
            if self.cfg.acceleration == AccelerationSource::Measured {
                // No allocation on this error path either: the missing slice has 0 entries.
                let m = y.qdd.ok_or(ControlError::Length {
                    what: "measurement.qdd (acceleration = \"measured\")",
                    len: 0,
                    expected: n,
                })?;
                self.qdd.copy_from_slice(m);
            }
            let qdd = std::mem::take(&mut self.qdd);
            let r0 = self.refresh_model(y.q, y.qd, &qdd);
            self.qdd = qdd;
            r0?;
        }
        for i in 0..n {
            self.u[i] =
                r.qdd[i] + self.kv[i] * (r.qd[i] - y.qd[i]) + self.kp[i] * (r.q[i] - y.q[i]);
        }
        for i in 0..n {
            let mut s = self.bias[i];
            for j in 0..n {
                s += self.h_hat[(i, j)] * self.u[j];
            }
            tau[i] = s;
        }
        self.friction_torque(y.qd, r.qd, tau);
        if !slow {
            return Ok(());
        }
        // Adaptation: theta += h_a Gamma K^T H_hat^-1 sigma.
        for i in 0..n {
            self.z[i] = self.ce[i] * (r.q[i] - y.q[i]) + self.ced[i] * (r.qd[i] - y.qd[i]);
        }
        cholesky_solve_in_place(&self.chol, &mut self.z);
        let ha = self.gain_scale * self.cfg.period * self.cfg.adapt_every as f64;
        let rr = self.par.rigid_count();
        for k in 0..rr {
            let mut s = 0.0;
            for i in 0..n {
                s += self.k_ind[(i, k)] * self.z[i];
            }
            self.theta[k] += ha * self.cfg.gamma[k] * s;
        }
        let fr = self.par.friction();
        let mut k = rr;
        if fr.viscous {
            for i in 0..n {
                self.theta[k] += ha * self.cfg.gamma[k] * y.qd[i] * self.z[i];
                k += 1;
            }
        }
        if fr.coulomb {
            for i in 0..n {
                self.theta[k] += ha * self.cfg.gamma[k] * sign(y.qd[i]) * self.z[i];
                k += 1;
            }
        }
        let acted = self.cfg.bounds.enforce(&mut self.theta, &self.reset_to);
        if acted > 0 {
            self.bound_actions += acted as u64;
        }
        Ok(())
    }

    fn reset(&mut self) {
        let t0 = self.theta0.clone();
        self.set_estimate(&t0);
        self.guard_actions = 0;
        self.bound_actions = 0;
        self.consistency_projections = 0;
        self.filter_started = false;
        self.have_model = false;
        self.guard_event = false;
    }
    fn sensor_gap(&mut self, _safe_mode: bool) {
        self.filter_started = false;
    }

    estimate_accessors!();
    fn poll_event(&mut self) -> Option<ControllerEvent> {
        std::mem::take(&mut self.guard_event).then(|| ControllerEvent {
            kind: "guard",
            detail: "H_hat not positive definite: estimate reverted to the last valid one (further actions counted in the summary)".into(),
            data: EventData::Guard {
                guard: "h-hat-positive-definite",
            },
        })
    }
    fn counters(&self) -> ControllerCounters {
        ControllerCounters {
            guard_actions: self.guard_actions,
            bound_actions: self.bound_actions,
            consistency_projections: self.consistency_projections,
            ..Default::default()
        }
    }
}
