//! The convergence gates of PD -> adaptive: the estimate's movement over the stationarity
//! window (snapshots at the check instants; the mean of the window's newer half minus the
//! mean of its older half, against a tolerance per parameter) and the prediction error's
//! mean over the window against its quiet level (learnt in adaptive mode, `residual_factor`
//! times at most).

use super::SupervisorConfig;
use crate::control::{ChangeDetector, DetectorConfig};

/// Settings, fixed at construction.
#[derive(Clone, Debug)]
pub(super) struct StationarityConfig {
    /// Largest movement of each estimated parameter over the window.
    pub tolerance: Vec<f64>,
    pub measure: super::config::Stationarity,
    /// Mean prediction error over the window at most this many times its quiet level.
    pub residual_factor: f64,
    /// The control period and the time constant the quiet level follows the mean with, s.
    pub period: f64,
    pub baseline_time: f64,
    /// Snapshots in the window (one per check instant, both ends included).
    pub snapshots: usize,
    /// Standard deviations of the estimate a movement may reach under
    /// `parameters-or-noise` (the criterion's `confidence`; 2 without one).
    pub confidence: f64,
}

impl StationarityConfig {
    pub(super) fn of(cfg: &SupervisorConfig) -> Self {
        let check_every = cfg.check_every();
        Self {
            tolerance: cfg.tolerance.clone(),
            measure: cfg.stationarity,
            residual_factor: cfg.residual_factor,
            period: cfg.period,
            baseline_time: cfg.detector.baseline_time,
            snapshots: ((cfg.stationarity_window / cfg.period / check_every as f64).round()
                as usize)
                .max(1)
                + 1,
            confidence: cfg.criterion.confidence().unwrap_or(2.0),
        }
    }
}

/// State: the snapshot ring, the movement, the prediction error's window average and quiet
/// level, the last ratios.
#[derive(Clone, Debug)]
pub(super) struct Stationarity {
    cfg: StationarityConfig,
    snapshots: Vec<f64>,
    snap_next: usize,
    snap_filled: usize,
    spread: Vec<f64>,
    mismatch: Vec<f64>,
    /// The prediction error's moving average over the window.
    residual_avg: ChangeDetector,
    /// The same of the prediction error a mismatch within the tolerance explains.
    floor_avg: ChangeDetector,
    residual_quiet: Option<f64>,
    spread_ratio: f64,
    residual_ratio: f64,
    /// `covariance`: the factor of `Gamma` and the solve's vector (p x p, p).
    chol: nalgebra::DMatrix<f64>,
    solved: Vec<f64>,
}

/// The chi-square quantile with `p` degrees of freedom at the normal deviate `z` (Wilson and
/// Hilferty 1931: `p (1 - 2/(9p) + z sqrt(2/(9p)))^3`, within 1 % of the tables for p >= 3
/// at z <= 3).
pub(super) fn chi2_quantile(p: usize, z: f64) -> f64 {
    let a = 2.0 / (9.0 * p.max(1) as f64);
    p as f64 * (1.0 - a + z * a.sqrt()).max(0.0).powi(3)
}

impl Stationarity {
    /// `p` estimated parameters; `residual`: the window average's settings (the detector's,
    /// over the stationarity window).
    pub(super) fn new(cfg: StationarityConfig, p: usize, residual: DetectorConfig) -> Self {
        Self {
            snapshots: vec![0.0; cfg.snapshots * p],
            snap_next: 0,
            snap_filled: 0,
            spread: vec![0.0; p],
            mismatch: vec![0.0; p],
            residual_avg: ChangeDetector::new(residual.clone(), cfg.period),
            floor_avg: ChangeDetector::new(residual, cfg.period),
            residual_quiet: None,
            spread_ratio: f64::NAN,
            residual_ratio: f64::NAN,
            chol: nalgebra::DMatrix::zeros(p, p),
            solved: vec![0.0; p],
            cfg,
        }
    }

    /// `covariance`: `sqrt(d^T (2 sigma^2 tau_c Gamma)^-1 d / chi2_p(q))` (at most 1 when the
    /// movement is within the noise); `None` when `Gamma` is not positive definite.
    fn covariance_ratio(&mut self, gain: &nalgebra::DMatrix<f64>, s2: f64) -> Option<f64> {
        let p = self.mismatch.len();
        if gain.nrows() != p || gain.ncols() != p || !(s2 > 0.0 && s2.is_finite()) {
            return None;
        }
        self.chol.copy_from(gain);
        self.chol.scale_mut(s2);
        crate::linalg::cholesky_in_place(&mut self.chol, 1e-14).ok()?;
        self.solved.copy_from_slice(&self.mismatch);
        crate::linalg::cholesky_solve_in_place(&self.chol, &mut self.solved);
        let q: f64 = self
            .solved
            .iter()
            .zip(&self.mismatch)
            .map(|(a, b)| a * b)
            .sum();
        Some((q / chi2_quantile(p, self.cfg.confidence)).sqrt())
    }

    /// Every step: the prediction error into the window average.
    pub(super) fn push_residual(&mut self, resid: f64) {
        self.residual_avg.push(resid);
    }

    /// Every PD-mode step: what a tolerance-sized mismatch leaves of it
    /// ([`super::detection::tolerance_residual`]) into its window average.
    pub(super) fn push_floor(&mut self, floor: f64) {
        self.floor_avg.push(floor);
    }

    /// The stationarity tolerance per parameter.
    pub(super) fn tolerance(&self) -> &[f64] {
        &self.cfg.tolerance
    }

    /// The prediction error's mean over the window.
    pub(super) fn residual_mean(&self) -> f64 {
        self.residual_avg.mean()
    }

