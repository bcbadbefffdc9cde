//! PD -> adaptive: the check instants, the [`SwitchCriterion`] (`switch_criterion.rs`) on
//! the criterion model (the estimator's estimate applied to the a priori model, for `H_hat`
//! and the torque regressor `K`), and the hold (the conditions in a row for `hold` seconds).

use nalgebra::DMatrix;

use super::SupervisorConfig;
use crate::control::{
    evaluate_criterion, ControlError, CriterionInput, CriterionWs, LawStructure, Measurement,
    Reference, SwitchCriterion,
};
use crate::dynamics::all_terms::{all_terms, AllTermsWs, Terms};
use crate::estimation::{sign, Parameterization};
use crate::linalg::cholesky_in_place;
use crate::model::Model;

/// Settings, fixed at construction.
#[derive(Clone, Debug)]
pub(super) struct SwitchBackConfig {
    pub criterion: SwitchCriterion,
    /// Disturbance torque bound per joint for the criterion, N m.
    pub disturbance_bound: Vec<f64>,
    /// Steps between check instants.
    pub check_every: u64,
    /// Check instants in a row the conditions must hold.
    pub hold_checks: u32,
    /// The stationarity tolerance per parameter (the excursion the hand-over allows).
    pub tolerance: Vec<f64>,
}

impl SwitchBackConfig {
    pub(super) fn of(cfg: &SupervisorConfig) -> Self {
        let check_every = cfg.check_every();
        Self {
            criterion: cfg.criterion.clone(),
            disturbance_bound: cfg.disturbance_bound.clone(),
            check_every,
            hold_checks: ((cfg.hold / (cfg.period * check_every as f64)).round() as u32).max(1),
            tolerance: cfg.tolerance.clone(),
        }
    }
}

/// What the criterion is evaluated on besides the measured state.
pub(super) struct Evidence<'a> {
    /// The estimator's estimate, its gain `Gamma` and its prediction error's window mean.
    pub theta: &'a [f64],
    pub gain: &'a DMatrix<f64>,
    pub sigma: f64,
    pub covariance_time: f64,
    /// The servo errors `e`, `edot`.
    pub e: &'a [f64],
    pub ed: &'a [f64],
    /// The estimate's signed movement over the window.
    pub mismatch: &'a [f64],
    /// The law that will run.
    pub law: LawStructure<'a>,
}

/// The criterion model: the a priori model, the estimate applied to it, and the scratch of
/// `H_hat`, its factor and the regressor.
struct CriterionModel {
    model: Model,
    par: Parameterization,
    /// The a priori estimate (the model's own parameters).
    theta_prior: Vec<f64>,
    ws: AllTermsWs,
    h: DMatrix<f64>,
    chol: DMatrix<f64>,
    y_full: DMatrix<f64>,
    k_rigid: DMatrix<f64>,
    k_full: DMatrix<f64>,
    qdd: Vec<f64>,
}

impl CriterionModel {
    /// `H_hat` at the measured state with the a priori (`prior`) or the given parameters,
    /// and its Cholesky factor; with `regressor`, also the regressor columns of the
    /// estimated bodies at `self.qdd`. Returns whether `H_hat` is positive definite.
    fn factor_inertia(
        &mut self,
        prior: bool,
        theta: &[f64],
        y: &Measurement,
        regressor: bool,
    ) -> Result<bool, ControlError> {
        let theta = if prior { &self.theta_prior[..] } else { theta };
        self.par.apply(theta, &mut self.model);
        all_terms(
            &self.model,
            &mut self.ws,
            y.q,
            y.qd,
            Terms {
                mass_matrix: Some(&mut self.h),
                nonlinear: None,
                regressor: regressor.then_some((
                    &self.qdd[..],
                    self.par.body_mask(),
                    &mut self.y_full,
                )),
            },
        )?;
        self.chol.copy_from(&self.h);
        Ok(cholesky_in_place(&mut self.chol, 1e-12).is_ok())
    }

    /// `K`: the rigid-body columns of the regressor, then the friction columns at `qd`.
    fn torque_regressor(&mut self, qd: &[f64]) {
        let n = self.qdd.len();
        self.par
            .independent_columns(&self.y_full, &mut self.k_rigid);
        let rr = self.par.rigid_count();
        self.k_full.fill(0.0);
        for i in 0..n {
            for k in 0..rr {
                self.k_full[(i, k)] = self.k_rigid[(i, k)];
            }
        }
        let fr = self.par.friction();
        let mut k = rr;
        if fr.viscous {
            for i in 0..n {
                self.k_full[(i, k + i)] = qd[i];
            }
            k += n;
        }
        if fr.coulomb {
            for i in 0..n {
                self.k_full[(i, k + i)] = sign(qd[i]);
            }
        }
    }
}

/// State: the criterion model and workspace, the checks in a row that held, the last value.
pub(super) struct SwitchBack {
    cfg: SwitchBackConfig,
    cm: CriterionModel,
    cws: CriterionWs,
    hold_count: u32,
    value: f64,
    /// Scratch: the sliding variable at the hand-over.
    s: Vec<f64>,
}

