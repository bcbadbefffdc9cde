//! Slotine-Li adaptive control (1987) and composite adaptation (Slotine & Li 1989).
//!
//! Reference velocity `qd_r = qd_d + Lambda e` (`e = q_d - q`), sliding variable
//! `s = qd - qd_r = -(edot + Lambda e)`, and
//!
//! `T = Y(q, qd, qd_r, qdd_r) pi_hat - K_D s`,
//!
//! where `Y pi = H(q) qdd_r + C(q, qd) qd_r + g(q)` with the Christoffel-consistent `C`
//! (`Hdot - 2C` skew), so no acceleration is needed. With `theta` the estimated base
//! parameters, `Y pi_hat = Y_known pi_known + Y_ind theta`, and
//! - Slotine-Li: `d/dt theta = -Gamma Y_ind^T s` (Lyapunov function
//!   `1/2 s^T H s + 1/2 theta_tilde^T Gamma^-1 theta_tilde`);
//! - composite: `d/dt theta = -P (Y_ind^T s + kappa W^T (W theta - y))`, with the filtered
//!   torque-regressor rows `W`, `y` of [`TorqueLs`] (prediction error) and `P` the
//!   least-squares gain with (bounded-gain) forgetting, `d/dt P = lambda P - kappa P W^T W P`.
//!
//! Discretisation: explicit Euler of the tracking term, then the exact least-squares step of
//! [`LeastSquares`] for the prediction term. Two rates: the model term `Y pi_hat` and the
//! adaptation are refreshed every `adapt_every` servo periods, `-K_D s` every period.

use nalgebra::DMatrix;

use super::adaptive_computed_torque::check_common;
use super::{
    check_gains, AdaptiveLaw, AppliedTorque, ControlError, Controller, ControllerCounters,
    ControllerEvent, LawStructure, Measurement, Reference,
};
use crate::dynamics::slotine_li_regressor::{slotine_li_regressor_of_bodies, SlotineLiWs};
use crate::estimation::{
    estimate_accessors, sign, Bounds, Estimator, EstimatorConfig, LeastSquares, Parameterization,
    TorqueLs,
};
use crate::model::Model;

/// Composite adaptation: the prediction-error part.
#[derive(Clone, Debug)]
pub struct CompositeConfig {
    /// Filter, gain (`P(0)`, forgetting) and period of the torque estimator.
    pub estimator: EstimatorConfig,
    /// Weight `kappa` of the prediction error against the tracking error.
    pub weight: f64,
}

/// Configuration, fixed at construction.
#[derive(Clone, Debug)]
pub struct SlotineLiConfig {
    /// `Lambda` (rad/s), per joint.
    pub lambda: Vec<f64>,
    /// `K_D`, per joint.
    pub kd: Vec<f64>,
    /// Diagonal adaptation gain; composite adaptation starts its gain `P` at `diag(gamma)`
    /// (when every entry is > 0; else at the estimator's `gamma0 I`).
    pub gamma: Vec<f64>,
    pub period: f64,
    pub adapt_every: usize,
    pub bounds: Bounds,
    pub composite: Option<CompositeConfig>,
}

/// The prediction-error machinery of composite adaptation.
struct Composite {
    est: TorqueLs,
    ls: LeastSquares,
    w: DMatrix<f64>,
    y: Vec<f64>,
    sqrt_weight: f64,
    impulse: Vec<f64>,
    tau_mean: Vec<f64>,
    samples: u32,
}

/// Slotine-Li / composite adaptive controller.
pub struct SlotineLi {
    cfg: SlotineLiConfig,
    par: Parameterization,
    model: Model,
    ws: SlotineLiWs,
    y_full: DMatrix<f64>,
    y_ind: DMatrix<f64>,
    known: Vec<f64>,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    s: Vec<f64>,
    feedforward: Vec<f64>,
    theta: Vec<f64>,
    theta0: Vec<f64>,
    reset_to: Vec<f64>,
    ys: Vec<f64>,
    composite: Option<Composite>,
    applied: AppliedTorque,
    step_count: u64,
    bound_actions: u64,
    consistency_projections: u64,
    gain_scale: f64,
}

