//! The thesis's energy-based least-squares estimator (Eqs. 5.1-5.22, 5.36-5.38).
//!
//! The energy is linear in the parameters, `E(q, qd) = V(q, qd) pi` (Eq. 5.5, for any arm by
//! the energy regressor), and its rate is the power `T^T qd` (Eq. 5.3, plus the power of
//! friction and disturbance). Filtering both sides with `1 / (s + lambda_f)` removes the
//! acceleration: `W = V - lambda_f V_f`, `y = [T^T qd]_f` (Eqs. 5.9-5.10), one scalar equation
//! `W theta = y` per sample, solved by [`LeastSquares`] with forgetting.
//!
//! Two discretisations, selectable:
//! - `Increments` (default, exact): the torque is held over each period (zero-order hold), so
//!   the work done over period `k` is exactly `T_k^T (q_k+1 - q_k)` and the energy increment
//!   is `Delta V_k pi`. The filter acts on increments,
//!   `W_k = a W_k-1 + Delta V_k`, `y_k = a y_k-1 + T_k^T Delta q_k`, `a = exp(-lambda_f h)`:
//!   the Riemann-Stieltjes sum of `int exp(-lambda_f (t - s)) dE(s)`, which is the thesis's
//!   `(V - lambda_f V_f) rho`, and `W_k pi = y_k` holds to round-off for a rigid arm.
//! - `Thesis` (as written): `V_f` and `[T^T qd]_f` by the exact zero-order-hold
//!   discretisation of `1 / (s + lambda_f)` driven by the samples `V_k` and `T_k^T qd_k`, then
//!   `W = V - lambda_f V_f`. Consistent only to `O(h)`.
//!
//! Friction columns (optional): viscous `b_i qd_i^2` and Coulomb `c_i |qd_i|` dissipate power,
//! `dE/dt = T^T qd - sum b_i qd_i^2 - sum c_i |qd_i|`; their work over a period enters by the
//! trapezoidal rule (increments) or through the same filter (thesis). A disturbance that
//! always opposes the motion dissipates like Coulomb friction, which is why these columns
//! remove the bias of the plain energy model.

use nalgebra::DMatrix;

use super::ls_state::{ls_estimator_accessors, LsState};
use super::{filter_pole, Bounds, Estimator, EstimatorConfig, LeastSquares, Parameterization};
use crate::dynamics::energy_regressor::energy_regressor_of_bodies;
use crate::dynamics::kinematics::KinematicsWs;
use crate::dynamics::rnea::RneaWs;
use crate::model::Model;
use crate::signals::{ControlError, Measurement};

/// How the continuous filter is discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum EnergyDiscretisation {
    Increments,
    Thesis,
}

/// Energy least-squares estimator; configuration fixed at construction, estimates, gain and
/// filter states explicit.
pub struct EnergyLs {
    cfg: EstimatorConfig,
    disc: EnergyDiscretisation,
    par: Parameterization,
    model: Model,
    kin: KinematicsWs,
    rnea: RneaWs,
    kinetic: Vec<f64>,
    potential: Vec<f64>,
    /// Current regressor values `V` (estimated columns, friction slots unused) and `E_known`.
    v: Vec<f64>,
    e_known: f64,
    v_prev: Vec<f64>,
    e_known_prev: f64,
    q_prev: Vec<f64>,
    qd_prev: Vec<f64>,
    have_prev: bool,
    /// Filter states: `W` (increments) or `V_f` (thesis), and `y` / `[power]_f`.
    wf: Vec<f64>,
    yf: f64,
    ekf: f64,
    /// The filtered sum of each joint's work (increments) or power (thesis) magnitude: the
    /// row's full size for the gate (positive: the signed total crosses zero at every
    /// extremum of the energy).
    full: f64,
    w: DMatrix<f64>,
    a: f64,
    st: LsState,
}

