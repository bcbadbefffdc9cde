//! The switching supervisor of Chapters 3 and 5: the control law `T = Psi u + Phi` of
//! Eq. 3.6 with two modes,
//! - PD (`Psi = I`, `Phi = 0`): the robust regulator of Eq. 5.23, while the on-line
//!   estimator identifies the parameters;
//! - adaptive (`Psi = H_hat`, `Phi = h_hat`, or the Slotine-Li form): the adaptive law,
//!   started from the estimator's estimate.
//!
//! It starts in PD (Section 3.4). The estimator runs in both modes (its prediction error is
//! one of the residuals the monitor can watch, and its estimate stays current).
//!
//! - **adaptive -> PD** when the [`ChangeDetector`] alarms: the moving average of the
//!   residual ([`DetectionSignal`]: the prediction error, against a lagging reference
//!   estimate and without the rows of reversing joints in the default scenario setting, or
//!   `|edot + Lambda e|`) exceeds `max(factor x baseline, floor)`. With the prediction error the detector is armed at the
//!   switch into adaptive mode, its baseline the error's mean over the last PD window (the
//!   quiet level that allowed the switch); with the tracking error it learns its baseline
//!   over the first `dwell_adaptive` seconds. Either way no switch to PD happens before
//!   `dwell_adaptive` (minimum dwell): an alarm inside it switches at its end.
//! - **PD -> adaptive** after at least `dwell_pd` seconds in PD, once, at check instants
//!   (every `check_period`), (1) every estimated parameter moved less than its tolerance
//!   over the last `stationarity_window` seconds (the mean of the window's newer half minus
//!   the mean of its older half), (2) the mean prediction error over that
//!   window is within `residual_factor` of its quiet level (learnt in adaptive mode before
//!   the change; skipped before there is one) and (3) the [`SwitchCriterion`] holds, all
//!   three for `hold` seconds in a row. The estimated mismatch given to the criterion is
//!   the estimate's movement over the window (Eq. 5.34's `P~`) and the estimator's gain
//!   with its mean prediction error (the ultimate bound's covariance).
//!
//! Hand-over: PD -> adaptive passes the estimator's estimate to the adaptive law (which
//! restarts its filters and gains from it), optionally with a raised adaptation gain for an
//! identification phase of `duration` seconds (the thesis's recommendation, Section 6.1.3);
//! adaptive -> PD sets the PD integrator so the PD torque equals the adaptive torque
//! (bumpless), restarts the estimator's gain (a new identification) and, with
//! [`HandBack::Adaptive`], gives it the adaptive law's estimate. Over `blend` seconds after
//! each switch the torque is `w tau_new + (1 - w) tau_old`, `w = 3 r^2 - 2 r^3`,
//! `r = (t - t_switch) / blend`, with both controllers running.
//!
//! Events (switches, the end of the identification phase) are recorded without allocating
//! and formatted when polled.

use nalgebra::DMatrix;

use super::change_detector::{ChangeDetector, DetectorConfig};
use super::switch_criterion::{evaluate, CriterionInput, CriterionWs, SwitchCriterion};
use super::{
    check_gains, AdaptiveLaw, AppliedTorque, ControlError, Controller, ControllerCounters,
    ControllerEvent, Measurement, Pd, Reference,
};
use crate::dynamics::all_terms::{all_terms, AllTermsWs, Terms};
use crate::estimation::{sign, Estimator, Parameterization};
use crate::linalg::cholesky_in_place;
use crate::model::Model;

/// The two modes of Eq. 3.6.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Mode {
    Pd,
    Adaptive,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Pd => "pd",
            Mode::Adaptive => "adaptive",
        }
    }
}

/// Which residual the change detector watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum DetectionSignal {
    /// `|edot + Lambda e|` (Euclidean norm), rad/s.
    Tracking,
    /// The estimator's prediction error (root mean square over its rows).
    Residual,
    /// The prediction error with each row divided by its own quiet level: the RMS of that
    /// row over the last PD window before the switch to adaptive (a whitened residual, so a
    /// change that shows on a joint with little noise, e.g. a wrist, is not drowned by the
    /// noise of a large joint). Its quiet level is 1 by construction.
    NormalizedResidual,
    /// The prediction error of the same rows against a reference estimate `theta_ref` that
    /// follows the adaptive law's (or the running estimator's) estimate with time constant
    /// [`SupervisorConfig::reference_time`]: `sqrt(|W theta_ref - y|^2 / m)`. After an abrupt
    /// change the law's own prediction error decays as the law absorbs the change; this one
    /// stays up for about the reference time, so the window average sees the whole jump.
    ReferenceResidual,
}

