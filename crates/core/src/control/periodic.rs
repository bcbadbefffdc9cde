//! The step contract made checkable: a controller's discretisation (integrals, filters,
//! adaptation steps, dwell and blend timers, detection windows) is built for the fixed period
//! `T` of its [`BuildContext`](crate::config::BuildContext), and every step integrates over
//! exactly `T`. [`Periodic`] wraps any controller and refuses a step whose instant is not in
//! the next slot of the schedule `t_k = t_0 + k T` (`t_0` the first step's instant), so a
//! host's missed deadline or repeated instant is an error ([`ControlError::Period`]) instead
//! of a silently wrong integration.
//!
//! The accepted band is `|t - t_k| < T / 2`: the instant must round to its slot. Jitter
//! inside the band is treated as `T` (it does not accumulate: every instant is measured
//! against the schedule, not against the previous one, so the loop's mean period is `T`);
//! an instant that rounds to the previous slot or to a later one is a repeated instant or a
//! missed deadline, after which the integrations are wrong by whole periods. A host that
//! needs another period must build the controller for that period.

use super::{Controller, ControllerCounters, ControllerEvent};
use crate::estimation::Parameterization;
use crate::signals::{ControlError, Measurement, Reference};

/// A controller whose steps are checked to come one period apart.
pub struct Periodic<C: Controller = Box<dyn Controller>> {
    inner: C,
    period: f64,
    /// The first step's instant and the last accepted step's slot `k`.
    start: Option<(f64, u64)>,
    last: Option<f64>,
}

impl<C: Controller> Periodic<C> {
    /// Wraps `inner`, built for `period` s.
    pub fn new(inner: C, period: f64) -> Result<Self, ControlError> {
        crate::config::positive("period", period)?;
        Ok(Self {
            inner,
            period,
            start: None,
            last: None,
        })
    }
    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }
    /// The wrapped controller, mutably (for its own methods; stepping it directly bypasses
    /// the check).
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }
    /// The instant of the last accepted step, s.
    pub fn last_instant(&self) -> Option<f64> {
        self.last
    }
}

impl<C: Controller> Controller for Periodic<C> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn step(
        &mut self,
        t: f64,
        y: &Measurement,
        r: &Reference,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let slot = match (self.start, self.last) {
            (Some((t0, k)), Some(last)) => {
                let slot = t0 + (k + 1) as f64 * self.period;
                let on_slot = (t - slot).abs() < 0.5 * self.period; // false for a NaN t
                if !on_slot {
                    return Err(ControlError::Period {
                        t,
                        elapsed: t - last,
                        expected: self.period,
                    });
                }
                (t0, k + 1)
            }
            _ if !t.is_finite() => {
                return Err(ControlError::Period {
                    t,
                    elapsed: f64::NAN,
                    expected: self.period,
                })
            }
            _ => (t, 0),
        };
        self.inner.step(t, y, r, tau)?;
        self.start = Some(slot);
        self.last = Some(t);
        Ok(())
    }
    fn reset(&mut self) {
        self.start = None;
        self.last = None;
        self.inner.reset();
    }
    fn view_columns(&self) -> Vec<(String, String)> {
        self.inner.view_columns()
    }
    fn view(&self, out: &mut [f64]) {
        self.inner.view(out)
    }
    fn parameterization(&self) -> Option<&Parameterization> {
        self.inner.parameterization()
    }
    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }
    fn poll_event(&mut self) -> Option<ControllerEvent> {
        self.inner.poll_event()
    }
    fn counters(&self) -> ControllerCounters {
        self.inner.counters()
    }
}
