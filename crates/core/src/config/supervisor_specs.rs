//! The switching supervisor's configuration (Chapters 3 and 5), with its defaults; see
//! [`super::specs`] for the conventions.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use super::specs::{AdaptiveSpec, ControllerModelSpec, EstimatorSpec, GainSpec, PdSpec};
use crate::control::{DetectionSignal, HandBack, Mode, SafeModeExit, StationarityMeasure};

/// The switching supervisor: PD + estimator, adaptive law, monitor.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SupervisorSpec {
    /// The mode at `t = 0` (default `pd`, Section 3.4).
    pub start: Mode,
    /// Torque blending window after a switch, s (default 0.05; 0: switch at once).
    pub blend: f64,
    /// Which estimate the estimator continues from after adaptive -> PD: `estimator` (its
    /// own, default) or `adaptive`.
    pub hand_back: HandBack,
    /// In adaptive mode, pause the estimator when the law identifies by itself (composite):
    /// the law's prediction error feeds the detector and its estimate is handed back
    /// (default true).
    pub pause_estimator: bool,
    /// The mode after the measurement guard's safe mode ends in adaptive mode: `keep`
    /// (default) or `pd` (docs/FAULTS.md).
    pub safe_mode_exit: SafeModeExit,
    /// The a priori model (PD gravity compensation, estimator, adaptive law, criterion).
    pub model: ControllerModelSpec,
    pub pd: PdSpec,
    pub estimator: EstimatorSpec,
    /// The law of the adaptive mode; its `estimate` and `friction` are the estimator's (the
    /// hand-over passes the whole vector) and its `model`, when left at the default, the
    /// supervisor's.
    pub adaptive: AdaptiveSpec,
    pub detection: DetectionSpec,
    pub switch_back: SwitchBackSpec,
    /// Identification phase after PD -> adaptive (Section 6.1.3).
    pub identification: IdentificationSpec,
}

impl Default for SupervisorSpec {
    fn default() -> Self {
        Self {
            start: Mode::Pd,
            blend: 0.05,
            hand_back: HandBack::Estimator,
            pause_estimator: true,
            safe_mode_exit: SafeModeExit::Keep,
            model: ControllerModelSpec::default(),
            pd: PdSpec::default(),
            estimator: EstimatorSpec::default(),
            adaptive: AdaptiveSpec::default(),
            detection: DetectionSpec::default(),
            switch_back: SwitchBackSpec::default(),
            identification: IdentificationSpec::default(),
        }
    }
}

/// The detection threshold's rule (`controller.detection.threshold`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ThresholdKind {
    /// `factor` times the baseline (the thesis's relative threshold).
    #[default]
    Factor,
    /// The baseline plus the quiet spread at the stated `false_alarm_rate`.
    FalseAlarmRate,
}

/// Abrupt-change detection (adaptive -> PD).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DetectionSpec {
    /// Default `reference-residual`: the prediction error's rows against a reference
    /// estimate that lags the adaptive one, rows of reversing joints left out
    /// (docs/SUPERVISOR.md).
    pub signal: DetectionSignal,
    /// Moving-average window, s. Default: for the prediction-error signals a quarter of the
    /// rows' filter time constant, `1 / (4 lambda_f)` (8 ms at `filter_hz` = 5; at least one
    /// control period): the rows are already low-passed at `lambda_f`, so a longer average
    /// barely lowers their noise and only delays the alarm (docs/SUPERVISOR.md); 0.05 for
    /// `tracking`, which is not filtered.
    pub window: Option<f64>,
    /// How the alarm threshold follows the residual's quiet level (default `factor`).
    pub threshold: ThresholdKind,
    /// `threshold = "factor"`: alarm above `factor` x baseline (default 4)...
    pub factor: f64,
    /// `threshold = "false-alarm-rate"`: the stated rate of false alarms on a quiet residual,
    /// per hour (default 0.01: one in 100 h); the threshold is the baseline plus `z` times
    /// the window average's quiet spread, `z` the normal quantile of `rate window / 3600`.
    pub false_alarm_rate: f64,
    /// ...and above this floor (default `1.5e-3 max(lambda)` for `tracking`, 0 else).
    pub floor: Option<f64>,
    /// Baseline time constant, s (default 1).
    pub baseline_time: f64,
    /// The mismatch per parameter below which the reference residual never alarms (the
    /// floor is what it leaves in the rows). Default (`[]`): the precision derived for the
    /// arm, 2 % of the payload it is sized for by unit (docs/DEFAULTS.md), whatever
    /// `controller.switch_back.tolerance` says (measured: docs/SUPERVISOR.md).
    pub floor_tolerance: GainSpec,
    /// Time constant of the reference estimate of `reference-residual`, s (default 1).
    pub reference_time: f64,
    /// `reference-residual`: a joint's row is left out while its speed is below this, rad/s
    /// or m/s (default 0.05; 0: never)...
    pub reversal_speed: f64,
    /// ...and for this long after, s (default 0.1).
    pub reversal_hold: f64,
    /// Minimum time in adaptive mode before detection is armed, s (default 1).
    pub dwell: f64,
    /// `Lambda` of the tracking residual, rad/s per joint (default: the adaptive law's
    /// `lambda`).
    pub lambda: Option<Vec<f64>>,
}