/// Which estimate the estimator continues from when the arm comes back to PD.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum HandBack {
    /// Its own (it ran through the adaptive mode).
    Estimator,
    /// The adaptive law's.
    Adaptive,
}

/// The identification phase after a switch to adaptive: the adaptation gain times
/// `gain_scale` for `duration` seconds, then the tracking gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentificationPhase {
    pub duration: f64,
    pub gain_scale: f64,
}

/// Configuration, fixed at construction.
#[derive(Clone, Debug)]
pub struct SupervisorConfig {
    pub period: f64,
    /// `Lambda` of the tracking residual `edot + Lambda e`, rad/s per joint.
    pub lambda: Vec<f64>,
    pub signal: DetectionSignal,
    /// Time constant of the reference estimate of [`DetectionSignal::ReferenceResidual`], s.
    pub reference_time: f64,
    /// Velocity reversals: a joint's row of [`DetectionSignal::ReferenceResidual`] is left
    /// out while `|qd_i| < reversal_speed` and for `reversal_hold` after (Coulomb friction's
    /// `sign(qd)` model does not hold through a reversal, where the joint may stick; the
    /// filtered rows remember it for a few filter time constants). `reversal_speed = 0`:
    /// every row always counts.
    pub reversal_speed: f64,
    pub reversal_hold: f64,
    pub detector: DetectorConfig,
    /// Minimum time in adaptive mode before the detector is armed, s.
    pub dwell_adaptive: f64,
    /// Minimum time in PD mode before switching back, s.
    pub dwell_pd: f64,
    pub stationarity_window: f64,
    /// How often the switch-back conditions are checked, s.
    pub check_period: f64,
    /// Largest movement of each estimated parameter over the window.
    pub tolerance: Vec<f64>,
    /// Mean prediction error over the window at most this many times its quiet level
    /// (`inf`: not used).
    pub residual_factor: f64,
    /// The conditions must hold this long, s.
    pub hold: f64,
    pub criterion: SwitchCriterion,
    /// Disturbance torque bound per joint for the criterion, N m.
    pub disturbance_bound: Vec<f64>,
    /// Torque blending window, s (0: switch at once).
    pub blend: f64,
    pub identification: Option<IdentificationPhase>,
    pub start: Mode,
    pub hand_back: HandBack,
    /// In adaptive mode, pause the estimator when the adaptive law has its own prediction
    /// error (composite adaptation identifies with the same filtered rows): the law's
    /// residual feeds the detector and its estimate is handed back (whatever `hand_back`).
    pub pause_estimator: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Reason {
    ChangeDetected,
    Converged,
    IdentificationDone,
}

/// One switch, with the values that decided it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Record {
    t: f64,
    from: Mode,
    to: Mode,
    reason: Reason,
    signal: f64,
    threshold: f64,
    spread_ratio: f64,
    residual_ratio: f64,
    criterion: f64,
    limit: f64,
}

/// The supervisor: PD regulator + estimator, adaptive law, monitor.
pub struct Supervisor {
    cfg: SupervisorConfig,
    pd: Pd,
    estimator: Box<dyn Estimator>,
    adaptive: Box<dyn AdaptiveLaw>,
    name: String,
    // Criterion model: the estimator's estimate applied to the a priori model.
    model: Model,
    par: Parameterization,
    ws: AllTermsWs,
    h: DMatrix<f64>,
    chol: DMatrix<f64>,
    y_full: DMatrix<f64>,
    k_rigid: DMatrix<f64>,
    k_full: DMatrix<f64>,
    cws: CriterionWs,
    /// The a priori estimate (the model's own parameters).
    theta_prior: Vec<f64>,
    // Monitor state.
    detector: ChangeDetector,
    residual_avg: ChangeDetector,
    residual_quiet: Option<f64>,
    /// Mean square of each prediction-error row, following the PD mode's rows with the
    /// stationarity window as time constant.
    row_ms: Vec<f64>,
    /// Each row's quiet RMS, frozen at the switch to adaptive ([`DetectionSignal::NormalizedResidual`]).
    row_scale: Vec<f64>,
    row_scale_len: usize,
    /// The reference estimate of [`DetectionSignal::ReferenceResidual`] (set at the first
    /// adaptive step after a switch).
    theta_ref: Vec<f64>,
    ref_ready: bool,
    /// Last time each joint was slower than `reversal_speed`.
    slow_since: Vec<f64>,
    snapshots: Vec<f64>,
    snap_len: usize,
    snap_next: usize,
    snap_filled: usize,
    spread: Vec<f64>,
    mismatch: Vec<f64>,
    check_every: u64,
    hold_checks: u32,
    hold_count: u32,
    // Mode state.
    mode: Mode,
    mode_since: f64,
    blend_from: Option<(Mode, f64)>,
    id_phase: bool,
    step_index: u64,
    // Scratch and last values.
    e: Vec<f64>,
    ed: Vec<f64>,
    qdd: Vec<f64>,
    tau_b: Vec<f64>,
    applied: AppliedTorque,
    blend_w: f64,
    signal: f64,
    spread_ratio: f64,
    residual_ratio: f64,
    criterion_value: f64,
    queue: [Option<Record>; 4],
    switches: [u64; 2],
}

