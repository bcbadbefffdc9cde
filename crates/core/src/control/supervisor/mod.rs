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
//!
//! Parts, each with its own settings and state, wired here: `ModeMachine` (modes, dwell,
//! hand-over of the estimate, identification phase), `Blend` (the torque blend),
//! `ChangeSignals` (the detection signal and its change detector), `Stationarity` (the
//! convergence gates), `SwitchBack` (check instants, criterion, hold) and `EventQueue`.
//!
//! [`ChangeDetector`]: crate::control::ChangeDetector
//! [`SwitchCriterion`]: crate::control::SwitchCriterion

mod blend;
mod config;
mod detection;
mod events;
mod modes;
mod stationarity;
mod switch_back;

pub use config::{
    DetectionSignal, HandBack, IdentificationPhase, Mode, SafeModeExit,
    Stationarity as StationarityMeasure, SupervisorConfig,
};

use blend::{Blend, BlendConfig};
use config::config_error;
use detection::{ChangeSignals, Residual, SignalConfig};
use events::{EventQueue, Reason, Record};
use modes::{ModeConfig, ModeMachine};
use stationarity::{Stationarity, StationarityConfig};
use switch_back::{Evidence, SwitchBack, SwitchBackConfig};

use super::{
    AdaptiveLaw, AppliedTorque, ControlError, Controller, ControllerCounters, ControllerEvent,
    DetectorConfig, Measurement, Pd, Reference,
};
use crate::estimation::{Estimator, Parameterization};
use crate::model::Model;

