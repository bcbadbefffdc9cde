//! The supervisor's events (switches, the end of the identification phase): recorded in a
//! fixed queue without allocating inside a step, formatted when polled.

use super::Mode;
use crate::control::{ControllerEvent, EventData, SwitchReason};

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Reason {
    ChangeDetected,
    /// Adaptive -> PD when the measurement guard's safe mode ended.
    SafeMode,
    Converged,
    IdentificationDone,
    /// The estimator's innovation gate restarted the identification.
    RowsRefused,
    /// The gate gave back the estimate of before a restart (the rows fit it again).
    EstimateRestored,
}

/// One switch, with the values that decided it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Record {
    pub t: f64,
    pub from: Mode,
    pub to: Mode,
    pub reason: Reason,
    pub signal: f64,
    pub threshold: f64,
    pub spread_ratio: f64,
    pub residual_ratio: f64,
    pub criterion: f64,
    pub limit: f64,
}

/// Up to four records between polls (a full queue drops the newest).
#[derive(Clone, Debug, Default)]
pub(super) struct EventQueue {
    queue: [Option<Record>; 4],
}

impl EventQueue {
    pub(super) fn push(&mut self, r: Record) {
        if let Some(slot) = self.queue.iter_mut().find(|s| s.is_none()) {
            *slot = Some(r);
        }
    }

    /// The oldest record, formatted and typed (`criterion`: the switch-back criterion's
    /// name).
    pub(super) fn poll(&mut self, criterion: &'static str) -> Option<ControllerEvent> {
        let r = self.queue.iter_mut().find_map(|s| s.take())?;
        let switch = |reason| EventData::Switch {
            from: r.from,
            to: r.to,
            reason,
            signal: r.signal,
            threshold: r.threshold,
            spread_ratio: r.spread_ratio,
            residual_ratio: r.residual_ratio,
            criterion,
            value: r.criterion,
            limit: r.limit,
        };
        let (kind, detail, data) = match r.reason {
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
                switch(SwitchReason::ChangeDetected),
            ),
            Reason::SafeMode => (
                "switch",
                format!(
                    "from={} to={} reason=safe-mode t={:.4}",
                    r.from.name(),
                    r.to.name(),
                    r.t
                ),
                switch(SwitchReason::SafeMode),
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
                    criterion,
                    r.criterion,
                    r.limit
                ),
                switch(SwitchReason::Converged),
            ),
            Reason::IdentificationDone => (
                "tracking",
                format!("identification phase over at t={:.4}: tracking gain", r.t),
                EventData::IdentificationDone,
            ),
            Reason::RowsRefused => (
                "estimator",
                format!(
                    "identification restarted at t={:.4}: rows refused beyond the gate's persistence",
                    r.t
                ),
                EventData::IdentificationRestarted,
            ),
            Reason::EstimateRestored => (
                "estimator",
                format!(
                    "estimate restored at t={:.4}: the rows fit the estimate of before the restart again",
                    r.t
                ),
                EventData::EstimateRestored,
            ),
        };
        Some(ControllerEvent { kind, detail, data })
    }

    pub(super) fn reset(&mut self) {
        self.queue = [None; 4];
    }
}
