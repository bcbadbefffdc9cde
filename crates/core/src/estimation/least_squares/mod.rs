//! Recursive least squares with exponential and bounded-gain forgetting (Eqs. 5.19, 5.36-5.38).
//!
//! Continuous form (the thesis, ERRATA-corrected):
//! `d/dt theta = -Gamma W^T (W theta - y)`, `d/dt Gamma = lambda(t) Gamma - Gamma W^T W Gamma`,
//! with `lambda(t) = lambda0 (1 - ||Gamma|| / k0)` for bounded-gain forgetting.
//!
//! Discretisation (exact for the discrete cost): with `R = Gamma^-1`, one sample of `m` rows
//! `W` over a period `h` gives `R+ = a R + h W^T W` with `a = exp(-lambda_k h)`, i.e. `theta+`
//! minimises `sum_j a^(k-j) h |y_j - W_j theta|^2` plus the forgotten prior. In covariance
//! form (Woodbury): `G = Gamma W^T`, `S = (a / h) I + W G`,
//! `Gamma+ = (Gamma - G S^-1 G^T) / a`, `theta+ = theta - G S^-1 (W theta - y)`.
//! `S` is `m x m` (`m = 1` for the energy model, `n` for the torque model) and is solved by
//! Cholesky. `Gamma` is kept symmetric (only the lower triangle is computed, then mirrored).
//!
//! The norm in `lambda(t)` is the Frobenius norm, an upper bound of the spectral norm, so
//! `||Gamma||_2 <= ||Gamma||_F <= k0` whenever `lambda0 h <= 1` (checked at construction):
//! from `||Gamma||_F = k0 (1 - eps)` one step grows it by at most `exp(lambda0 eps h)`, and
//! `(1 - eps) exp(eps) <= 1`.

mod forgetting;
mod gate;
#[cfg(test)]
mod tests;
mod update;

pub use forgetting::Forgetting;
pub use gate::{GateConfig, GateCounters, Verdict};

use nalgebra::DMatrix;

use crate::signals::ControlError;

/// Gain configuration, fixed at construction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsGainConfig {
    /// `Gamma(0) = initial I`.
    pub initial: f64,
    pub forgetting: Forgetting,
}

/// The evolving gain of a least-squares estimator and its per-sample update.
#[derive(Clone, Debug)]
pub struct LeastSquares {
    cfg: LsGainConfig,
    gamma: DMatrix<f64>,
    /// `G = Gamma W^T` (p x m), then `H = G L^-T`.
    g: DMatrix<f64>,
    /// `W^T` (p x m, column-major).
    wt: Vec<f64>,
    /// RMS of the innovation `W theta - y` of the last sample, before its update.
    innovation: f64,
    /// The innovation `W theta - y` of the last sample per row (before its update).
    innovation_rows: Vec<f64>,
    /// `S` (m x m), factored in place.
    s: DMatrix<f64>,
    /// `S^-1 e` (m).
    z: Vec<f64>,
    /// `Gamma(0)` diagonal (all `cfg.initial` unless set).
    initial: Vec<f64>,
    /// Forgetting rate used in the last update.
    lambda: f64,
    norm: f64,
    /// Updates skipped because `S` was not positive definite.
    skipped: u64,
    restarts: u64,
    /// The innovation gate, when the owner set one ([`LeastSquares::set_gate`]).
    gate: Option<gate::Gate>,
    /// The gate's verdict on the last sample (`Accept` without a gate).
    verdict: Verdict,
    /// The next sample's row size ([`LeastSquares::set_row_scale`]).
    row_scale: f64,
}

impl LeastSquares {
    /// `p` parameters, `m` rows per sample.
    pub fn new(cfg: LsGainConfig, p: usize, m: usize) -> Result<Self, ControlError> {
        let bad = |field: &str, value: f64, expected: &str| {
            Err(ControlError::Config {
                field: field.into(),
                value: value.to_string(),
                expected: expected.into(),
            })
        };
        if !(cfg.initial.is_finite() && cfg.initial > 0.0) {
            return bad("gamma0", cfg.initial, "a finite number > 0");
        }
        cfg.forgetting.check(cfg.initial, p)?;
        let mut s = Self {
            cfg,
            gamma: DMatrix::zeros(p, p),
            g: DMatrix::zeros(p, m),
            wt: vec![0.0; p * m],
            innovation: 0.0,
            innovation_rows: vec![0.0; m],
            s: DMatrix::zeros(m, m),
            z: vec![0.0; m],
            initial: vec![cfg.initial; p],
            lambda: 0.0,
            norm: 0.0,
            skipped: 0,
            restarts: 0,
            gate: None,
            verdict: Verdict::Accept,
            row_scale: 0.0,
        };
        s.reset();
        Ok(s)
    }

    /// Gates every later sample by its innovation (module `gate`).
    pub fn set_gate(&mut self, cfg: GateConfig) -> Result<(), ControlError> {
        self.gate = Some(gate::Gate::new(cfg, self.s.nrows())?);
        Ok(())
    }

    /// The size of the next sample's rows for the gate: the mean square per row of what the
    /// rows are before the known share of the model is taken out (the filtered torque, not
    /// the payload's share of it), so that the gate's floor scales with the torque the rows
    /// integrate.
    pub fn set_row_scale(&mut self, mean_square: f64) {
        self.row_scale = mean_square;
    }

    /// The gate's verdict on the last sample (`Accept` without a gate).
    pub fn verdict(&self) -> Verdict {
        self.verdict
    }

    /// The gate's counts (zero without a gate).
    pub fn gate_counters(&self) -> GateCounters {
        self.gate.as_ref().map(|g| g.counters()).unwrap_or_default()
    }

