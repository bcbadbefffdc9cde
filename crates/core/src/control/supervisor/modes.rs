//! The mode machine of Eq. 3.6: the current mode and since when, the minimum dwell in each
//! mode, the switch counts, and the hand-over of the estimate between the estimator and the
//! adaptive law (with the identification phase after a switch to adaptive).

use super::{HandBack, IdentificationPhase, Mode, SupervisorConfig};
use crate::control::AdaptiveLaw;
use crate::estimation::Estimator;

/// Settings, fixed at construction.
#[derive(Clone, Debug)]
pub(super) struct ModeConfig {
    pub start: Mode,
    /// The control period, s (a dwell is over half a period early, so that it ends on a step).
    pub period: f64,
    /// Minimum time in adaptive mode before a switch to PD, s.
    pub dwell_adaptive: f64,
    /// Minimum time in PD mode before a switch to adaptive, s.
    pub dwell_pd: f64,
    pub hand_back: HandBack,
    pub identification: Option<IdentificationPhase>,
    /// Pause the estimator in adaptive mode when the law has its own prediction error.
    pub pause_estimator: bool,
}

impl ModeConfig {
    pub(super) fn of(cfg: &SupervisorConfig) -> Self {
        Self {
            start: cfg.start,
            period: cfg.period,
            dwell_adaptive: cfg.dwell_adaptive,
            dwell_pd: cfg.dwell_pd,
            hand_back: cfg.hand_back,
            identification: cfg.identification,
            pause_estimator: cfg.pause_estimator,
        }
    }
}

/// State: the mode, the time it started, the identification phase, the switch counts.
#[derive(Clone, Debug)]
pub(super) struct ModeMachine {
    cfg: ModeConfig,
    mode: Mode,
    since: f64,
    id_phase: bool,
    /// The largest adaptation-gain scale since the last hand-over (`f64::INFINITY`: none).
    gain_limit: f64,
    /// (to PD, to adaptive).
    switches: [u64; 2],
}

impl ModeMachine {
    pub(super) fn new(cfg: ModeConfig) -> Self {
        Self {
            mode: cfg.start,
            since: 0.0,
            id_phase: false,
            gain_limit: f64::INFINITY,
            switches: [0; 2],
            cfg,
        }
    }

    pub(super) fn mode(&self) -> Mode {
        self.mode
    }

    /// Time in the current mode at `t`.
    pub(super) fn in_mode(&self, t: f64) -> f64 {
        t - self.since
    }

    /// The adaptive mode's minimum dwell is over (`in_mode` from [`ModeMachine::in_mode`]).
    pub(super) fn dwelt_adaptive(&self, in_mode: f64) -> bool {
        in_mode + 0.5 * self.cfg.period >= self.cfg.dwell_adaptive
    }

    /// Still inside the PD mode's minimum dwell.
    pub(super) fn within_pd_dwell(&self, in_mode: f64) -> bool {
        in_mode + 0.5 * self.cfg.period < self.cfg.dwell_pd
    }

    /// In adaptive mode with the estimator to be paused (outside a blend, and when the law
    /// has its own prediction error: the caller checks those).
    pub(super) fn pausing(&self) -> bool {
        self.cfg.pause_estimator && self.mode == Mode::Adaptive
    }

    /// Switches so far: (to PD, to adaptive).
    pub(super) fn switches(&self) -> (u64, u64) {
        (self.switches[0], self.switches[1])
    }

    /// In adaptive mode, `in_mode` into it: ends the identification phase when its duration
    /// is over (the tracking gain back); `true` when it ended now.
    pub(super) fn identification_over(
        &mut self,
        in_mode: f64,
        adaptive: &mut dyn AdaptiveLaw,
    ) -> bool {
        if self.id_phase {
            if let Some(ph) = self.cfg.identification {
                if in_mode >= ph.duration {
                    adaptive.set_gain_scale(self.gain_limit.min(1.0));
                    self.id_phase = false;
                    return true;
                }
            }
        }
        false
    }

    /// Adaptive -> PD at `t` (after the PD torque was matched to the adaptive one): the
    /// estimator continues from the law's estimate with [`HandBack::Adaptive`] or when it
    /// was `paused`, and restarts its gain when `new_identification` (a detected change; not
    /// after the guard's safe mode, which changed no payload); the identification phase ends.
    /// Returns the mode left.
    pub(super) fn hand_to_pd(
        &mut self,
        t: f64,
        estimator: &mut dyn Estimator,
        adaptive: &mut dyn AdaptiveLaw,
        paused: bool,
        new_identification: bool,
    ) -> Mode {
        if self.cfg.hand_back == HandBack::Adaptive || paused {
            estimator.set_estimate(adaptive.theta());
        }
        if new_identification {
            estimator.restart();
        }
        self.id_phase = false;
        adaptive.set_gain_scale(1.0);
        self.switch_to(t, Mode::Pd)
    }

    /// PD -> adaptive at `t`: the law restarts from the estimator's estimate, with the
    /// identification phase's gain when there is one, every gain scale at most `gain_limit`
    /// until the next switch (the hand-over's excursion limit,
    /// `SwitchBack::excursion_scale`). Returns the mode left.
    pub(super) fn hand_to_adaptive(
        &mut self,
        t: f64,
        estimator: &dyn Estimator,
        adaptive: &mut dyn AdaptiveLaw,
        gain_limit: f64,
    ) -> Mode {
        adaptive.restart_from(estimator.estimate());
        self.gain_limit = gain_limit;
        adaptive.set_gain_scale(gain_limit.min(1.0));
        if let Some(ph) = self.cfg.identification {
            if ph.duration > 0.0 {
                adaptive.set_gain_scale(ph.gain_scale.min(gain_limit));
                self.id_phase = true;
            }
        }
        self.switch_to(t, Mode::Adaptive)
    }

    fn switch_to(&mut self, t: f64, to: Mode) -> Mode {
        let from = self.mode;
        self.mode = to;
        self.since = t;
        self.switches[(to == Mode::Adaptive) as usize] += 1;
        from
    }

    /// The starting mode at time 0, no switch yet.
    pub(super) fn reset(&mut self) {
        self.mode = self.cfg.start;
        self.since = 0.0;
        self.id_phase = false;
        self.gain_limit = f64::INFINITY;
        self.switches = [0; 2];
    }
}