impl EnergyLs {
    /// `model` is the a priori model; the estimated bodies' current parameters are the
    /// initial estimate.
    pub fn new(
        cfg: EstimatorConfig,
        disc: EnergyDiscretisation,
        par: Parameterization,
        model: Model,
    ) -> Result<Self, ControlError> {
        let p = par.count();
        cfg.check(p)?;
        if par.derived_inertia_columns().is_some() {
            return Err(ControlError::Config {
                field: "estimate".into(),
                value: "'payload-point-mass'".into(),
                expected: "estimate = \"payload\" with the energy estimator (a point mass's inertia is derived in the torque estimator only: kind = \"torque\")".into(),
            });
        }
        let mut ls = LeastSquares::new(cfg.gain, p, 1)?;
        ls.check_period(cfg.period)?;
        if let Some(g) = cfg.gate {
            ls.set_gate(g)?;
        }
        let n = model.dof();
        let np = model.n_parameters();
        let mut theta = vec![0.0; p];
        par.theta_of(&model, &mut theta);
        let a = filter_pole(cfg.filter_bandwidth, cfg.period);
        Ok(Self {
            disc,
            kin: KinematicsWs::new(&model),
            rnea: RneaWs::new(&model),
            kinetic: vec![0.0; np],
            potential: vec![0.0; np],
            v: vec![0.0; p],
            e_known: 0.0,
            v_prev: vec![0.0; p],
            e_known_prev: 0.0,
            q_prev: vec![0.0; n],
            qd_prev: vec![0.0; n],
            have_prev: false,
            wf: vec![0.0; p],
            yf: 0.0,
            ekf: 0.0,
            full: 0.0,
            w: DMatrix::zeros(1, p),
            a,
            st: LsState::new(ls, theta),
            cfg,
            par,
            model,
        })
    }

    /// A diagonal `Gamma(0)` (per parameter) instead of `gamma0 I`.
    pub fn set_initial_gain(&mut self, d: &[f64]) -> Result<(), ControlError> {
        self.st.ls.set_initial_diagonal(d)
    }
    pub fn bounds(&self) -> &Bounds {
        &self.cfg.bounds
    }
    pub fn gain(&self) -> &LeastSquares {
        &self.st.ls
    }

    /// `V` on the estimated columns and `E_known` (the other bodies' energy) at `(q, qd)`.
    fn regress(&mut self, q: &[f64], qd: &[f64]) -> Result<(), ControlError> {
        self.e_known = energy_regressor_of_bodies(
            &self.model,
            &mut self.kin,
            &mut self.rnea,
            q,
            qd,
            self.par.body_mask(),
            &mut self.kinetic,
            &mut self.potential,
        )?;
        for &(c, p) in self.par.known_in_estimated_bodies() {
            self.e_known += (self.kinetic[c] + self.potential[c]) * p;
        }
        for (k, &c) in self.par.independent().iter().enumerate() {
            self.v[k] = self.kinetic[c] + self.potential[c];
        }
        Ok(())
    }
}

impl Estimator for EnergyLs {
    fn name(&self) -> &str {
        match self.disc {
            EnergyDiscretisation::Increments => "energy-ls",
            EnergyDiscretisation::Thesis => "energy-ls-thesis",
        }
    }

