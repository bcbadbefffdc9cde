//! The torque blend after a switch: over `blend` seconds the torque is
//! `w tau_new + (1 - w) tau_old`, `w = 3 r^2 - 2 r^3`, `r = (t - t_0) / blend`, with the
//! mode left behind still running (its torque in a preallocated buffer).

use super::{Mode, SupervisorConfig};

/// Settings, fixed at construction.
#[derive(Clone, Copy, Debug)]
pub(super) struct BlendConfig {
    /// The blending window, s (0: switch at once).
    pub blend: f64,
    /// The control period, s (a blend starts one period after its switch).
    pub period: f64,
}

impl BlendConfig {
    pub(super) fn of(cfg: &SupervisorConfig) -> Self {
        Self {
            blend: cfg.blend,
            period: cfg.period,
        }
    }
}

/// State: the mode being left and the blend's start, the last weight, the old mode's torque.
#[derive(Clone, Debug)]
pub(super) struct Blend {
    cfg: BlendConfig,
    from: Option<(Mode, f64)>,
    weight: f64,
    tau_old: Vec<f64>,
}

impl Blend {
    pub(super) fn new(cfg: BlendConfig, n: usize) -> Self {
        Self {
            cfg,
            from: None,
            weight: 1.0,
            tau_old: vec![0.0; n],
        }
    }

    /// A switch at `t` away from `from`.
    pub(super) fn start(&mut self, from: Mode, t: f64) {
        self.from = if self.cfg.blend > 0.0 {
            Some((from, t + self.cfg.period))
        } else {
            None
        };
    }

    /// Inside a blend (both controllers run).
    pub(super) fn active(&self) -> bool {
        self.from.is_some()
    }

    /// At the start of a step: the weight back to 1; inside a blend, the mode whose torque
    /// goes into [`Blend::old_torque`] and the blend's progress `r` for [`Blend::mix`]; the
    /// blend ends when `r` reaches 1.
    pub(super) fn begin(&mut self, t: f64) -> Option<(Mode, f64)> {
        self.weight = 1.0;
        let (from, t0) = self.from?;
        let x = ((t - t0) / self.cfg.blend).clamp(0.0, 1.0);
        if x >= 1.0 {
            self.from = None;
            None
        } else {
            Some((from, x))
        }
    }

    /// The buffer the old mode's torque is written to.
    pub(super) fn old_torque(&mut self) -> &mut [f64] {
        &mut self.tau_old
    }

    /// `tau <- w tau + (1 - w) tau_old` at progress `x`.
    pub(super) fn mix(&mut self, x: f64, tau: &mut [f64]) {
        let w = x * x * (3.0 - 2.0 * x);
        for (t, &old) in tau.iter_mut().zip(&self.tau_old) {
            *t = w * *t + (1.0 - w) * old;
        }
        self.weight = w;
    }

    /// The current mode's weight (1 outside a blend).
    pub(super) fn weight(&self) -> f64 {
        self.weight
    }

    /// No blend (the last weight is kept until the next step).
    pub(super) fn reset(&mut self) {
        self.from = None;
        self.weight = 1.0;
    }
}
