//! Filtered torque-regressor least squares: `n` equations per sample, no acceleration.
//!
//! Lagrange's equations in momentum form, `T = d/dt (H qd) + (g - dK/dq)`, are linear in the
//! parameters through the momentum regressor: `H qd = Y_p(q, qd) pi`, `g - dK/dq =
//! Y_r(q, qd) pi`. With the torque held over each period, integrating over period `k`:
//!
//! `h T_k = Delta(Y_p pi) + int Y_r pi dt`,
//!
//! the first term exact, the integral by the trapezoidal rule (`O(h^3)` per period). Friction
//! adds `b_i qd_i + c_i sign(qd_i)` to row `i` (trapezoidal as well). The rows are filtered by
//! `1 / (s + lambda_f)` on increments, as in [`super::EnergyLs`]:
//! `W_k = a W_k-1 + [Delta Y_p + h/2 (Y_r,k-1 + Y_r,k)]`, `y_k = a y_k-1 + h T_k - (known)`,
//! and each sample's `n` rows go to [`LeastSquares`] at once (Woodbury update with an `n x n`
//! Cholesky solve).
//!
//! A point-mass payload (`estimate = "payload-point-mass"`) has an inertia derived from its
//! estimate, not a column: its six inertia columns are filtered like the others (`W_I`), and
//! each sample's target is `y - W_I I_o(theta)` at the current estimate, as if that inertia
//! were known (exact at the fixed point `theta = truth`).

use nalgebra::DMatrix;

use super::ls_state::{ls_estimator_accessors, LsState};
use super::{filter_pole, sign, Estimator, EstimatorConfig, LeastSquares, Parameterization};
use crate::dynamics::momentum_regressor::{momentum_regressor_of_bodies, MomentumRegressorWs};
use crate::model::Model;
use crate::signals::{ControlError, Measurement};

/// Torque least-squares estimator.
pub struct TorqueLs {
    cfg: EstimatorConfig,
    par: Parameterization,
    model: Model,
    ws: MomentumRegressorWs,
    yp: DMatrix<f64>,
    yr: DMatrix<f64>,
    /// Estimated columns of `Y_p`, `Y_r` now and at the previous sample.
    p_ind: DMatrix<f64>,
    r_ind: DMatrix<f64>,
    p_prev: DMatrix<f64>,
    r_prev: DMatrix<f64>,
    p_known: Vec<f64>,
    r_known: Vec<f64>,
    p_known_prev: Vec<f64>,
    r_known_prev: Vec<f64>,
    qd_prev: Vec<f64>,
    have_prev: bool,
    /// The last [`TorqueLs::filter`] formed a sample.
    last_formed: bool,
    wf: DMatrix<f64>,
    yf: Vec<f64>,
    /// The filtered `h T` (the rows' full size, for the gate).
    tf: Vec<f64>,
    a: f64,
    st: LsState,
    /// The point mass's derived inertia columns, when the estimate is one.
    derived: Option<Derived>,
}

/// The six derived-inertia columns of a point-mass payload: the first full-vector column,
/// their `Y_p`, `Y_r` at the previous sample, their filtered rows `W_I`, and the target less
/// their share.
struct Derived {
    first: usize,
    p_prev: DMatrix<f64>,
    r_prev: DMatrix<f64>,
    wf: DMatrix<f64>,
    target: Vec<f64>,
}

