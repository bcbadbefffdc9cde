//! The supervisor's configuration (fixed at construction) and its checks, and the types it
//! names: the modes, the detection signal, the hand-back, the identification phase.

use crate::control::{check_gains, ControlError, DetectorConfig, SwitchCriterion};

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

/// How the switch-back judges the estimate stationary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Stationarity {
    /// Every parameter's movement over the window within its tolerance (the default: the
    /// thesis's test, measured better than the others, docs/SUPERVISOR.md).
    #[default]
    Parameters,
    /// Every parameter's movement within the larger of its tolerance and `confidence`
    /// standard deviations of the estimate (`sigma^2 tau_c Gamma_kk`, the ultimate bound's
    /// covariance): an estimate that only jitters at the level its data allow is stationary,
    /// one still converging is not. It hands over earlier and less precise estimates
    /// (measured worse, docs/SUPERVISOR.md).
    ParametersOrNoise,
    /// The movement's effect on the predicted torque within what a tolerance-sized mismatch
    /// leaves (`|W delta| <= sqrt(sum_k (W_k tol_k)^2)` over the rows at the check): a
    /// direction the path does not excite may still move.
    Torque,
    /// A test with no tolerance: the movement `d` against its covariance if the estimate
    /// only jitters, `delta^T (2 sigma^2 tau_c Gamma)^-1 delta <= chi2_p(q)`, `q` the normal
    /// probability of the criterion's `confidence` (2 standard deviations: 0.977), the
    /// chi-square quantile by Wilson and Hilferty. A direction the data do not determine
    /// (large `Gamma`) may move; a drift beyond the noise the data allow may not.
    Covariance,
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

/// The mode the supervisor resumes in when the measurement guard's safe mode ends in adaptive
/// mode (docs/FAULTS.md: measured on every fault kind and phase of both arms' cycles).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SafeModeExit {
    /// The mode it was in (default): the guard's reference rejoins the host's, so the
    /// adaptive law does not adapt on the error the safe mode ran up; the cycle's later
    /// changes are detected as without the fault.
    #[default]
    Keep,
    /// PD, the estimator keeping its gain: the robust mode until the switch-back criterion
    /// holds again (a change meanwhile is not detected, PD mode has no monitor).
    Pd,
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
    /// out for `reversal_hold` after its measured velocity was below `reversal_speed`, when its
    /// planned velocity was also below it within `reversal_hold` of that sample (Coulomb
    /// friction's `sign(qd)` model does not hold through a reversal, where the joint may
    /// stick; the filtered rows remember it for a few filter time constants; a reversal the
    /// path does not plan is not masked). `reversal_speed = 0`: every row always counts.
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
    /// The mismatch per parameter below which the reference residual's detector never
    /// alarms (its floor: what such a mismatch leaves in the rows).
    pub detection_floor_tolerance: Vec<f64>,
    /// How the movement is judged against `tolerance`.
    pub stationarity: Stationarity,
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
    /// The mode after the guard's safe mode.
    pub safe_mode_exit: SafeModeExit,
}

pub(super) fn config_error(field: &str, value: String, expected: &str) -> ControlError {
    ControlError::Config {
        field: field.to_string(),
        value,
        expected: expected.into(),
    }
}

impl SupervisorConfig {
    /// Steps between the switch-back check instants.
    pub(super) fn check_every(&self) -> u64 {
        ((self.check_period / self.period).round() as u64).max(1)
    }

    /// Checks every field for `n` joints and `p` estimated parameters.
    pub(super) fn check(&self, n: usize, p: usize) -> Result<(), ControlError> {
        check_gains("detection.lambda", &self.lambda, n, false)?;
        check_gains(
            "switch_back.disturbance_bound",
            &self.disturbance_bound,
            n,
            true,
        )?;
        check_gains("switch_back.tolerance", &self.tolerance, p, false)?;
        check_gains(
            "detection.floor_tolerance",
            &self.detection_floor_tolerance,
            p,
            true,
        )?;
        let pos = |field: &str, v: f64, zero_ok: bool| {
            if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
                Ok(())
            } else {
                Err(config_error(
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
        pos("period", self.period, false)?;
        pos("detection.window", self.detector.window, false)?;
        pos("detection.factor", self.detector.factor, false)?;
        pos("detection.floor", self.detector.floor, true)?;
        pos(
            "detection.baseline_time",
            self.detector.baseline_time,
            false,
        )?;
        pos("detection.reference_time", self.reference_time, false)?;
        pos("detection.reversal_speed", self.reversal_speed, true)?;
        pos("detection.reversal_hold", self.reversal_hold, true)?;
        pos("detection.dwell", self.dwell_adaptive, true)?;
        pos("switch_back.dwell", self.dwell_pd, true)?;
        pos("switch_back.window", self.stationarity_window, false)?;
        pos("switch_back.check_period", self.check_period, false)?;
        pos("switch_back.hold", self.hold, true)?;
        pos("blend", self.blend, true)?;
        if self.residual_factor.is_nan() || self.residual_factor <= 0.0 {
            return Err(config_error(
                "switch_back.residual_factor",
                self.residual_factor.to_string(),
                "a factor > 0 (or inf to ignore the residual)",
            ));
        }
        if self.blend > self.dwell_adaptive.min(self.dwell_pd) {
            return Err(config_error(
                "blend",
                self.blend.to_string(),
                &format!(
                    "at most the shorter dwell time ({} s): a switch must not start inside a blend",
                    self.dwell_adaptive.min(self.dwell_pd)
                ),
            ));
        }
        if let Some(ph) = &self.identification {
            pos("identification.duration", ph.duration, true)?;
            pos("identification.gain_scale", ph.gain_scale, false)?;
        }
        if let SwitchCriterion::Thesis {
            p_a, p_b, lambda, ..
        } = &self.criterion
        {
            check_gains("switch_back.p_a", p_a, n, false)?;
            check_gains("switch_back.p_b", p_b, n, false)?;
            check_gains("switch_back.lambda", lambda, n, false)?;
        }
        Ok(())
    }
}