impl SwitchBack {
    /// `model`: the a priori model; `par`: the estimate's parameterization.
    pub(super) fn new(cfg: SwitchBackConfig, model: Model, par: Parameterization) -> Self {
        let n = model.dof();
        let p = par.count();
        Self {
            cws: CriterionWs::new(n),
            hold_count: 0,
            value: f64::NAN,
            s: vec![0.0; n],
            cm: CriterionModel {
                ws: AllTermsWs::new(&model),
                h: DMatrix::zeros(n, n),
                chol: DMatrix::zeros(n, n),
                y_full: DMatrix::zeros(n, model.n_parameters()),
                k_rigid: DMatrix::zeros(n, par.rigid_count()),
                k_full: DMatrix::zeros(n, p),
                qdd: vec![0.0; n],
                theta_prior: {
                    let mut t = vec![0.0; p];
                    par.theta_of(&model, &mut t);
                    t
                },
                par,
                model,
            },
            cfg,
        }
    }

    pub(super) fn parameterization(&self) -> &Parameterization {
        &self.cm.par
    }

    /// A check instant at step `step_index`.
    pub(super) fn due(&self, step_index: u64) -> bool {
        step_index.is_multiple_of(self.cfg.check_every)
    }

    /// One check instant with the gates' verdict: with the gates open, the criterion at the
    /// current state; `Some(limit)` when the conditions held for the last `hold` checks.
    pub(super) fn check(
        &mut self,
        gates: bool,
        y: &Measurement,
        r: &Reference,
        ev: &Evidence,
    ) -> Result<Option<f64>, ControlError> {
        let mut limit = f64::NAN;
        if gates {
            let (v, holds, l) = self.criterion(y, r, ev)?;
            self.value = v;
            limit = l;
            self.hold_count = if holds { self.hold_count + 1 } else { 0 };
        } else {
            self.hold_count = 0;
        }
        Ok((self.hold_count >= self.cfg.hold_checks).then_some(limit))
    }

    /// The criterion at the current state with the estimator's estimate.
    fn criterion(
        &mut self,
        y: &Measurement,
        r: &Reference,
        ev: &Evidence,
    ) -> Result<(f64, bool, f64), ControlError> {
        if self.cfg.criterion == SwitchCriterion::None {
            return Ok((0.0, true, 0.0));
        }
        let cm = &mut self.cm;
        cm.qdd.copy_from_slice(y.qdd.unwrap_or(r.qdd));
        // The estimate may not be physically consistent here: then bound with the a priori
        // model's inertia matrix (the plant's H is positive definite; K does not depend on
        // the estimate).
        if !cm.factor_inertia(false, ev.theta, y, true)?
            && !cm.factor_inertia(true, ev.theta, y, false)?
        {
            return Ok((f64::INFINITY, false, f64::NAN));
        }
        cm.torque_regressor(y.qd);
        let v = evaluate_criterion(
            &self.cfg.criterion,
            ev.law,
            &CriterionInput {
                e: ev.e,
                ed: ev.ed,
                qd: y.qd,
                h_hat: &cm.h,
                chol: &cm.chol,
                k: &cm.k_full,
                mismatch: ev.mismatch,
                gain: ev.gain,
                sigma: ev.sigma,
                covariance_time: ev.covariance_time,
                disturbance: &self.cfg.disturbance_bound,
            },
            &mut self.cws,
        );
        Ok((v.value, v.holds, v.limit))
    }

    /// The largest adaptation-gain scale the hand-over allows (`f64::INFINITY`: no limit).
    /// For the Slotine-Li family, `V = 1/2 s^T H s + 1/2 theta_tilde^T Gamma^-1
    /// theta_tilde` does not increase without disturbance, so an estimate handed over
    /// right (`theta_tilde(0) = 0`) stays within `|theta_tilde_k|^2 <= kappa Gamma_kk
    /// s(0)^T H s(0)` under the gain `kappa Gamma`; this returns the `kappa` that keeps every
    /// parameter within its stationarity tolerance, `min_k tol_k^2 / (Gamma_kk s^T H_hat s)`.
    /// A servo error left by the PD regulator would otherwise be absorbed into the estimate.
    pub(super) fn excursion_scale(
        &mut self,
        y: &Measurement,
        ev: &Evidence,
    ) -> Result<f64, ControlError> {
        let LawStructure::Sliding { lambda, gamma, .. } = ev.law else {
            return Ok(f64::INFINITY);
        };
        let cm = &mut self.cm;
        if !cm.factor_inertia(false, ev.theta, y, false)?
            && !cm.factor_inertia(true, ev.theta, y, false)?
        {
            return Ok(f64::INFINITY);
        }
        let n = self.s.len();
        for i in 0..n {
            self.s[i] = ev.ed[i] + lambda[i] * ev.e[i];
        }
        let mut shs = 0.0;
        for i in 0..n {
            for j in 0..n {
                shs += self.s[i] * cm.h[(i, j)] * self.s[j];
            }
        }
        if shs.is_nan() || shs <= 0.0 {
            return Ok(f64::INFINITY);
        }
        Ok(gamma
            .iter()
            .zip(&self.cfg.tolerance)
            .filter(|(g, _)| **g > 0.0)
            .map(|(g, tol)| tol * tol / (g * shs))
            .fold(f64::INFINITY, f64::min))
    }

    /// The last criterion value.
    pub(super) fn value(&self) -> f64 {
        self.value
    }

    pub(super) fn criterion_name(&self) -> &'static str {
        self.cfg.criterion.name()
    }

    /// After a switch: no check held yet.
    pub(super) fn restart(&mut self) {
        self.hold_count = 0;
    }

    /// Back to the initial state.
    pub(super) fn reset(&mut self) {
        self.hold_count = 0;
        self.value = f64::NAN;
    }
}