impl TorqueLs {
    pub fn new(
        cfg: EstimatorConfig,
        par: Parameterization,
        model: Model,
    ) -> Result<Self, ControlError> {
        let p = par.count();
        let r = par.rigid_count();
        cfg.check(p)?;
        let n = model.dof();
        let mut ls = LeastSquares::new(cfg.gain, p, n)?;
        ls.check_period(cfg.period)?;
        if let Some(g) = cfg.gate {
            ls.set_gate(g)?;
        }
        let np = model.n_parameters();
        let mut theta = vec![0.0; p];
        par.theta_of(&model, &mut theta);
        Ok(Self {
            ws: MomentumRegressorWs::new(&model),
            yp: DMatrix::zeros(n, np),
            yr: DMatrix::zeros(n, np),
            p_ind: DMatrix::zeros(n, r),
            r_ind: DMatrix::zeros(n, r),
            p_prev: DMatrix::zeros(n, r),
            r_prev: DMatrix::zeros(n, r),
            p_known: vec![0.0; n],
            r_known: vec![0.0; n],
            p_known_prev: vec![0.0; n],
            r_known_prev: vec![0.0; n],
            qd_prev: vec![0.0; n],
            have_prev: false,
            last_formed: false,
            wf: DMatrix::zeros(n, p),
            yf: vec![0.0; n],
            tf: vec![0.0; n],
            a: filter_pole(cfg.filter_bandwidth, cfg.period),
            st: LsState::new(ls, theta),
            derived: par.derived_inertia_columns().map(|first| Derived {
                first,
                p_prev: DMatrix::zeros(n, 6),
                r_prev: DMatrix::zeros(n, 6),
                wf: DMatrix::zeros(n, 6),
                target: vec![0.0; n],
            }),
            cfg,
            par,
            model,
        })
    }

    /// A diagonal `Gamma(0)` (per parameter) instead of `gamma0 I`.
    pub fn set_initial_gain(&mut self, d: &[f64]) -> Result<(), ControlError> {
        self.st.ls.set_initial_diagonal(d)
    }
    /// The filtered rows `W` and targets `y` of the last sample (for composite adaptation;
    /// with a point-mass payload, the target less its derived inertia's share).
    pub fn rows(&self) -> (&DMatrix<f64>, &[f64]) {
        match &self.derived {
            Some(d) => (&self.wf, &d.target),
            None => (&self.wf, &self.yf),
        }
    }
    pub fn gain(&self) -> &LeastSquares {
        &self.st.ls
    }

    /// Updates the filtered rows only (no least-squares step); composite adaptation uses
    /// this and does its own parameter update. Returns whether a sample was formed.
    pub fn filter(&mut self, y: &Measurement, tau: &[f64]) -> Result<bool, ControlError> {
        self.filter_rows(y, tau)?;
        let formed = self.last_formed;
        self.finish_derived(None);
        Ok(formed)
    }

    /// [`TorqueLs::filter`] with a point-mass payload's derived inertia taken at `theta` (the
    /// composite law's estimate) instead of this estimator's.
    pub fn filter_at(
        &mut self,
        y: &Measurement,
        tau: &[f64],
        theta: &[f64],
    ) -> Result<bool, ControlError> {
        self.filter_rows(y, tau)?;
        let formed = self.last_formed;
        self.finish_derived(Some(theta));
        Ok(formed)
    }

    /// The target less the derived inertia's share at `theta` (this estimator's estimate when
    /// `None`).
    fn finish_derived(&mut self, theta: Option<&[f64]>) {
        let Some(d) = &mut self.derived else {
            return;
        };
        let i_o = self.par.derived_inertia(theta.unwrap_or(&self.st.theta));
        for (i, t) in d.target.iter_mut().enumerate() {
            let mut s = self.yf[i];
            for (k, x) in i_o.iter().enumerate() {
                s -= d.wf[(i, k)] * x;
            }
            *t = s;
        }
    }