impl Supervisor {
    /// `model`: the a priori model (for the criterion's `H_hat` and `K`); the estimator's and
    /// the adaptive law's parameterizations must name the same parameters.
    pub fn new(
        cfg: SupervisorConfig,
        pd: Pd,
        estimator: Box<dyn Estimator>,
        adaptive: Box<dyn AdaptiveLaw>,
        model: Model,
    ) -> Result<Self, ControlError> {
        let n = model.dof();
        let par = estimator.parameterization().clone();
        let p = par.count();
        let bad = |field: &str, value: String, expected: &str| ControlError::Config {
            field: format!("controller.{field}"),
            value,
            expected: expected.into(),
        };
        match adaptive.parameterization() {
            Some(a) if a.names() == par.names() => {}
            Some(a) => {
                return Err(bad(
                    "adaptive.estimate",
                    format!("{:?}", a.names()),
                    &format!("the estimator's parameters {:?}", par.names()),
                ))
            }
            None => return Err(bad("adaptive", "no estimate".into(), "an adaptive law")),
        }
        check_gains("controller.lambda", &cfg.lambda, n, false)?;
        check_gains(
            "controller.disturbance_bound",
            &cfg.disturbance_bound,
            n,
            true,
        )?;
        check_gains("controller.tolerance", &cfg.tolerance, p, false)?;
        let pos = |field: &str, v: f64, zero_ok: bool| {
            if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
                Ok(())
            } else {
                Err(bad(
                    field,
                    v.to_string(),
                    if zero_ok {
                        "a time >= 0 s"
                    } else {
                        "a value > 0"
                    },
                ))
            }
        };
        pos("period", cfg.period, false)?;
        pos("detection.window", cfg.detector.window, false)?;
        pos("detection.factor", cfg.detector.factor, false)?;
        pos("detection.floor", cfg.detector.floor, true)?;
        pos("detection.baseline_time", cfg.detector.baseline_time, false)?;
        pos("detection.reference_time", cfg.reference_time, false)?;
        pos("detection.reversal_speed", cfg.reversal_speed, true)?;
        pos("detection.reversal_hold", cfg.reversal_hold, true)?;
        pos("dwell_adaptive", cfg.dwell_adaptive, true)?;
        pos("dwell_pd", cfg.dwell_pd, true)?;
        pos("switch_back.window", cfg.stationarity_window, false)?;
        pos("switch_back.check_period", cfg.check_period, false)?;
        pos("switch_back.hold", cfg.hold, true)?;
        pos("blend", cfg.blend, true)?;
        if cfg.residual_factor.is_nan() || cfg.residual_factor <= 0.0 {
            return Err(bad(
                "switch_back.residual_factor",
                cfg.residual_factor.to_string(),
                "a factor > 0 (or inf to ignore the residual)",
            ));
        }
        if cfg.blend > cfg.dwell_adaptive.min(cfg.dwell_pd) {
            return Err(bad(
                "blend",
                cfg.blend.to_string(),
                &format!(
                    "at most the shorter dwell time ({} s): a switch must not start inside a blend",
                    cfg.dwell_adaptive.min(cfg.dwell_pd)
                ),
            ));
        }
        if let Some(ph) = &cfg.identification {
            pos("identification.duration", ph.duration, true)?;
            pos("identification.gain_scale", ph.gain_scale, false)?;
        }
        if let SwitchCriterion::Thesis {
            p_a, p_b, lambda, ..
        } = &cfg.criterion
        {
            check_gains("controller.switch_back.p_a", p_a, n, false)?;
            check_gains("controller.switch_back.p_b", p_b, n, false)?;
            check_gains("controller.switch_back.lambda", lambda, n, false)?;
        }
        let check_every = ((cfg.check_period / cfg.period).round() as u64).max(1);
        let snap_len =
            ((cfg.stationarity_window / cfg.period / check_every as f64).round() as usize).max(1)
                + 1;
        let hold_checks = ((cfg.hold / (cfg.period * check_every as f64)).round() as u32).max(1);
        let np = model.n_parameters();
        let name = format!(
            "supervisor({}+{}, {})",
            pd.name(),
            estimator.name(),
            adaptive.name()
        );
        Ok(Self {
            detector: ChangeDetector::new(cfg.detector.clone(), cfg.period),
            residual_avg: ChangeDetector::new(
                DetectorConfig {
                    window: cfg.stationarity_window,
                    ..cfg.detector.clone()
                },
                cfg.period,
            ),
            residual_quiet: None,
            row_ms: vec![0.0; n],
            row_scale: vec![0.0; n],
            row_scale_len: 0,
            theta_ref: vec![0.0; p],
            ref_ready: false,
            slow_since: vec![f64::NEG_INFINITY; n],
            snapshots: vec![0.0; snap_len * p],
            snap_len,
            snap_next: 0,
            snap_filled: 0,
            spread: vec![0.0; p],
            mismatch: vec![0.0; p],
            check_every,
            hold_checks,
            hold_count: 0,
            mode: cfg.start,
            mode_since: 0.0,
            blend_from: None,
            id_phase: false,
            step_index: 0,
            e: vec![0.0; n],
            ed: vec![0.0; n],
            qdd: vec![0.0; n],
            tau_b: vec![0.0; n],
            applied: AppliedTorque::new(n),
            blend_w: 1.0,
            signal: 0.0,
            spread_ratio: f64::NAN,
            residual_ratio: f64::NAN,
            criterion_value: f64::NAN,
            queue: [None; 4],
            switches: [0; 2],
            ws: AllTermsWs::new(&model),
            h: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            y_full: DMatrix::zeros(n, np),
            k_rigid: DMatrix::zeros(n, par.rigid_count()),
            k_full: DMatrix::zeros(n, p),
            cws: CriterionWs::new(n),
            theta_prior: {
                let mut t = vec![0.0; p];
                par.theta_of(&model, &mut t);
                t
            },
            par,
            model,
            name,
            pd,
            estimator,
            adaptive,
            cfg,
        })
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// Switches so far: (to PD, to adaptive).
    pub fn switches(&self) -> (u64, u64) {
        (self.switches[0], self.switches[1])
    }
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }
    pub fn adaptive(&self) -> &dyn AdaptiveLaw {
        self.adaptive.as_ref()
    }
    /// The blending weight of the current mode's torque (1 outside a blend).
    pub fn blend_weight(&self) -> f64 {
        self.blend_w
    }

    /// In PD mode: each estimator row's mean square follows the rows (time constant: the
    /// stationarity window). In adaptive mode: the rows (the law's own when the estimator is
    /// paused) divided by their frozen quiet RMS, root mean square (the plain residual when
    /// the run started in adaptive mode and no PD window was seen yet).
    fn normalized_residual(&mut self, paused: bool, resid: f64) -> f64 {
        if self.mode == Mode::Pd {
            let a = (self.cfg.period / self.cfg.stationarity_window).min(1.0);
            let rows = self.estimator.prediction_error_rows();
            for (ms, &z) in self.row_ms.iter_mut().zip(rows) {
                *ms += a * (z * z - *ms);
            }
            return 0.0;
        }
        let m = self.row_scale_len;
        if m == 0 {
            // Started in adaptive mode: no PD window yet, the plain residual.
            return resid;
        }
        let (rows, k) = match (paused, self.adaptive.prediction_error_rows()) {
            (true, Some((rows, k))) => (rows, k),
            _ => (self.estimator.prediction_error_rows(), 1.0),
        };
        let m = m.min(rows.len());
        let s: f64 = rows[..m]
            .iter()
            .zip(&self.row_scale[..m])
            .map(|(&z, &sc)| (k * z / sc).powi(2))
            .sum();
        (s / m as f64).sqrt()
    }

    /// In adaptive mode: the rows of the residual's source (the law's when the estimator is
    /// paused) against `theta_ref`, which then follows that source's estimate (the plain
    /// residual when the source has no rows).
    fn reference_residual(&mut self, t: f64, qd: &[f64], paused: bool, resid: f64) -> f64 {
        for (since, &v) in self.slow_since.iter_mut().zip(qd) {
            if v.abs() < self.cfg.reversal_speed {
                *since = t;
            }
        }
        if self.mode == Mode::Pd {
            return resid;
        }
        let (rows, theta) = match (paused, self.adaptive.prediction_rows()) {
            (true, Some(rows)) => (Some(rows), self.adaptive.theta()),
            _ => (self.estimator.rows(), self.estimator.estimate()),
        };
        let Some((w, yv)) = rows else {
            return resid;
        };
        let p = self.theta_ref.len().min(w.ncols());
        if !self.ref_ready {
            self.theta_ref[..p].copy_from_slice(&theta[..p]);
            self.ref_ready = true;
        }
        let m = yv.len();
        let per_joint = m == self.slow_since.len();
        let mut s2 = 0.0;
        for (i, &yi) in yv.iter().enumerate() {
            if per_joint && t - self.slow_since[i] < self.cfg.reversal_hold {
                continue;
            }
            let mut z = -yi;
            for k in 0..p {
                z += w[(i, k)] * self.theta_ref[k];
            }
            s2 += z * z;
        }
        let a = (self.cfg.period / self.cfg.reference_time).min(1.0);
        for (tr, &th) in self.theta_ref[..p].iter_mut().zip(theta) {
            *tr += a * (th - *tr);
        }
        if m == 0 {
            resid
        } else {
            (s2 / m as f64).sqrt()
        }
    }

    /// The estimator is paused (adaptive mode, outside a blend, with a law that identifies).
    fn paused(&self) -> bool {
        self.cfg.pause_estimator
            && self.mode == Mode::Adaptive
            && self.blend_from.is_none()
            && self.adaptive.prediction_error().is_some()
    }

    fn push_record(&mut self, r: Record) {
        if let Some(slot) = self.queue.iter_mut().find(|s| s.is_none()) {
            *slot = Some(r);
        }
    }

    fn start_mode(&mut self, t: f64, to: Mode) {
        let from = self.mode;
        self.mode = to;
        self.mode_since = t;
        self.blend_from = if self.cfg.blend > 0.0 {
            Some((from, t + self.cfg.period))
        } else {
            None
        };
        self.hold_count = 0;
        self.snap_filled = 0;
        self.snap_next = 0;
        self.ref_ready = false;
        self.detector.reset();
        self.switches[(to == Mode::Adaptive) as usize] += 1;
    }

    fn record(&self, t: f64, from: Mode, to: Mode, reason: Reason, limit: f64) -> Record {
        Record {
            t,
            from,
            to,
            reason,
            signal: self.signal,
            threshold: self.detector.threshold(),
            spread_ratio: self.spread_ratio,
            residual_ratio: self.residual_ratio,
            criterion: self.criterion_value,
            limit,
        }
    }

    fn enter_pd(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &[f64],
    ) -> Result<(), ControlError> {
        let rec = self.record(
            t,
            Mode::Adaptive,
            Mode::Pd,
            Reason::ChangeDetected,
            f64::NAN,
        );
        self.pd.match_torque(y, r, tau)?;
        if self.cfg.hand_back == HandBack::Adaptive || self.paused() {
            self.estimator.set_estimate(self.adaptive.theta());
        }
        self.estimator.restart();
        self.id_phase = false;
        self.adaptive.set_gain_scale(1.0);
        self.start_mode(t, Mode::Pd);
        self.push_record(rec);
        Ok(())
    }

    fn enter_adaptive(&mut self, t: f64, limit: f64) {
        let rec = self.record(t, Mode::Pd, Mode::Adaptive, Reason::Converged, limit);
        self.adaptive.restart_from(self.estimator.estimate());
        if let Some(ph) = self.cfg.identification {
            if ph.duration > 0.0 {
                self.adaptive.set_gain_scale(ph.gain_scale);
                self.id_phase = true;
            }
        }
        self.start_mode(t, Mode::Adaptive);
        if self.cfg.signal != DetectionSignal::Tracking {
            // The prediction error's quiet level is the one that allowed the switch: armed at
            // once, so a change inside the dwell is not missed (it switches at the dwell's end).
            let quiet = self.residual_avg.mean();
            let baseline = if self.cfg.signal == DetectionSignal::NormalizedResidual {
                self.freeze_row_scales();
                1.0
            } else {
                quiet
            };
            self.detector.arm_with(baseline);
            self.residual_quiet = Some(quiet);
        }
        self.push_record(rec);
    }

    /// Each row's quiet RMS over the PD window that allowed the switch, for
    /// [`DetectionSignal::NormalizedResidual`]; a row with (almost) no noise is floored at
    /// 1e-3 of the largest.
    fn freeze_row_scales(&mut self) {
        let m = self
            .estimator
            .prediction_error_rows()
            .len()
            .min(self.row_ms.len());
        let top = self.row_ms[..m]
            .iter()
            .fold(0.0f64, |a, &x| a.max(x))
            .sqrt();
        for (sc, &ms) in self.row_scale.iter_mut().zip(&self.row_ms[..m]) {
            *sc = ms.sqrt().max(1e-3 * top).max(f64::MIN_POSITIVE);
        }
        self.row_scale_len = m;
    }

    /// The estimate's movement over the window, after a new snapshot: `mismatch` (signed)
    /// and `spread` (its size).
    fn snapshot(&mut self) {
        let p = self.spread.len();
        let th = self.estimator.estimate();
        let b = self.snap_next * p;
        self.snapshots[b..b + p].copy_from_slice(th);
        self.snap_next = (self.snap_next + 1) % self.snap_len;
        self.snap_filled = (self.snap_filled + 1).min(self.snap_len);
        if self.snap_filled < self.snap_len {
            return;
        }
        // Slots in time order: oldest at snap_next. The movement is the difference of the
        // means of the newer and the older half of the window (robust to the jitter a
        // random disturbance puts on the estimate; a converging estimate still moves).
        let half = self.snap_len / 2;
        for k in 0..p {
            let (mut old, mut new) = (0.0, 0.0);
            for j in 0..self.snap_len {
                let v = self.snapshots[((self.snap_next + j) % self.snap_len) * p + k];
                if j < half {
                    old += v;
                } else if j >= self.snap_len - half {
                    new += v;
                }
            }
            let d = (new - old) / half.max(1) as f64;
            self.spread[k] = d.abs();
            self.mismatch[k] = d;
        }
    }

    /// `H_hat` at the measured state with the a priori (`prior`) or the estimator's
    /// parameters, and its Cholesky factor; with `regressor`, also the regressor columns of
    /// the estimated bodies at `self.qdd`. Returns whether `H_hat` is positive definite.
    fn factor_inertia(
        &mut self,
        prior: bool,
        y: &Measurement,
        regressor: bool,
    ) -> Result<bool, ControlError> {
        let theta = if prior {
            &self.theta_prior[..]
        } else {
            self.estimator.estimate()
        };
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

    /// The criterion at the current state with the estimator's estimate.
    fn criterion(
        &mut self,
        y: &Measurement,
        r: &Reference,
    ) -> Result<(f64, bool, f64), ControlError> {
        if self.cfg.criterion == SwitchCriterion::None {
            return Ok((0.0, true, 0.0));
        }
        let n = self.e.len();
        self.qdd.copy_from_slice(y.qdd.unwrap_or(r.qdd));
        // The estimate may not be physically consistent here: then bound with the a priori
        // model's inertia matrix (the plant's H is positive definite; K does not depend on
        // the estimate).
        if !self.factor_inertia(false, y, true)? && !self.factor_inertia(true, y, false)? {
            return Ok((f64::INFINITY, false, f64::NAN));
        }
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
                self.k_full[(i, k + i)] = y.qd[i];
            }
            k += n;
        }
        if fr.coulomb {
            for i in 0..n {
                self.k_full[(i, k + i)] = sign(y.qd[i]);
            }
        }
        let v = evaluate(
            &self.cfg.criterion,
            self.adaptive.structure(),
            &CriterionInput {
                e: &self.e,
                ed: &self.ed,
                qd: y.qd,
                h_hat: &self.h,
                chol: &self.chol,
                k: &self.k_full,
                mismatch: &self.mismatch,
                gain: self.estimator.gain(),
                sigma: self.residual_avg.mean(),
                disturbance: &self.cfg.disturbance_bound,
            },
            &mut self.cws,
        );
        Ok((v.value, v.holds, v.limit))
    }

    fn supervise(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &[f64],
        resid: f64,
    ) -> Result<(), ControlError> {
        let in_mode = t - self.mode_since;
        self.residual_avg.push(resid);
        match self.mode {
            Mode::Adaptive => {
                self.detector.push(self.signal);
                if self.id_phase {
                    if let Some(ph) = self.cfg.identification {
                        if in_mode >= ph.duration {
                            self.adaptive.set_gain_scale(1.0);
                            self.id_phase = false;
                            let rec = self.record(
                                t,
                                Mode::Adaptive,
                                Mode::Adaptive,
                                Reason::IdentificationDone,
                                f64::NAN,
                            );
                            self.push_record(rec);
                        }
                    }
                }
                let dwelt = in_mode + 0.5 * self.cfg.period >= self.cfg.dwell_adaptive;
                if !self.detector.armed() {
                    if dwelt {
                        self.detector.arm();
                        self.residual_quiet = Some(self.residual_avg.mean());
                    }
                } else if self.detector.check() {
                    if dwelt {
                        self.enter_pd(t, y, r, tau)?;
                    }
                } else if let Some(q) = &mut self.residual_quiet {
                    let a = (self.cfg.period / self.cfg.detector.baseline_time).min(1.0);
                    *q += a * (self.residual_avg.mean() - *q);
                }
            }
            Mode::Pd => {
                if !self.step_index.is_multiple_of(self.check_every) {
                    return Ok(());
                }
                self.snapshot();
                if in_mode + 0.5 * self.cfg.period < self.cfg.dwell_pd
                    || self.snap_filled < self.snap_len
                {
                    return Ok(());
                }
                self.spread_ratio = self
                    .spread
                    .iter()
                    .zip(&self.cfg.tolerance)
                    .map(|(s, tol)| s / tol)
                    .fold(0.0, f64::max);
                self.residual_ratio = match self.residual_quiet {
                    Some(q) if q > 0.0 => self.residual_avg.mean() / q,
                    _ => 0.0,
                };
                let mut limit = f64::NAN;
                let gates =
                    self.spread_ratio <= 1.0 && self.residual_ratio <= self.cfg.residual_factor;
                if gates {
                    let (v, holds, l) = self.criterion(y, r)?;
                    self.criterion_value = v;
                    limit = l;
                    self.hold_count = if holds { self.hold_count + 1 } else { 0 };
                } else {
                    self.hold_count = 0;
                }
                if self.hold_count >= self.hold_checks {
                    self.enter_adaptive(t, limit);
                }
            }
        }
        Ok(())
    }
}