    /// Whether a mean square per row `u` (in the units of `d^2 / m`) is within the gate's
    /// quiet bound, its level or its floor on this sample's rows (period `h`; false without a
    /// gate or before the level is learnt).
    pub(crate) fn gate_quiet(&self, u: f64, h: f64) -> bool {
        self.gate.as_ref().is_some_and(|g| {
            let eps = g.config().relative_floor;
            g.quiet(u, eps * eps * self.row_scale * h)
        })
    }

    /// The gate's `chi2_m(1 - alpha) / m` (`None` without a gate).
    pub(crate) fn gate_bound(&self) -> Option<f64> {
        self.gate.as_ref().map(|g| g.bound())
    }

    /// Whether the gate's quiet level is learnt (false without a gate).
    pub(crate) fn gate_learnt(&self) -> bool {
        self.gate.as_ref().is_some_and(|g| g.learnt())
    }

    /// Whether the gate refuses samples now (false without a gate).
    pub(crate) fn gate_armed(&self) -> bool {
        self.gate.as_ref().is_some_and(|g| g.armed())
    }

    /// The gate's correlation time, s (`None` without a gate).
    pub(crate) fn gate_correlation_time(&self) -> Option<f64> {
        self.gate.as_ref().map(|g| g.config().correlation_time)
    }

    /// Gives back a gain held at a restart (the restart was a fault, module `gate`).
    pub(crate) fn restore(&mut self, gamma: &DMatrix<f64>) {
        self.gamma.copy_from(gamma);
        self.norm = frobenius(&self.gamma);
        self.verdict = Verdict::Accept;
        if let Some(g) = &mut self.gate {
            g.restored();
        }
    }

    /// The gate's verdict on a sample of `d2 = z^T S^-1 z`, `confident` as the gate defines,
    /// recorded in `verdict` (fields apart: the update holds other borrows of `self`).
    /// `row_scale`: the mean square of the sample's rows before any known share is taken
    /// out ([`LeastSquares::set_row_scale`]), which scales the gate's floor.
    fn judge(
        gate: &mut Option<gate::Gate>,
        verdict: &mut Verdict,
        d2: f64,
        confident: bool,
        h: f64,
        row_scale: f64,
    ) -> Verdict {
        *verdict = match gate {
            Some(g) => g.judge(d2, confident, h, h * row_scale),
            None => Verdict::Accept,
        };
        *verdict
    }

    /// Sets a diagonal `Gamma(0)` (e.g. scaled to the parameters' sizes) and resets to it.
    pub fn set_initial_diagonal(&mut self, d: &[f64]) -> Result<(), ControlError> {
        let bad = d.iter().position(|x| !(x.is_finite() && *x > 0.0));
        if d.len() != self.initial.len() || bad.is_some() {
            return Err(ControlError::Config {
                field: format!("gamma0[{}]", bad.unwrap_or(0)),
                value: format!("{d:?}"),
                expected: format!("{} finite entries > 0", self.initial.len()),
            });
        }
        if let Forgetting::BoundedGain { max_norm, .. } = self.cfg.forgetting {
            let f0 = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            if f0 > max_norm {
                return Err(ControlError::Config {
                    field: "gamma0".into(),
                    value: format!("||Gamma(0)||_F = {f0}"),
                    expected: format!("<= k0 = {max_norm}"),
                });
            }
        }
        self.initial.copy_from_slice(d);
        self.reset();
        Ok(())
    }

    /// Round-off can only make `Gamma` lose definiteness through its diagonal first; if a
    /// diagonal entry is no longer positive (or not finite), the gain restarts at `Gamma(0)`
    /// and the event is counted in [`LeastSquares::restarts`].
    fn guard_definiteness(&mut self) {
        let p = self.gamma.nrows();
        let g = self.gamma.as_slice();
        let bad = (0..p).any(|i| {
            let d = g[i * (p + 1)];
            !(d.is_finite() && d > 0.0)
        });
        if bad {
            self.reset_gain();
            self.restarts += 1;
        }
    }

    /// RMS of the innovation `W theta - y` of the last sample (before its update).
    pub fn innovation(&self) -> f64 {
        self.innovation
    }
    /// The innovation `W theta - y` of the last sample, per row (before its update).
    pub fn innovation_rows(&self) -> &[f64] {
        &self.innovation_rows
    }

    /// Times the gain restarted because round-off broke its definiteness.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    fn reset_gain(&mut self) {
        self.gamma.fill(0.0);
        for i in 0..self.initial.len() {
            self.gamma[(i, i)] = self.initial[i];
        }
        self.norm = frobenius(&self.gamma);
        self.lambda = 0.0;
    }

    /// `Gamma = Gamma(0)`, the counts and the gate's learnt level zero.
    pub fn reset(&mut self) {
        self.reset_gain();
        self.skipped = 0;
        self.restarts = 0;
        self.verdict = Verdict::Accept;
        if let Some(g) = &mut self.gate {
            g.reset();
        }
    }
    /// Restarts the gain at `Gamma(0)` (e.g. when a change is detected); the counts and the
    /// gate's learnt level are kept.
    pub fn restart(&mut self) {
        self.reset_gain();
        if let Some(g) = &mut self.gate {
            g.restart();
        }
    }

    pub fn gamma(&self) -> &DMatrix<f64> {
        &self.gamma
    }
    /// `||Gamma||_F`.
    pub fn norm(&self) -> f64 {
        self.norm
    }
    /// Forgetting rate of the last update, 1/s.
    pub fn forgetting_rate(&self) -> f64 {
        self.lambda
    }
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
}

fn frobenius(a: &DMatrix<f64>) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}