    fn update(&mut self, y: &Measurement, tau: &[f64]) -> Result<(), ControlError> {
        let n = self.model.dof();
        super::check_sample(n, y, tau)?;
        if !super::finite_sample(y, tau) {
            self.gap();
            return Ok(());
        }
        self.regress(y.q, y.qd)?;
        let r = self.par.rigid_count();
        let p = self.par.count();
        let h = self.cfg.period;
        let fr = self.par.friction();
        let mut restart = false;
        if self.have_prev {
            let a = self.a;
            let lam = self.cfg.filter_bandwidth;
            match self.disc {
                EnergyDiscretisation::Increments => {
                    for k in 0..r {
                        self.wf[k] = a * self.wf[k] + (self.v[k] - self.v_prev[k]);
                    }
                    let mut k = r;
                    if fr.viscous {
                        for i in 0..n {
                            let d =
                                0.5 * h * (y.qd[i] * y.qd[i] + self.qd_prev[i] * self.qd_prev[i]);
                            self.wf[k] = a * self.wf[k] + d;
                            k += 1;
                        }
                    }
                    if fr.coulomb {
                        for i in 0..n {
                            let d = 0.5 * h * (y.qd[i].abs() + self.qd_prev[i].abs());
                            self.wf[k] = a * self.wf[k] + d;
                            k += 1;
                        }
                    }
                    let (mut work, mut size) = (0.0, 0.0);
                    for i in 0..n {
                        let w = tau[i] * (y.q[i] - self.q_prev[i]);
                        work += w;
                        size += w.abs();
                    }
                    self.yf = a * self.yf + work - (self.e_known - self.e_known_prev);
                    self.full = a * self.full + size;
                    for k in 0..p {
                        self.w[(0, k)] = self.wf[k];
                    }
                }
                EnergyDiscretisation::Thesis => {
                    // Zero-order hold of the previous samples over the period just ended.
                    let b = (1.0 - a) / lam;
                    for k in 0..r {
                        self.wf[k] = a * self.wf[k] + b * self.v_prev[k];
                        self.w[(0, k)] = self.v[k] - lam * self.wf[k];
                    }
                    let mut k = r;
                    if fr.viscous {
                        for i in 0..n {
                            self.wf[k] = a * self.wf[k] + b * self.qd_prev[i] * self.qd_prev[i];
                            self.w[(0, k)] = self.wf[k];
                            k += 1;
                        }
                    }
                    if fr.coulomb {
                        for i in 0..n {
                            self.wf[k] = a * self.wf[k] + b * self.qd_prev[i].abs();
                            self.w[(0, k)] = self.wf[k];
                            k += 1;
                        }
                    }
                    let (mut power, mut size) = (0.0, 0.0);
                    for i in 0..n {
                        let p = tau[i] * self.qd_prev[i];
                        power += p;
                        size += p.abs();
                    }
                    self.yf = a * self.yf + b * power;
                    self.full = a * self.full + b * size;
                    self.ekf = a * self.ekf + b * self.e_known_prev;
                }
            }
            let target = match self.disc {
                EnergyDiscretisation::Increments => self.yf,
                EnergyDiscretisation::Thesis => self.yf - (self.e_known - lam * self.ekf),
            };
            self.st.ls.set_row_scale(self.full * self.full);
            restart = self
                .st
                .step(&self.w, &[target], h, &self.cfg.bounds, &self.par);
        } else if self.disc == EnergyDiscretisation::Thesis {
            // Start the filters in steady state (`V_f = V / lambda_f`), so that `W(0) = 0`
            // and no initial transient `exp(-lambda_f t) E(0)` enters the equation.
            let lam = self.cfg.filter_bandwidth;
            for k in 0..r {
                self.wf[k] = self.v[k] / lam;
            }
            self.ekf = self.e_known / lam;
        }
        self.v_prev.copy_from_slice(&self.v);
        self.e_known_prev = self.e_known;
        self.q_prev.copy_from_slice(y.q);
        self.qd_prev.copy_from_slice(y.qd);
        self.have_prev = true;
        if restart {
            Estimator::restart(self);
        }
        Ok(())
    }

    ls_estimator_accessors!();

    fn restart(&mut self) {
        self.st.restart();
        self.wf.fill(0.0);
        self.yf = 0.0;
        self.ekf = 0.0;
        self.full = 0.0;
        self.have_prev = false;
    }
    fn gap(&mut self) {
        self.have_prev = false;
    }
    fn reset(&mut self) {
        self.restart();
        self.st.reset();
        self.st.refresh_view(&self.par);
    }
}
