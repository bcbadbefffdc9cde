//! A controller that runs an on-line estimator beside it (the PD mode of Chapter 5: the
//! regulator keeps the arm on its path while the estimator identifies the new payload).
//!
//! Each control period the estimator gets the measurement and the torque applied over the
//! period that just ended (measured when the caller provides it, else the last command),
//! then the inner controller computes the torque. The estimate does not feed back into the
//! inner controller: that is the supervisor's hand-over.

use super::{AppliedTorque, ControlError, Controller, ControllerCounters, Measurement, Reference};
use crate::estimation::{Estimator, Parameterization};

/// Inner controller + estimator.
pub struct WithEstimator {
    inner: Box<dyn Controller>,
    estimator: Box<dyn Estimator>,
    applied: AppliedTorque,
    name: String,
    inner_columns: usize,
}

impl WithEstimator {
    pub fn new(inner: Box<dyn Controller>, estimator: Box<dyn Estimator>, n: usize) -> Self {
        let name = format!("{}+{}", inner.name(), estimator.name());
        let inner_columns = inner.view_columns().len();
        Self {
            inner_columns,
            inner,
            estimator,
            applied: AppliedTorque::new(n),
            name,
        }
    }
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }
    pub fn estimator_mut(&mut self) -> &mut dyn Estimator {
        self.estimator.as_mut()
    }
    pub fn inner(&self) -> &dyn Controller {
        self.inner.as_ref()
    }
}

impl Controller for WithEstimator {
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
        super::check_step(self.applied.len(), y, r, tau)?;
        let applied = self.applied.get(y);
        if let Some(a) = applied {
            self.estimator.update(y, a)?;
        }
        self.inner.step(t, y, r, tau)?;
        self.applied.record(tau);
        Ok(())
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.estimator.reset();
        self.applied.forget();
    }
    fn sensor_gap(&mut self, safe_mode: bool) {
        self.inner.sensor_gap(safe_mode);
        self.estimator.gap();
        self.applied.forget();
    }
    fn view_columns(&self) -> Vec<(String, String)> {
        let mut c = self.inner.view_columns();
        c.extend(self.estimator.parameterization().estimate_columns());
        c.push(("gain_norm".into(), "1".into()));
        c.push(("forgetting".into(), "1/s".into()));
        c.push(("prediction_error".into(), "1".into()));
        c
    }
    fn view(&self, out: &mut [f64]) {
        let k = self.inner_columns;
        self.inner.view(&mut out[..k]);
        let th = self.estimator.consistent_estimate();
        out[k..k + th.len()].copy_from_slice(th);
        let b = k + th.len();
        out[b] = self.estimator.gain_norm();
        out[b + 1] = self.estimator.forgetting_rate();
        out[b + 2] = self.estimator.prediction_error();
    }
    fn parameterization(&self) -> Option<&Parameterization> {
        Some(self.estimator.parameterization())
    }
    fn estimate(&self) -> Option<&[f64]> {
        Some(self.estimator.consistent_estimate())
    }
    fn counters(&self) -> ControllerCounters {
        let mut c = self.inner.counters();
        c.add_estimator(self.estimator.as_ref());
        c
    }
}
