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

use nalgebra::DMatrix;

use super::{
    check_gains, ControlError, Controller, ControllerEvent, EventData, Measurement, Reference,
};
use crate::dynamics::all_terms::{all_terms, nonlinear_effects_at_poses, AllTermsWs, Terms};
use crate::estimation::{sign, Bounds, Parameterization};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::model::Model;

/// The adaptation signal.
#[derive(Clone, Debug, PartialEq)]
pub enum AdaptationSignal {
    /// The thesis: `Omega x` of Eq. 4.55 from the diagonals of `P_A`, `P_B`.
    Thesis { p_a: Vec<f64>, p_b: Vec<f64> },
    /// Craig-Hsu-Sastry: `edot + psi e`.
    CraigHsuSastry { psi: Vec<f64> },
}

/// Where the acceleration in the regressor comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AccelerationSource {
    Measured,
    /// Filtered derivative of the velocity, bandwidth in rad/s.
    Filtered {
        bandwidth: f64,
    },
}

/// Configuration, fixed at construction.
#[derive(Clone, Debug)]
pub struct AdaptiveConfig {
    /// Servo natural frequencies `lambda_i`, rad/s.
    pub lambda: Vec<f64>,
    pub signal: AdaptationSignal,
    /// Diagonal adaptation gain, one per entry of `theta`.
    pub gamma: Vec<f64>,
    pub acceleration: AccelerationSource,
    /// Servo period, s.
    pub period: f64,
    /// Model and adaptation every this many servo periods (>= 1).
    pub adapt_every: usize,
    pub bounds: Bounds,
}

/// Checks the options shared by the adaptive laws.
pub(crate) fn check_common(
    gamma: &[f64],
    p: usize,
    period: f64,
    adapt_every: usize,
    bounds: &Bounds,
) -> Result<(), ControlError> {
    check_gains("gamma", gamma, p, true)?;
    if !(period.is_finite() && period > 0.0) {
        return Err(ControlError::Config {
            field: "period".into(),
            value: period.to_string(),
            expected: "> 0 s".into(),
        });
    }
    if adapt_every == 0 {
        return Err(ControlError::Config {
            field: "adapt_every".into(),
            value: "0".into(),
            expected: "a whole number >= 1 of servo periods".into(),
        });
    }
    if bounds.lower.len() != p {
        return Err(ControlError::Config {
            field: "bounds".into(),
            value: format!("{} entries", bounds.lower.len()),
            expected: format!("{p} (one per estimated parameter)"),
        });
    }
    Ok(())
}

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
        check_gains("lambda", &cfg.lambda, n, false)?;
        check_common(&cfg.gamma, p, cfg.period, cfg.adapt_every, &cfg.bounds)?;
        let (ce, ced): (Vec<f64>, Vec<f64>) = match &cfg.signal {
            AdaptationSignal::Thesis { p_a, p_b } => {
                check_gains("p_a", p_a, n, false)?;
                check_gains("p_b", p_b, n, false)?;
                (0..n)
                    .map(|i| {
                        let l = cfg.lambda[i];
                        (4.0 * l * l * l * p_b[i], p_a[i] + 7.0 * l * l * p_b[i])
                    })
                    .unzip()
            }
            AdaptationSignal::CraigHsuSastry { psi } => {
                check_gains("psi", psi, n, false)?;
                for i in 0..n {
                    if psi[i] >= 2.0 * cfg.lambda[i] {
                        return Err(ControlError::Config {
                            field: format!("psi[{i}]"),
                            value: psi[i].to_string(),
                            expected: format!(
                                "< 2 lambda = {} (strictly positive real error filter)",
                                2.0 * cfg.lambda[i]
                            ),
                        });
                    }
                }
                (psi.clone(), vec![1.0; n])
            }
        };
        if let AccelerationSource::Filtered { bandwidth } = cfg.acceleration {
            if !(bandwidth.is_finite() && bandwidth > 0.0) {
                return Err(ControlError::Config {
                    field: "acceleration_filter_hz".into(),
                    value: bandwidth.to_string(),
                    expected: "a filter bandwidth > 0".into(),
                });
            }
        }
        if par.dof() != n {
            return Err(ControlError::Config {
                field: "model".into(),
                value: format!("{n} dof"),
                expected: format!("{} dof (the parameterization's)", par.dof()),
            });
        }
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

    fn friction_torque(&self, qd: &[f64], tau: &mut [f64]) {
        let n = qd.len();
        let fr = self.par.friction();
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
        super::check_step(self.u.len(), y, r, tau)?;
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
        self.friction_torque(y.qd, tau);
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
        self.filter_started = false;
        self.have_model = false;
        self.guard_event = false;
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
            ..Default::default()
        }
    }
}

/// The [`Controller`] methods of an adaptive law that only expose its estimate (`self.par`,
/// `self.theta`): the `hat_*` view columns, the parameterization and the estimate.
macro_rules! estimate_accessors {
    () => {
        fn view_columns(&self) -> Vec<(String, String)> {
            estimate_columns(&self.par)
        }
        fn view(&self, out: &mut [f64]) {
            out[..self.theta.len()].copy_from_slice(&self.theta);
        }
        fn parameterization(&self) -> Option<&Parameterization> {
            Some(&self.par)
        }
        fn estimate(&self) -> Option<&[f64]> {
            Some(&self.theta)
        }
    };
}
pub(crate) use estimate_accessors;

/// The `hat_<name>` columns of an estimate, with units guessed from the parameter kind.
pub(crate) fn estimate_columns(par: &Parameterization) -> Vec<(String, String)> {
    par.names()
        .iter()
        .map(|n| {
            (
                format!("hat_{n}"),
                crate::estimation::parameter_unit(n).into(),
            )
        })
        .collect()
}

use super::ControllerCounters;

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

use super::{AdaptiveLaw, LawStructure};
