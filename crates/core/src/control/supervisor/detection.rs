//! Adaptive -> PD: the residual the [`ChangeDetector`] watches ([`DetectionSignal`]) and the
//! detector itself.
//!
//! - tracking: `|edot + Lambda e|` (the servo errors `e`, `edot` are kept for the criterion);
//! - residual: the prediction error of the residual's source (the adaptive law's own when the
//!   estimator is paused, else the estimator's);
//! - normalized residual: each row over its quiet RMS ([`RowScales`]);
//! - reference residual: the rows against a lagging reference estimate
//!   ([`ReferenceEstimate`]), without the rows of joints that reverse ([`ReversalMask`]).

use super::{DetectionSignal, Mode, SupervisorConfig};
use crate::control::{AdaptiveLaw, ChangeDetector, DetectorConfig, Measurement, Reference};
use crate::estimation::Estimator;

/// This step's prediction error and where its rows come from: the adaptive law when the
/// estimator is `paused` and the law has its own, else the estimator.
pub(super) struct Residual<'a> {
    paused: bool,
    estimator: &'a dyn Estimator,
    adaptive: &'a dyn AdaptiveLaw,
    /// The prediction error (RMS over the rows).
    pub value: f64,
}

/// `sqrt(sum_k (W_ik tol_k)^2)`: what a mismatch of one tolerance in each parameter,
/// independently, leaves in row `i` of `W theta - y`.
pub(super) fn tolerance_row(w: &nalgebra::DMatrix<f64>, tol: &[f64], i: usize) -> f64 {
    let p = tol.len().min(w.ncols());
    (0..p)
        .map(|k| (w[(i, k)] * tol[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The same over all rows, root mean square (0 without rows).
pub(super) fn tolerance_residual(
    rows: Option<(&nalgebra::DMatrix<f64>, &[f64])>,
    tol: &[f64],
) -> f64 {
    let Some((w, yv)) = rows else { return 0.0 };
    let m = yv.len();
    if m == 0 {
        return 0.0;
    }
    let s: f64 = (0..m).map(|i| tolerance_row(w, tol, i).powi(2)).sum();
    (s / m as f64).sqrt()
}

impl<'a> Residual<'a> {
    pub(super) fn new(
        paused: bool,
        estimator: &'a dyn Estimator,
        adaptive: &'a dyn AdaptiveLaw,
    ) -> Self {
        let value = match (paused, adaptive.prediction_error()) {
            (true, Some(pe)) => pe,
            _ => estimator.prediction_error(),
        };
        Self {
            paused,
            estimator,
            adaptive,
            value,
        }
    }
}

/// Settings, fixed at construction.
#[derive(Clone, Debug)]
pub(super) struct SignalConfig {
    pub signal: DetectionSignal,
    pub period: f64,
    /// `Lambda` of `edot + Lambda e`, per joint.
    pub lambda: Vec<f64>,
    /// Time constant of the rows' mean square in PD mode (the stationarity window), s.
    pub row_time: f64,
    /// Time constant of the reference estimate, s.
    pub reference_time: f64,
    pub reversal_speed: f64,
    pub reversal_hold: f64,
    /// The stationarity tolerance of the rigid-body parameters: the reference residual's
    /// detector never alarms below what a mismatch within it leaves ([`tolerance_residual`];
    /// friction drifts, at reversals above all, and is no payload change).
    pub tolerance: Vec<f64>,
}

impl SignalConfig {
    /// `rigid`: the estimate's rigid-body parameters come first, this many.
    pub(super) fn of(cfg: &SupervisorConfig, rigid: usize) -> Self {
        Self {
            signal: cfg.signal,
            period: cfg.period,
            lambda: cfg.lambda.clone(),
            row_time: cfg.stationarity_window,
            reference_time: cfg.reference_time,
            reversal_speed: cfg.reversal_speed,
            reversal_hold: cfg.reversal_hold,
            tolerance: cfg.detection_floor_tolerance
                [..rigid.min(cfg.detection_floor_tolerance.len())]
                .to_vec(),
        }
    }
}

/// Each prediction-error row's quiet RMS ([`DetectionSignal::NormalizedResidual`]).
#[derive(Clone, Debug)]
pub(super) struct RowScales {
    /// Mean square of each row, following the PD mode's rows.
    row_ms: Vec<f64>,
    /// Each row's quiet RMS, frozen at the switch to adaptive.
    row_scale: Vec<f64>,
    len: usize,
}

impl RowScales {
    fn new(n: usize) -> Self {
        Self {
            row_ms: vec![0.0; n],
            row_scale: vec![0.0; n],
            len: 0,
        }
    }

    /// The mean squares follow `rows` with weight `a`.
    fn follow(&mut self, a: f64, rows: &[f64]) {
        for (ms, &z) in self.row_ms.iter_mut().zip(rows) {
            *ms += a * (z * z - *ms);
        }
    }

    /// Freezes the first `m` rows' RMS as their scales; a row with (almost) no noise is
    /// floored at 1e-3 of the largest.
    fn freeze(&mut self, m: usize) {
        let m = m.min(self.row_ms.len());
        let top = self.row_ms[..m]
            .iter()
            .fold(0.0f64, |a, &x| a.max(x))
            .sqrt();
        for (sc, &ms) in self.row_scale.iter_mut().zip(&self.row_ms[..m]) {
            *sc = ms.sqrt().max(1e-3 * top).max(f64::MIN_POSITIVE);
        }
        self.len = m;
    }

    /// The root mean square of `k rows / scale` (`None` before any scale was frozen).
    fn normalized(&self, rows: &[f64], k: f64) -> Option<f64> {
        if self.len == 0 {
            return None;
        }
        let m = self.len.min(rows.len());
        let s: f64 = rows[..m]
            .iter()
            .zip(&self.row_scale[..m])
            .map(|(&z, &sc)| (k * z / sc).powi(2))
            .sum();
        Some((s / m as f64).sqrt())
    }

    fn reset(&mut self) {
        self.row_ms.fill(0.0);
        self.len = 0;
    }
}

/// The last time each joint was slower than `speed` (measured), and whether its path was
/// then planned slow too (within `hold`); its row is left out for `hold` after a planned
/// reversal. A reversal the trajectory plans is where Coulomb friction's `sign(qd)` model
/// fails (the joint may stick; the filtered rows remember it for a few filter time
/// constants); a reversal it does not plan is the arm leaving its path, which is what the
/// detector is for (masked on the measured velocity alone, a payload that swung the wrist
/// through zero hid itself). The window follows the measured reversal, which lags the
/// planned one by the tracking error.
#[derive(Clone, Debug)]
pub(super) struct ReversalMask {
    speed: f64,
    hold: f64,
    slow_since: Vec<f64>,
    planned_since: Vec<f64>,
    planned: Vec<bool>,
}

impl ReversalMask {
    /// No joint has been slow yet.
    fn reset(&mut self) {
        self.slow_since.fill(f64::NEG_INFINITY);
        self.planned_since.fill(f64::NEG_INFINITY);
        self.planned.fill(false);
    }
    fn new(speed: f64, hold: f64, n: usize) -> Self {
        Self {
            speed,
            hold,
            slow_since: vec![f64::NEG_INFINITY; n],
            planned_since: vec![f64::NEG_INFINITY; n],
            planned: vec![false; n],
        }
    }

    /// `qd` measured, `ed = qd_d - qd` (so the planned velocity is `qd + ed`).
    fn update(&mut self, t: f64, qd: &[f64], ed: &[f64]) {
        for (i, (&v, &dv)) in qd.iter().zip(ed).enumerate() {
            if (v + dv).abs() < self.speed {
                self.planned_since[i] = t;
            }
            if v.abs() < self.speed {
                self.slow_since[i] = t;
                self.planned[i] = t - self.planned_since[i] < self.hold;
            }
        }
    }

    /// Rows are per joint (`m` rows): the mask applies.
    fn per_joint(&self, m: usize) -> bool {
        m == self.slow_since.len()
    }

    fn masked(&self, t: f64, i: usize) -> bool {
        self.planned[i] && t - self.slow_since[i] < self.hold
    }
}

/// `theta_ref`, following the source's estimate with time constant `reference_time`, set at
/// the first adaptive step after a switch.
#[derive(Clone, Debug)]
pub(super) struct ReferenceEstimate {
    theta_ref: Vec<f64>,
    ready: bool,
}

impl ReferenceEstimate {
    /// `sqrt(|W theta_ref - y|^2 / m)` over the rows `mask` keeps (`None` without rows),
    /// then `theta_ref` follows `theta` with weight `a`.
    fn residual(
        &mut self,
        t: f64,
        (w, yv): (&nalgebra::DMatrix<f64>, &[f64]),
        theta: &[f64],
        mask: &ReversalMask,
        a: f64,
    ) -> Option<f64> {
        let p = self.theta_ref.len().min(w.ncols());
        if !self.ready {
            self.theta_ref[..p].copy_from_slice(&theta[..p]);
            self.ready = true;
        }
        let m = yv.len();
        let per_joint = mask.per_joint(m);
        let mut s2 = 0.0;
        for (i, &yi) in yv.iter().enumerate() {
            if per_joint && mask.masked(t, i) {
                continue;
            }
            let mut z = -yi;
            for k in 0..p {
                z += w[(i, k)] * self.theta_ref[k];
            }
            s2 += z * z;
        }
        for (tr, &th) in self.theta_ref[..p].iter_mut().zip(theta) {
            *tr += a * (th - *tr);
        }
        if m == 0 {
            None
        } else {
            Some((s2 / m as f64).sqrt())
        }
    }
}

/// The detection signal and the detector (state: the servo errors, the signal's own state,
/// the last value).
#[derive(Clone, Debug)]
pub(super) struct ChangeSignals {
    cfg: SignalConfig,
    detector: ChangeDetector,
    e: Vec<f64>,
    ed: Vec<f64>,
    /// `|edot + Lambda e|^2`.
    s2: f64,
    rows: RowScales,
    reference: ReferenceEstimate,
    reversals: ReversalMask,
    value: f64,
    /// The window average of [`tolerance_residual`] (the reference residual's floor), and
    /// its last sample.
    floor: ChangeDetector,
    floor_value: f64,
}

impl ChangeSignals {
    /// `n` joints, `p` estimated parameters.
    pub(super) fn new(cfg: SignalConfig, detector: DetectorConfig, n: usize, p: usize) -> Self {
        Self {
            floor: ChangeDetector::new(detector.clone(), cfg.period),
            floor_value: 0.0,
            detector: ChangeDetector::new(detector, cfg.period),
            e: vec![0.0; n],
            ed: vec![0.0; n],
            s2: 0.0,
            rows: RowScales::new(n),
            reference: ReferenceEstimate {
                theta_ref: vec![0.0; p],
                ready: false,
            },
            reversals: ReversalMask::new(cfg.reversal_speed, cfg.reversal_hold, n),
            value: 0.0,
            cfg,
        }
    }

    /// The servo errors `e = q_d - q`, `edot`, and `|edot + Lambda e|^2`.
    pub(super) fn servo_errors(&mut self, y: &Measurement, r: &Reference) {
        let mut s2 = 0.0;
        for i in 0..self.e.len() {
            self.e[i] = r.q[i] - y.q[i];
            self.ed[i] = r.qd[i] - y.qd[i];
            let s = self.ed[i] + self.cfg.lambda[i] * self.e[i];
            s2 += s * s;
        }
        self.s2 = s2;
    }

    pub(super) fn e(&self) -> &[f64] {
        &self.e
    }

    pub(super) fn ed(&self) -> &[f64] {
        &self.ed
    }

    /// This step's signal in `mode`, from the residual's source (after
    /// [`ChangeSignals::servo_errors`]).
    pub(super) fn update(&mut self, t: f64, qd: &[f64], mode: Mode, src: &Residual) {
        let resid = src.value;
        self.value = match self.cfg.signal {
            DetectionSignal::Tracking => self.s2.sqrt(),
            DetectionSignal::Residual => resid,
            DetectionSignal::NormalizedResidual => self.normalized_residual(mode, src, resid),
            DetectionSignal::ReferenceResidual => self.reference_residual(t, qd, mode, src, resid),
        };
    }

    /// In PD mode: each estimator row's mean square follows the rows (time constant: the
    /// stationarity window). In adaptive mode: the rows (the law's own when the estimator is
    /// paused) divided by their frozen quiet RMS, root mean square (the plain residual when
    /// the run started in adaptive mode and no PD window was seen yet).
    fn normalized_residual(&mut self, mode: Mode, src: &Residual, resid: f64) -> f64 {
        if mode == Mode::Pd {
            let a = (self.cfg.period / self.cfg.row_time).min(1.0);
            self.rows.follow(a, src.estimator.prediction_error_rows());
            return 0.0;
        }
        if self.rows.len == 0 {
            // Started in adaptive mode: no PD window yet, the plain residual.
            return resid;
        }
        let (rows, k) = match (src.paused, src.adaptive.prediction_error_rows()) {
            (true, Some((rows, k))) => (rows, k),
            _ => (src.estimator.prediction_error_rows(), 1.0),
        };
        self.rows.normalized(rows, k).unwrap_or(resid)
    }

    /// In adaptive mode: the rows of the residual's source (the law's when the estimator is
    /// paused) against `theta_ref`, which then follows that source's estimate (the plain
    /// residual when the source has no rows).
    fn reference_residual(
        &mut self,
        t: f64,
        qd: &[f64],
        mode: Mode,
        src: &Residual,
        resid: f64,
    ) -> f64 {
        self.reversals.update(t, qd, &self.ed);
        if mode == Mode::Pd {
            return resid;
        }
        let (rows, theta) = match (src.paused, src.adaptive.prediction_rows()) {
            (true, Some(rows)) => (Some(rows), src.adaptive.theta()),
            _ => (src.estimator.rows(), src.estimator.estimate()),
        };
        let Some(rows) = rows else {
            return resid;
        };
        self.floor_value = tolerance_residual(Some(rows), &self.cfg.tolerance);
        let a = (self.cfg.period / self.cfg.reference_time).min(1.0);
        self.reference
            .residual(t, rows, theta, &self.reversals, a)
            .unwrap_or(resid)
    }

    /// The last signal.
    pub(super) fn value(&self) -> f64 {
        self.value
    }

    /// In adaptive mode: the last signal into the detector (and, for the reference
    /// residual, what the tolerance explains of it into its own window average).
    pub(super) fn push(&mut self) {
        self.detector.push(self.value);
        self.floor.push(self.floor_value);
    }

    pub(super) fn armed(&self) -> bool {
        self.detector.armed()
    }

    /// Arms the detector on the mean of the samples since the switch.
    pub(super) fn arm(&mut self) {
        self.detector.arm();
    }

    /// The detector alarms (without alarm, its baseline follows the average); the
    /// threshold is at least the window average of what a mismatch within the stationarity
    /// tolerance leaves (a change the switch-back could not tell from stationarity is none).
    pub(super) fn alarm(&mut self) -> bool {
        self.detector.check_above(self.floor.mean())
    }

    pub(super) fn threshold(&self) -> f64 {
        self.detector.threshold().max(self.floor.mean())
    }

    /// At the switch to adaptive: with a prediction-error signal, the detector is armed at
    /// once on the quiet level that allowed the switch (`quiet`; 1 for the normalized
    /// residual, whose row scales are frozen over the estimator's `rows` rows); `false` with
    /// the tracking error (its level differs between the modes: learnt over the dwell).
    pub(super) fn arm_at_switch(&mut self, quiet: f64, rows: usize) -> bool {
        if self.cfg.signal == DetectionSignal::Tracking {
            return false;
        }
        // The prediction error's quiet level is the one that allowed the switch: armed at
        // once, so a change inside the dwell is not missed (it switches at the dwell's end).
        let baseline = if self.cfg.signal == DetectionSignal::NormalizedResidual {
            self.rows.freeze(rows);
            1.0
        } else {
            quiet
        };
        self.detector.arm_with(baseline);
        true
    }

    /// After a switch: the detector disarmed, the reference estimate to be set again.
    pub(super) fn restart(&mut self) {
        self.reference.ready = false;
        self.detector.reset();
        self.floor.reset();
        self.floor_value = 0.0;
    }

    /// Back to the initial state.
    pub(super) fn reset(&mut self) {
        self.detector.reset();
        self.floor.reset();
        self.floor_value = 0.0;
        self.rows.reset();
        self.reference.ready = false;
        self.reversals.reset();
        self.s2 = 0.0;
        self.value = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::ReversalMask;

    /// A joint that slows through zero where its path does not (a payload swinging the
    /// wrist) keeps its row; one that reverses where the path does is masked for the hold.
    #[test]
    fn the_reversal_mask_leaves_an_unplanned_reversal_in_the_residual() {
        let mut mask = ReversalMask::new(0.05, 0.1, 2);
        // Joint 0: measured 0.01 rad/s, planned 0.3 (ed = 0.29). Joint 1: both 0.01.
        mask.update(1.0, &[0.01, 0.01], &[0.29, 0.0]);
        assert!(!mask.masked(1.0, 0));
        assert!(mask.masked(1.0, 1));
        // Both fast again: joint 1 stays masked for the hold, then counts.
        mask.update(1.05, &[0.3, 0.3], &[0.0, 0.0]);
        assert!(mask.masked(1.05, 1));
        assert!(!mask.masked(1.11, 1));
        // A planned reversal the arm does not follow (it keeps moving) is not masked; the
        // arm reversing 50 ms after the plan is, for the hold after its own reversal.
        mask.update(2.0, &[0.3, 0.3], &[-0.29, -0.29]);
        assert!(!mask.masked(2.0, 0) && !mask.masked(2.0, 1));
        mask.update(2.05, &[0.01, 0.3], &[0.29, 0.0]);
        assert!(mask.masked(2.05, 0) && mask.masked(2.14, 0) && !mask.masked(2.16, 0));
    }
}