impl Default for DetectionSpec {
    fn default() -> Self {
        Self {
            signal: DetectionSignal::ReferenceResidual,
            window: None,
            threshold: ThresholdKind::Factor,
            factor: 4.0,
            false_alarm_rate: 0.01,
            floor: None,
            baseline_time: 1.0,
            floor_tolerance: GainSpec::default(),
            reference_time: 1.0,
            reversal_speed: 0.05,
            reversal_hold: 0.1,
            dwell: 1.0,
            lambda: None,
        }
    }
}

/// The switch-back criterion (PD -> adaptive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum CriterionKind {
    /// The held-estimate ultimate bound (sound; the default, docs/SUPERVISOR.md).
    UltimateBound,
    /// The held-estimate bound on the peak, the present error's transient included.
    PeakBound,
    /// Eq. 5.34 as written.
    Thesis,
    /// Stationarity alone.
    None,
}

/// Switch back (PD -> adaptive).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SwitchBackSpec {
    /// Default `ultimate-bound`.
    pub criterion: CriterionKind,
    /// Minimum time in PD mode, s (default 2).
    pub dwell: f64,
    /// Stationarity window, s (default 1).
    pub window: f64,
    /// Largest movement of each parameter over the window. Default (empty): 2 % of the
    /// payload the arm is sized for, by unit ([`super::default_tolerance`]).
    pub tolerance: GainSpec,
    /// `parameters` (default): each parameter against its tolerance (the thesis's);
    /// `parameters-or-noise`: against the larger of its tolerance and its estimate's noise;
    /// `torque`: the movement judged by its effect on the predicted torque.
    pub stationarity: StationarityMeasure,
    /// Mean prediction error at most this many times its quiet level (default 3; `inf` to
    /// ignore the residual).
    pub residual_factor: f64,
    /// Check period, s (default 0.01).
    pub check_period: f64,
    /// The conditions must hold this long, s (default 0.1).
    pub hold: f64,
    /// Disturbance torque bound per joint, N m (default 0).
    pub disturbance_bound: Option<Vec<f64>>,
    /// Ultimate bound: largest predicted servo error, rad (default 0.05).
    pub servo_tolerance: f64,
    /// Ultimate bound: the mismatch torque at this many standard deviations of the estimate
    /// (default 2).
    pub confidence: f64,
    /// Thesis: switch when `Vdot <= vdot_max` (default 0).
    pub vdot_max: f64,
    /// Thesis: `P_A`, `P_B` (default: the adaptive law's, or 1 and 0.01).
    pub p_a: Option<Vec<f64>>,
    pub p_b: Option<Vec<f64>>,
}

impl Default for SwitchBackSpec {
    fn default() -> Self {
        Self {
            criterion: CriterionKind::UltimateBound,
            dwell: 2.0,
            window: 1.0,
            tolerance: GainSpec::default(),
            stationarity: StationarityMeasure::Parameters,
            residual_factor: 3.0,
            check_period: 0.01,
            hold: 0.1,
            disturbance_bound: None,
            servo_tolerance: 0.05,
            confidence: 2.0,
            vdot_max: 0.0,
            p_a: None,
            p_b: None,
        }
    }
}

/// The identification phase: adaptation gain x `gain_scale` for `duration` s after PD ->
/// adaptive (default 2 s at 3x, measured better than the direct switch, docs/SUPERVISOR.md;
/// `duration = 0` switches straight to the tracking gain).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct IdentificationSpec {
    /// s (default 2).
    pub duration: f64,
    /// 1 (default 3).
    pub gain_scale: f64,
}

impl Default for IdentificationSpec {
    fn default() -> Self {
        Self {
            duration: 2.0,
            gain_scale: 3.0,
        }
    }
}