impl Controller for Supervisor {
    fn name(&self) -> &str {
        &self.name
    }

    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        super::check_step(self.cfg.lambda.len(), y, r, tau)?;
        let n = tau.len();
        let applied = self.applied.get(y);
        let paused = self.paused();
        if let Some(a) = applied {
            if !paused {
                self.estimator.update(y, a)?;
            }
        }
        let mut s2 = 0.0;
        for i in 0..n {
            self.e[i] = r.q[i] - y.q[i];
            self.ed[i] = r.qd[i] - y.qd[i];
            let s = self.ed[i] + self.cfg.lambda[i] * self.e[i];
            s2 += s * s;
        }
        match self.mode {
            Mode::Pd => self.pd.step(t, y, r, tau)?,
            Mode::Adaptive => self.adaptive.step(t, y, r, tau)?,
        }
        self.blend_w = 1.0;
        if let Some((from, t0)) = self.blend_from {
            let x = ((t - t0) / self.cfg.blend).clamp(0.0, 1.0);
            if x >= 1.0 {
                self.blend_from = None;
            } else {
                match from {
                    Mode::Pd => self.pd.step(t, y, r, &mut self.tau_b)?,
                    Mode::Adaptive => self.adaptive.step(t, y, r, &mut self.tau_b)?,
                }
                let w = x * x * (3.0 - 2.0 * x);
                for i in 0..n {
                    tau[i] = w * tau[i] + (1.0 - w) * self.tau_b[i];
                }
                self.blend_w = w;
            }
        }
        let resid = match (paused, self.adaptive.prediction_error()) {
            (true, Some(pe)) => pe,
            _ => self.estimator.prediction_error(),
        };
        self.signal = match self.cfg.signal {
            DetectionSignal::Tracking => s2.sqrt(),
            DetectionSignal::Residual => resid,
            DetectionSignal::NormalizedResidual => self.normalized_residual(paused, resid),
            DetectionSignal::ReferenceResidual => self.reference_residual(t, y.qd, paused, resid),
        };
        self.supervise(t, y, r, tau, resid)?;
        self.step_index += 1;
        self.applied.record(tau);
        Ok(())
    }

    fn reset(&mut self) {
        self.pd.reset();
        self.estimator.reset();
        self.adaptive.reset();
        self.adaptive.set_gain_scale(1.0);
        self.detector.reset();
        self.residual_avg.reset();
        self.residual_quiet = None;
        self.row_ms.fill(0.0);
        self.row_scale_len = 0;
        self.ref_ready = false;
        self.slow_since.fill(f64::NEG_INFINITY);
        self.blend_w = 1.0;
        self.signal = 0.0;
        self.snap_filled = 0;
        self.snap_next = 0;
        self.hold_count = 0;
        self.mode = self.cfg.start;
        self.mode_since = 0.0;
        self.blend_from = None;
        self.id_phase = false;
        self.step_index = 0;
        self.applied.forget();
        self.queue = [None; 4];
        self.switches = [0; 2];
        self.spread_ratio = f64::NAN;
        self.residual_ratio = f64::NAN;
        self.criterion_value = f64::NAN;
    }

    fn view_columns(&self) -> Vec<(String, String)> {
        let mut c: Vec<(String, String)> = [
            ("mode", "0 PD, 1 adaptive"),
            ("blend", "1"),
            ("detect_signal", "1"),
            ("detect_threshold", "1"),
            ("spread_ratio", "1"),
            ("criterion", "1"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
        c.extend(super::adaptive_computed_torque::estimate_columns(&self.par));
        c.push(("gain_norm".into(), "1".into()));
        c.push(("prediction_error".into(), "1".into()));
        c
    }

    fn view(&self, out: &mut [f64]) {
        out[0] = match self.mode {
            Mode::Pd => 0.0,
            Mode::Adaptive => 1.0,
        };
        out[1] = self.blend_w;
        out[2] = self.signal;
        let thr = self.detector.threshold();
        out[3] = if thr.is_finite() { thr } else { f64::NAN };
        out[4] = self.spread_ratio;
        out[5] = self.criterion_value;
        let th = self.estimate().unwrap_or(&[]);
        out[6..6 + th.len()].copy_from_slice(th);
        let b = 6 + th.len();
        out[b] = self.estimator.gain_norm();
        out[b + 1] = self.estimator.prediction_error();
    }

    fn parameterization(&self) -> Option<&Parameterization> {
        Some(&self.par)
    }

    /// The estimate in use: the estimator's in PD mode, the adaptive law's in adaptive mode.
    fn estimate(&self) -> Option<&[f64]> {
        Some(match self.mode {
            Mode::Pd => self.estimator.estimate(),
            Mode::Adaptive => self.adaptive.theta(),
        })
    }

    fn poll_event(&mut self) -> Option<ControllerEvent> {
        if let Some(ev) = self.adaptive.poll_event() {
            return Some(ev);
        }
        let r = self.queue.iter_mut().find_map(|s| s.take())?;
        let (kind, detail) = match r.reason {
            Reason::ChangeDetected => (
                "switch",
                format!(
                    "from={} to={} reason=change-detected t={:.4} signal={:.6e} threshold={:.6e}",
                    r.from.name(),
                    r.to.name(),
                    r.t,
                    r.signal,
                    r.threshold
                ),
            ),
            Reason::Converged => (
                "switch",
                format!(
                    "from={} to={} reason=converged t={:.4} spread_ratio={:.4} residual_ratio={:.4} criterion={} value={:.6e} limit={:.6e}",
                    r.from.name(),
                    r.to.name(),
                    r.t,
                    r.spread_ratio,
                    r.residual_ratio,
                    self.cfg.criterion.name(),
                    r.criterion,
                    r.limit
                ),
            ),
            Reason::IdentificationDone => (
                "tracking",
                format!("identification phase over at t={:.4}: tracking gain", r.t),
            ),
        };
        Some(ControllerEvent { kind, detail })
    }

    fn counters(&self) -> ControllerCounters {
        let mut c = self.adaptive.counters();
        c.bound_actions += self.estimator.bound_actions();
        c
    }
}