impl SlotineLi {
    pub fn new(
        cfg: SlotineLiConfig,
        par: Parameterization,
        model: Model,
    ) -> Result<Self, ControlError> {
        let n = model.dof();
        let p = par.count();
        check_gains("lambda", &cfg.lambda, n, false)?;
        check_gains("kd", &cfg.kd, n, false)?;
        check_common(&cfg.gamma, p, cfg.period, cfg.adapt_every, &cfg.bounds)?;
        let composite = match &cfg.composite {
            None => None,
            Some(c) => {
                if !(c.weight.is_finite() && c.weight > 0.0) {
                    return Err(ControlError::Config {
                        field: "composite.weight".into(),
                        value: c.weight.to_string(),
                        expected: "a weight > 0".into(),
                    });
                }
                let mut ecfg = c.estimator.clone();
                ecfg.period = cfg.period * cfg.adapt_every as f64;
                let est = TorqueLs::new(ecfg.clone(), par.clone(), model.clone())?;
                let mut ls = LeastSquares::new(ecfg.gain, p, n)?;
                ls.check_period(ecfg.period)?;
                // P(0) = Gamma: the tracking gains set the scale of each parameter.
                if cfg.gamma.iter().all(|g| *g > 0.0) {
                    ls.set_initial_diagonal(&cfg.gamma)?;
                }
                Some(Composite {
                    est,
                    ls,
                    w: DMatrix::zeros(n, p),
                    y: vec![0.0; n],
                    sqrt_weight: c.weight.sqrt(),
                    impulse: vec![0.0; n],
                    tau_mean: vec![0.0; n],
                    samples: 0,
                })
            }
        };
        let mut theta = vec![0.0; p];
        par.theta_of(&model, &mut theta);
        let np = model.n_parameters();
        Ok(Self {
            ws: SlotineLiWs::new(&model),
            y_full: DMatrix::zeros(n, np),
            y_ind: DMatrix::zeros(n, par.rigid_count()),
            known: vec![0.0; n],
            qd_r: vec![0.0; n],
            qdd_r: vec![0.0; n],
            s: vec![0.0; n],
            feedforward: vec![0.0; n],
            ys: vec![0.0; p],
            theta0: theta.clone(),
            reset_to: theta.clone(),
            theta,
            composite,
            applied: AppliedTorque::new(n),
            step_count: 0,
            bound_actions: 0,
            consistency_projections: 0,
            gain_scale: 1.0,
            cfg,
            par,
            model,
        })
    }

    pub fn estimate(&self) -> &[f64] {
        &self.theta
    }
    pub fn set_estimate(&mut self, theta: &[f64]) {
        self.theta.copy_from_slice(theta);
        self.reset_to.copy_from_slice(theta);
        self.step_count = 0;
    }
    /// The current sliding variable `s = qd - qd_r`.
    pub fn sliding(&self) -> &[f64] {
        &self.s
    }
}

impl Controller for SlotineLi {
    fn name(&self) -> &str {
        if self.cfg.composite.is_some() {
            "composite"
        } else {
            "slotine-li"
        }
    }

    fn step(
        &mut self,
        _t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        super::check_step(self.s.len(), y, r, tau)?;
        let n = self.s.len();
        for i in 0..n {
            let e = r.q[i] - y.q[i];
            let ed = r.qd[i] - y.qd[i];
            self.qd_r[i] = r.qd[i] + self.cfg.lambda[i] * e;
            self.qdd_r[i] = r.qdd[i] + self.cfg.lambda[i] * ed;
            self.s[i] = y.qd[i] - self.qd_r[i];
        }
        let slow = self.step_count.is_multiple_of(self.cfg.adapt_every as u64);
        self.step_count += 1;
        // Impulse of the torque applied over the servo period that just ended.
        if let Some(c) = &mut self.composite {
            let applied = self.applied.get(y);
            if let Some(tm) = applied {
                for i in 0..n {
                    c.impulse[i] += tm[i] * self.cfg.period;
                }
                c.samples += 1;
            }
        }
        if slow {
            // The estimated bodies' columns; the other bodies' share directly.
            slotine_li_regressor_of_bodies(
                &self.model,
                &mut self.ws,
                y.q,
                y.qd,
                &self.qd_r,
                &self.qdd_r,
                self.par.body_mask(),
                &mut self.y_full,
                &mut self.known,
            )?;
            self.par
                .finish_split(&self.y_full, &mut self.known, &mut self.y_ind);
            // A point-mass payload's inertia, derived from the estimate.
            self.par
                .add_derived_known(&self.y_full, &self.theta, &mut self.known);
            // The rotors' share `armature . qdd_r` is known a priori.
            self.model.add_armature_times(&self.qdd_r, &mut self.known);
            let rr = self.par.rigid_count();
            let fr = self.par.friction();
            for i in 0..n {
                let mut f = self.known[i];
                for k in 0..rr {
                    f += self.y_ind[(i, k)] * self.theta[k];
                }
                let mut k = rr;
                if fr.viscous {
                    f += self.theta[k + i] * self.qd_r[i];
                    k += n;
                }
                if fr.coulomb {
                    f += self.theta[k + i] * sign(self.qd_r[i]);
                }
                self.feedforward[i] = f;
            }
            // The model's own friction where it is not estimated, known a priori.
            self.model.add_friction_compensation(
                (!fr.viscous).then_some(&self.qd_r),
                (!fr.coulomb).then_some(&self.qd_r),
                &mut self.feedforward,
            );
            // Adaptation. ys = Y_ind^T s (and the friction columns).
            let p = self.par.count();
            for k in 0..rr {
                let mut acc = 0.0;
                for i in 0..n {
                    acc += self.y_ind[(i, k)] * self.s[i];
                }
                self.ys[k] = acc;
            }
            let mut k = rr;
            if fr.viscous {
                for i in 0..n {
                    self.ys[k] = self.qd_r[i] * self.s[i];
                    k += 1;
                }
            }
            if fr.coulomb {
                for i in 0..n {
                    self.ys[k] = sign(self.qd_r[i]) * self.s[i];
                    k += 1;
                }
            }
            let ha = self.cfg.period * self.cfg.adapt_every as f64;
            match &mut self.composite {
                None => {
                    for k in 0..p {
                        self.theta[k] -= self.gain_scale * ha * self.cfg.gamma[k] * self.ys[k];
                    }
                }
                Some(c) => {
                    // Tracking term with the least-squares gain P.
                    let pm = c.ls.gamma();
                    for r in 0..p {
                        let mut acc = 0.0;
                        for k in 0..p {
                            acc += pm[(r, k)] * self.ys[k];
                        }
                        self.theta[r] -= self.gain_scale * ha * acc;
                    }
                    // Prediction term: the filtered torque rows of the period that ended,
                    // with the mean torque applied over it.
                    if c.samples > 0 {
                        for i in 0..n {
                            c.tau_mean[i] = c.impulse[i] / (c.samples as f64 * self.cfg.period);
                        }
                        if c.est.filter_at(y, &c.tau_mean, &self.theta)? {
                            let (w, yv) = c.est.rows();
                            for i in 0..n {
                                for k in 0..p {
                                    c.w[(i, k)] = c.sqrt_weight * w[(i, k)];
                                }
                                c.y[i] = c.sqrt_weight * yv[i];
                            }
                            c.ls.update(&c.w, &c.y, ha, &mut self.theta);
                        }
                    } else {
                        c.est.filter_at(y, &c.tau_mean, &self.theta)?;
                    }
                    c.impulse.fill(0.0);
                    c.samples = 0;
                }
            }
            let acted = self.cfg.bounds.enforce(&mut self.theta, &self.reset_to);
            self.bound_actions += acted as u64;
        }
        for i in 0..n {
            tau[i] = self.feedforward[i] - self.cfg.kd[i] * self.s[i];
        }
        self.applied.record(tau);
        Ok(())
    }