    fn filter_rows(&mut self, y: &Measurement, tau: &[f64]) -> Result<(), ControlError> {
        let n = self.model.dof();
        let r = self.par.rigid_count();
        let h = self.cfg.period;
        // The estimated bodies' columns; the other bodies' share with their a priori
        // parameters directly.
        momentum_regressor_of_bodies(
            &self.model,
            &mut self.ws,
            y.q,
            y.qd,
            self.par.body_mask(),
            &mut self.yp,
            &mut self.yr,
            &mut self.p_known,
            &mut self.r_known,
        )?;
        self.par
            .finish_split(&self.yp, &mut self.p_known, &mut self.p_ind);
        self.par
            .finish_split(&self.yr, &mut self.r_known, &mut self.r_ind);
        // The rotors' momentum is known a priori.
        self.model.add_armature_times(y.qd, &mut self.p_known);
        let formed = self.have_prev;
        if formed {
            let a = self.a;
            let fr = self.par.friction();
            for i in 0..n {
                for k in 0..r {
                    let d = self.p_ind[(i, k)] - self.p_prev[(i, k)]
                        + 0.5 * h * (self.r_ind[(i, k)] + self.r_prev[(i, k)]);
                    self.wf[(i, k)] = a * self.wf[(i, k)] + d;
                }
                let mut k = r;
                if fr.viscous {
                    for j in 0..n {
                        let d = if i == j {
                            0.5 * h * (y.qd[i] + self.qd_prev[i])
                        } else {
                            0.0
                        };
                        self.wf[(i, k)] = a * self.wf[(i, k)] + d;
                        k += 1;
                    }
                }
                if fr.coulomb {
                    for j in 0..n {
                        let d = if i == j {
                            0.5 * h * (sign(y.qd[i]) + sign(self.qd_prev[i]))
                        } else {
                            0.0
                        };
                        self.wf[(i, k)] = a * self.wf[(i, k)] + d;
                        k += 1;
                    }
                }
                let known = self.p_known[i] - self.p_known_prev[i]
                    + 0.5 * h * (self.r_known[i] + self.r_known_prev[i]);
                self.yf[i] = a * self.yf[i] + h * tau[i] - known;
                self.tf[i] = a * self.tf[i] + h * tau[i];
                if let Some(d) = &mut self.derived {
                    for k in 0..6 {
                        let c = d.first + k;
                        let inc = self.yp[(i, c)] - d.p_prev[(i, k)]
                            + 0.5 * h * (self.yr[(i, c)] + d.r_prev[(i, k)]);
                        d.wf[(i, k)] = a * d.wf[(i, k)] + inc;
                    }
                }
            }
        }
        if let Some(d) = &mut self.derived {
            for i in 0..n {
                for k in 0..6 {
                    d.p_prev[(i, k)] = self.yp[(i, d.first + k)];
                    d.r_prev[(i, k)] = self.yr[(i, d.first + k)];
                }
            }
        }
        self.last_formed = formed;
        self.p_prev.copy_from(&self.p_ind);
        self.r_prev.copy_from(&self.r_ind);
        self.p_known_prev.copy_from_slice(&self.p_known);
        self.r_known_prev.copy_from_slice(&self.r_known);
        self.qd_prev.copy_from_slice(y.qd);
        self.have_prev = true;
        Ok(())
    }
}

impl Estimator for TorqueLs {
    fn name(&self) -> &str {
        "torque-ls"
    }
    fn update(&mut self, y: &Measurement, tau: &[f64]) -> Result<(), ControlError> {
        super::check_sample(self.model.dof(), y, tau)?;
        if !super::finite_sample(y, tau) {
            self.gap();
            return Ok(());
        }
        if self.filter(y, tau)? {
            let target = match &self.derived {
                Some(d) => &d.target[..],
                None => &self.yf[..],
            };
            let ms = self.tf.iter().map(|x| x * x).sum::<f64>() / self.tf.len() as f64;
            self.st.ls.set_row_scale(ms);
            let restart = self.st.step(
                &self.wf,
                target,
                self.cfg.period,
                &self.cfg.bounds,
                &self.par,
            );
            if restart {
                Estimator::restart(self);
            }
        }
        Ok(())
    }
    ls_estimator_accessors!();
    fn rows(&self) -> Option<(&DMatrix<f64>, &[f64])> {
        Some(TorqueLs::rows(self))
    }

    fn restart(&mut self) {
        self.st.restart();
        self.wf.fill(0.0);
        self.yf.fill(0.0);
        self.tf.fill(0.0);
        self.have_prev = false;
        if let Some(d) = &mut self.derived {
            d.wf.fill(0.0);
            d.target.fill(0.0);
        }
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