/// The supervisor: PD regulator + estimator, adaptive law, monitor.
pub struct Supervisor {
    pd: Pd,
    estimator: Box<dyn Estimator>,
    adaptive: Box<dyn AdaptiveLaw>,
    name: String,
    modes: ModeMachine,
    blend: Blend,
    signals: ChangeSignals,
    stationarity: Stationarity,
    switch_back: SwitchBack,
    events: EventQueue,
    step_index: u64,
    applied: AppliedTorque,
    /// Switch to PD at the next step: the guard's safe mode ended ([`Controller::sensor_gap`]).
    resume_in_pd: bool,
    safe_mode_exit: SafeModeExit,
    /// The estimate reported ([`Controller::estimate`]): the one in use, a payload's
    /// projected onto the physically consistent payloads (refreshed every step).
    reported: Vec<f64>,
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
        match adaptive.parameterization() {
            Some(a) if a.names() == par.names() => {}
            Some(a) => {
                return Err(config_error(
                    "adaptive.estimate",
                    format!("{:?}", a.names()),
                    &format!("the estimator's parameters {:?}", par.names()),
                ))
            }
            None => {
                return Err(config_error(
                    "adaptive",
                    "no estimate".into(),
                    "an adaptive law",
                ))
            }
        }
        cfg.check(n, p)?;
        let name = format!(
            "supervisor({}+{}, {})",
            pd.name(),
            estimator.name(),
            adaptive.name()
        );
        Ok(Self {
            modes: ModeMachine::new(ModeConfig::of(&cfg)),
            blend: Blend::new(BlendConfig::of(&cfg), n),
            signals: ChangeSignals::new(
                SignalConfig::of(&cfg, par.rigid_count()),
                cfg.detector.clone(),
                n,
                p,
            ),
            stationarity: Stationarity::new(
                StationarityConfig::of(&cfg),
                p,
                DetectorConfig {
                    window: cfg.stationarity_window,
                    threshold: crate::control::Threshold::Factor,
                    ..cfg.detector.clone()
                },
            ),
            switch_back: SwitchBack::new(SwitchBackConfig::of(&cfg), model, par),
            events: EventQueue::default(),
            step_index: 0,
            applied: AppliedTorque::new(n),
            resume_in_pd: false,
            safe_mode_exit: cfg.safe_mode_exit,
            reported: estimator.consistent_estimate().to_vec(),
            name,
            pd,
            estimator,
            adaptive,
        })
    }

    pub fn mode(&self) -> Mode {
        self.modes.mode()
    }
    /// Switches so far: (to PD, to adaptive).
    pub fn switches(&self) -> (u64, u64) {
        self.modes.switches()
    }
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }
    pub fn adaptive(&self) -> &dyn AdaptiveLaw {
        self.adaptive.as_ref()
    }
    /// The blending weight of the current mode's torque (1 outside a blend).
    pub fn blend_weight(&self) -> f64 {
        self.blend.weight()
    }

    /// The estimator is paused (adaptive mode, outside a blend, with a law that identifies).
    fn paused(&self) -> bool {
        self.modes.pausing() && !self.blend.active() && self.adaptive.prediction_error().is_some()
    }

    /// After the mode machine switched at `t` away from `from`: the blend starts, the
    /// switch-back hold and window, the detector and the reference estimate start again.
    fn restart_parts(&mut self, t: f64, from: Mode) {
        self.blend.start(from, t);
        self.switch_back.restart();
        self.stationarity.restart();
        self.signals.restart();
    }

    fn record(&self, t: f64, from: Mode, to: Mode, reason: Reason, limit: f64) -> Record {
        Record {
            t,
            from,
            to,
            reason,
            signal: self.signals.value(),
            threshold: self.signals.threshold(),
            spread_ratio: self.stationarity.spread_ratio(),
            residual_ratio: self.stationarity.residual_ratio(),
            criterion: self.switch_back.value(),
            limit,
        }
    }

    /// Adaptive -> PD, bumpless: the PD integrator takes the adaptive torque `tau`.
    fn enter_pd(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &[f64],
        reason: Reason,
    ) -> Result<(), ControlError> {
        let rec = self.record(t, Mode::Adaptive, Mode::Pd, reason, f64::NAN);
        self.pd.match_torque(y, r, tau)?;
        let paused = self.paused();
        let from = self.modes.hand_to_pd(
            t,
            self.estimator.as_mut(),
            self.adaptive.as_mut(),
            paused,
            reason == Reason::ChangeDetected,
        );
        self.restart_parts(t, from);
        self.events.push(rec);
        Ok(())
    }

    fn enter_adaptive(&mut self, t: f64, limit: f64, gain_limit: f64) {
        let rec = self.record(t, Mode::Pd, Mode::Adaptive, Reason::Converged, limit);
        let from = self.modes.hand_to_adaptive(
            t,
            self.estimator.as_ref(),
            self.adaptive.as_mut(),
            gain_limit,
        );
        self.restart_parts(t, from);
        let quiet = self.stationarity.residual_mean();
        let rows = self.estimator.prediction_error_rows().len();
        if self.signals.arm_at_switch(quiet, rows) {
            self.stationarity.set_quiet();
        }
        self.events.push(rec);
    }

    /// `reported` = the estimate in use, consistent (the estimator's own consistent one; the
    /// adaptive law's projected here: the law adapts its unconstrained estimate, projected
    /// only when it takes one over).
    fn refresh_reported(&mut self) {
        match self.modes.mode() {
            Mode::Pd => self
                .reported
                .copy_from_slice(self.estimator.consistent_estimate()),
            Mode::Adaptive => {
                self.reported.copy_from_slice(self.adaptive.theta());
                self.switch_back
                    .parameterization()
                    .project_payload(&mut self.reported);
            }
        }
    }

    /// The estimator's gate restarted the identification (its rows refused beyond the
    /// gate's persistence) or gave back the estimate of before a restart: the switch-back's
    /// evidence starts over.
    fn gate_acted(&mut self, t: f64, reason: Reason) {
        let mode = self.modes.mode();
        let rec = self.record(t, mode, mode, reason, f64::NAN);
        self.stationarity.restart();
        self.switch_back.restart();
        self.events.push(rec);
    }

    fn supervise(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &[f64],
        resid: f64,
    ) -> Result<(), ControlError> {
        let in_mode = self.modes.in_mode(t);
        self.stationarity.push_residual(resid);
        if std::mem::take(&mut self.resume_in_pd) && self.modes.mode() == Mode::Adaptive {
            return self.enter_pd(t, y, r, tau, Reason::SafeMode);
        }
        match self.modes.mode() {
            Mode::Adaptive => {
                self.signals.push();
                if self
                    .modes
                    .identification_over(in_mode, self.adaptive.as_mut())
                {
                    let rec = self.record(
                        t,
                        Mode::Adaptive,
                        Mode::Adaptive,
                        Reason::IdentificationDone,
                        f64::NAN,
                    );
                    self.events.push(rec);
                }
                let dwelt = self.modes.dwelt_adaptive(in_mode);
                if !self.signals.armed() {
                    if dwelt {
                        self.signals.arm();
                        self.stationarity.set_quiet();
                    }
                } else if self.signals.alarm() {
                    if dwelt {
                        self.enter_pd(t, y, r, tau, Reason::ChangeDetected)?;
                    }
                } else {
                    self.stationarity.follow_quiet();
                }
            }
            Mode::Pd => {
                // What a tolerance-sized mismatch leaves in the estimator's rows: the floor of
                // the PD-mode residual gate (the only reader; the dwell fills its window).
                self.stationarity.push_floor(detection::tolerance_residual(
                    self.estimator.rows(),
                    self.stationarity.tolerance(),
                ));
                if !self.switch_back.due(self.step_index) {
                    return Ok(());
                }
                self.stationarity.snapshot(self.estimator.estimate());
                if self.modes.within_pd_dwell(in_mode) || !self.stationarity.filled() {
                    return Ok(());
                }
                let gates = self.stationarity.gates(
                    self.estimator.rows(),
                    (self.estimator.gain(), self.estimator.covariance_time()),
                );
                let evidence = Evidence {
                    theta: self.estimator.estimate(),
                    gain: self.estimator.gain(),
                    sigma: self.stationarity.residual_mean(),
                    covariance_time: self.estimator.covariance_time(),
                    e: self.signals.e(),
                    ed: self.signals.ed(),
                    mismatch: self.stationarity.mismatch(),
                    law: self.adaptive.structure(),
                };
                if let Some(limit) = self.switch_back.check(gates, y, r, &evidence)? {
                    let scale = self.switch_back.excursion_scale(y, &evidence)?;
                    self.enter_adaptive(t, limit, scale);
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
        super::check_step(self.signals.e().len(), y, r, tau)?;
        let applied = self.applied.get(y);
        let paused = self.paused();
        if let Some(a) = applied {
            if !paused {
                let before = self.estimator.gate_counters();
                self.estimator.update(y, a)?;
                let after = self.estimator.gate_counters();
                if after.restarts != before.restarts {
                    self.gate_acted(t, Reason::RowsRefused);
                }
                if after.restores != before.restores {
                    self.gate_acted(t, Reason::EstimateRestored);
                }
            }
        }
        self.signals.servo_errors(y, r);
        match self.modes.mode() {
            Mode::Pd => self.pd.step(t, y, r, tau)?,
            Mode::Adaptive => self.adaptive.step(t, y, r, tau)?,
        }
        if let Some((from, x)) = self.blend.begin(t) {
            let old = self.blend.old_torque();
            match from {
                Mode::Pd => self.pd.step(t, y, r, old)?,
                Mode::Adaptive => self.adaptive.step(t, y, r, old)?,
            }
            self.blend.mix(x, tau);
        }
        let src = Residual::new(paused, self.estimator.as_ref(), self.adaptive.as_ref());
        let resid = src.value;
        self.signals.update(t, y.qd, self.modes.mode(), &src);
        self.supervise(t, y, r, tau, resid)?;
        self.step_index += 1;
        self.applied.record(tau);
        self.refresh_reported();
        Ok(())
    }

    fn reset(&mut self) {
        self.pd.reset();
        self.estimator.reset();
        self.adaptive.reset();
        self.adaptive.set_gain_scale(1.0);
        self.signals.reset();
        self.stationarity.reset();
        self.switch_back.reset();
        self.modes.reset();
        self.blend.reset();
        self.step_index = 0;
        self.applied.forget();
        self.resume_in_pd = false;
        self.events.reset();
        self.refresh_reported();
    }

    fn sensor_gap(&mut self, safe_mode: bool) {
        self.estimator.gap();
        self.adaptive.sensor_gap(safe_mode);
        self.pd.sensor_gap(safe_mode);
        self.applied.forget();
        // The safe mode steered the arm; with `SafeModeExit::Pd` the arm goes to the robust
        // mode (not a detection: the estimator keeps its gain).
        self.resume_in_pd = safe_mode
            && self.safe_mode_exit == SafeModeExit::Pd
            && self.modes.mode() == Mode::Adaptive;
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
        c.extend(self.switch_back.parameterization().estimate_columns());
        c.push(("gain_norm".into(), "1".into()));
        c.push(("prediction_error".into(), "1".into()));
        c
    }

    fn view(&self, out: &mut [f64]) {
        out[0] = match self.modes.mode() {
            Mode::Pd => 0.0,
            Mode::Adaptive => 1.0,
        };
        out[1] = self.blend.weight();
        out[2] = self.signals.value();
        let thr = self.signals.threshold();
        out[3] = if thr.is_finite() { thr } else { f64::NAN };
        out[4] = self.stationarity.spread_ratio();
        out[5] = self.switch_back.value();
        let th = self.estimate().unwrap_or(&[]);
        out[6..6 + th.len()].copy_from_slice(th);
        let b = 6 + th.len();
        out[b] = self.estimator.gain_norm();
        out[b + 1] = self.estimator.prediction_error();
    }

    fn parameterization(&self) -> Option<&Parameterization> {
        Some(self.switch_back.parameterization())
    }

    /// The estimate in use (the estimator's in PD mode, the adaptive law's in adaptive
    /// mode), a payload's projected onto the physically consistent payloads.
    fn estimate(&self) -> Option<&[f64]> {
        Some(&self.reported)
    }

    fn poll_event(&mut self) -> Option<ControllerEvent> {
        if let Some(ev) = self.adaptive.poll_event() {
            return Some(ev);
        }
        self.events.poll(self.switch_back.criterion_name())
    }

    fn counters(&self) -> ControllerCounters {
        let mut c = self.adaptive.counters();
        c.add_estimator(self.estimator.as_ref());
        c
    }
}