    /// The quiet level is the current window mean.
    pub(super) fn set_quiet(&mut self) {
        self.residual_quiet = Some(self.residual_avg.mean());
    }

    /// In adaptive mode without alarm: the quiet level (once set) follows the window mean.
    pub(super) fn follow_quiet(&mut self) {
        if let Some(q) = &mut self.residual_quiet {
            let a = (self.cfg.period / self.cfg.baseline_time).min(1.0);
            *q += a * (self.residual_avg.mean() - *q);
        }
    }

    /// The estimate's movement over the window, after a new snapshot of `theta`:
    /// `mismatch` (signed) and `spread` (its size).
    pub(super) fn snapshot(&mut self, theta: &[f64]) {
        let p = self.spread.len();
        let snap_len = self.cfg.snapshots;
        let b = self.snap_next * p;
        self.snapshots[b..b + p].copy_from_slice(theta);
        self.snap_next = (self.snap_next + 1) % snap_len;
        self.snap_filled = (self.snap_filled + 1).min(snap_len);
        if self.snap_filled < snap_len {
            return;
        }
        // Slots in time order: oldest at snap_next. The movement is the difference of the
        // means of the newer and the older half of the window (robust to the jitter a
        // random disturbance puts on the estimate; a converging estimate still moves).
        let half = snap_len / 2;
        for k in 0..p {
            let (mut old, mut new) = (0.0, 0.0);
            for j in 0..snap_len {
                let v = self.snapshots[((self.snap_next + j) % snap_len) * p + k];
                if j < half {
                    old += v;
                } else if j >= snap_len - half {
                    new += v;
                }
            }
            let d = (new - old) / half.max(1) as f64;
            self.spread[k] = d.abs();
            self.mismatch[k] = d;
        }
    }

    /// The window is full of snapshots (since the last switch).
    pub(super) fn filled(&self) -> bool {
        self.snap_filled >= self.cfg.snapshots
    }

    /// Both gates at a check instant with a full window: the movement within its tolerance
    /// (per parameter, or its effect on the estimator's current rows against a
    /// tolerance-sized mismatch's, [`super::config::Stationarity`]), the window's mean
    /// prediction error within `residual_factor` times its quiet level (no quiet level yet:
    /// ratio 0).
    ///
    /// `(gain, tau_c)`: the estimator's gain `Gamma` and covariance time `tau_c`, with the window's
    /// mean prediction error as `sigma` (`sigma^2 tau_c Gamma` the estimate's covariance).
    pub(super) fn gates(
        &mut self,
        rows: Option<(&nalgebra::DMatrix<f64>, &[f64])>,
        (gain, tau_c): (&nalgebra::DMatrix<f64>, f64),
    ) -> bool {
        let sigma = self.residual_avg.mean();
        let covariance = match self.cfg.measure {
            super::config::Stationarity::Covariance => {
                self.covariance_ratio(gain, 2.0 * sigma * sigma * tau_c)
            }
            _ => None,
        };
        let with_noise = self.cfg.measure == super::config::Stationarity::ParametersOrNoise;
        let c = self.cfg.confidence;
        let per_parameter = || {
            self.spread
                .iter()
                .zip(&self.cfg.tolerance)
                .enumerate()
                .map(|(k, (s, tol))| {
                    let allowed = if with_noise && k < gain.nrows() && sigma.is_finite() {
                        tol.max(c * sigma * (tau_c * gain[(k, k)].max(0.0)).sqrt())
                    } else {
                        *tol
                    };
                    s / allowed
                })
                .fold(0.0, f64::max)
        };
        self.spread_ratio = match (self.cfg.measure, rows) {
            (super::config::Stationarity::Covariance, _) => {
                covariance.unwrap_or_else(per_parameter)
            }
            (super::config::Stationarity::Torque, Some((w, y))) if !y.is_empty() => {
                let p = self.cfg.tolerance.len().min(w.ncols());
                let (mut moved, mut allowed) = (0.0, 0.0);
                for i in 0..y.len() {
                    let z: f64 = (0..p).map(|k| w[(i, k)] * self.mismatch[k]).sum();
                    moved += z * z;
                    allowed += super::detection::tolerance_row(w, &self.cfg.tolerance, i).powi(2);
                }
                if allowed > 0.0 {
                    (moved / allowed).sqrt()
                } else {
                    per_parameter()
                }
            }
            _ => per_parameter(),
        };
        // The quiet level, at least what a mismatch within the tolerance leaves (a quiet
        // level of ideal sensors and an exact model is rounding error).
        let floor = self.floor_avg.mean() / self.cfg.residual_factor;
        self.residual_ratio = match self.residual_quiet {
            Some(q) if q.max(floor) > 0.0 => self.residual_avg.mean() / q.max(floor),
            _ => 0.0,
        };
        self.spread_ratio <= 1.0 && self.residual_ratio <= self.cfg.residual_factor
    }

    /// The estimate's signed movement over the window (the criterion's mismatch).
    pub(super) fn mismatch(&self) -> &[f64] {
        &self.mismatch
    }

    pub(super) fn spread_ratio(&self) -> f64 {
        self.spread_ratio
    }

    pub(super) fn residual_ratio(&self) -> f64 {
        self.residual_ratio
    }

    /// After a switch: an empty window (of snapshots and of the gate's floor, which only the
    /// PD mode fills).
    pub(super) fn restart(&mut self) {
        self.snap_filled = 0;
        self.snap_next = 0;
        self.floor_avg.reset();
    }

    /// Back to the initial state: empty windows, no quiet level, no ratios.
    pub(super) fn reset(&mut self) {
        self.residual_avg.reset();
        self.floor_avg.reset();
        self.residual_quiet = None;
        self.restart();
        self.spread_ratio = f64::NAN;
        self.residual_ratio = f64::NAN;
    }
}