    fn reset(&mut self) {
        let t0 = self.theta0.clone();
        self.set_estimate(&t0);
        self.bound_actions = 0;
        self.consistency_projections = 0;
        self.applied.forget();
        if let Some(c) = &mut self.composite {
            c.est.reset();
            c.ls.reset();
            c.impulse.fill(0.0);
            c.samples = 0;
        }
    }

    fn sensor_gap(&mut self, _safe_mode: bool) {
        self.applied.forget();
        if let Some(c) = &mut self.composite {
            c.est.gap();
            c.impulse.fill(0.0);
            c.samples = 0;
        }
    }
    estimate_accessors!();
    fn poll_event(&mut self) -> Option<ControllerEvent> {
        None
    }
    fn counters(&self) -> ControllerCounters {
        ControllerCounters {
            bound_actions: self.bound_actions,
            consistency_projections: self.consistency_projections,
            ..Default::default()
        }
    }
}

impl AdaptiveLaw for SlotineLi {
    fn theta(&self) -> &[f64] {
        &self.theta
    }
    fn restart_from(&mut self, theta: &[f64]) {
        self.set_estimate(theta);
        // A payload estimate starts physically consistent (its projection).
        if self.par.project_payload(&mut self.theta) {
            self.consistency_projections += 1;
            self.reset_to.copy_from_slice(&self.theta);
        }
        self.applied.forget();
        if let Some(c) = &mut self.composite {
            c.est.restart();
            c.ls.restart();
            c.impulse.fill(0.0);
            c.samples = 0;
        }
    }
    fn set_gain_scale(&mut self, scale: f64) {
        self.gain_scale = scale;
    }
    fn prediction_error(&self) -> Option<f64> {
        self.composite
            .as_ref()
            .map(|c| c.ls.innovation() / c.sqrt_weight)
    }
    fn prediction_error_rows(&self) -> Option<(&[f64], f64)> {
        self.composite
            .as_ref()
            .map(|c| (c.ls.innovation_rows(), 1.0 / c.sqrt_weight))
    }
    fn prediction_rows(&self) -> Option<(&DMatrix<f64>, &[f64])> {
        self.composite.as_ref().map(|c| c.est.rows())
    }
    fn structure(&self) -> LawStructure<'_> {
        LawStructure::Sliding {
            lambda: &self.cfg.lambda,
            kd: &self.cfg.kd,
            gamma: &self.cfg.gamma,
        }
    }
}
