//! The on-line estimators alone: `sacm.TorqueEstimator` (filtered torque regressor) and
//! `sacm.EnergyEstimator` (the thesis's energy least squares), fed by the host's samples.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacm_core::config::{build_estimator, EstimatorSpec};
use sacm_core::estimation::Estimator;
use sacm_core::model::Model;
use sacm_core::signals::Measurement;

use crate::convert::{config_to_py, estimate_dict, kind_table, measurement, value_error};
use crate::model::PyModel;

pub struct EstCore {
    e: Box<dyn Estimator>,
    model: Model,
    spec: EstimatorSpec,
    period: f64,
    /// The first sample's time and the samples so far: sample k is due at t0 + k T (the
    /// controllers' `Periodic` contract, within T/2).
    t0: Option<f64>,
    samples: u64,
}

impl EstCore {
    fn build(
        model: &PyModel,
        kind: &str,
        class: &str,
        period: f64,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if !(period.is_finite() && period > 0.0) {
            return Err(value_error(format!(
                "period is {period}, expected a positive number of seconds"
            )));
        }
        let t = kind_table(config, "controller.estimator", kind, class)?;
        let mut spec = sacm_io::estimator_spec(t, &format!("sacm.{class}")).map_err(value_error)?;
        let e = build_estimator(&mut spec, &model.model, period, "controller.estimator")
            .map_err(value_error)?;
        Ok(Self {
            e,
            model: model.model.clone(),
            spec,
            period,
            t0: None,
            samples: 0,
        })
    }

    fn update(
        &mut self,
        t: f64,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
        tau: Bound<'_, PyAny>,
        qdd: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.model.dof();
        if !t.is_finite() {
            return Err(value_error(format!("t is {t}, expected a finite time (s)")));
        }
        if let Some(t0) = self.t0 {
            let due = t0 + self.samples as f64 * self.period;
            if (t - due).abs() > 0.5 * self.period {
                return Err(value_error(format!(
                    "t is {t}, expected the next sample at {due} s (t0 = {t0} s + {} periods of {} s)",
                    self.samples, self.period
                )));
            }
        }
        let (q, qd, tau) = (
            measurement(&q, "q", n)?,
            measurement(&qd, "qd", n)?,
            measurement(&tau, "tau", n)?,
        );
        // A non-finite sample is left out by the estimator (its update pauses), not an error.
        let qdd = qdd.map(|a| measurement(&a, "qdd", n)).transpose()?;
        let y = Measurement {
            q: &q,
            qd: &qd,
            qdd: qdd.as_deref(),
            tau: Some(&tau),
        };
        self.e.update(&y, &tau).map_err(value_error)?;
        self.t0.get_or_insert(t);
        self.samples += 1;
        Ok(())
    }

    fn estimate(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        estimate_dict(
            py,
            self.e.parameterization(),
            self.e.consistent_estimate(),
            &self.model,
        )
    }
}

macro_rules! estimator_class {
    ($rust:ident, $py:literal, $kind:literal, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(name = $py, module = "sacm")]
        pub struct $rust(EstCore);

        #[pymethods]
        impl $rust {
            #[new]
            #[pyo3(signature = (model, /, period=0.001, **config))]
            fn new(
                model: PyRef<'_, PyModel>,
                period: f64,
                config: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<Self> {
                EstCore::build(&model, $kind, $py, period, config).map(Self)
            }

            /// One sample at `t` (s, one period after the last): joint positions `q` (rad or
            /// m), velocities `qd`, and the torque `tau` (N m) applied over the period that
            /// just ended; `qdd` where measured.
            #[pyo3(signature = (t, q, qd, tau, qdd=None))]
            fn update(
                &mut self,
                t: f64,
                q: Bound<'_, PyAny>,
                qd: Bound<'_, PyAny>,
                tau: Bound<'_, PyAny>,
                qdd: Option<Bound<'_, PyAny>>,
            ) -> PyResult<()> {
                self.0.update(t, q, qd, tau, qdd)
            }

            /// The estimate by parameter name, and `payload` (mass, com, inertia, exports)
            /// where a payload is estimated.
            fn estimate(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                self.0.estimate(py)
            }

            /// Back to the initial estimate and gain.
            fn reset(&mut self) {
                self.0.e.reset();
                self.0.t0 = None;
                self.0.samples = 0;
            }

            /// The configuration as built (derived defaults filled in).
            #[getter]
            fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                config_to_py(py, &self.0.spec)
            }
        }
    };
}

estimator_class!(
    PyTorqueEstimator,
    "TorqueEstimator",
    "torque",
    "Recursive least squares on the filtered torque regressor (momentum form: no acceleration needed). Keywords: the scenario's [controller.estimator] keys (estimate, gamma0, forgetting, filter_hz, ...)."
);
estimator_class!(
    PyEnergyEstimator,
    "EnergyEstimator",
    "energy",
    "The thesis's energy least-squares estimator (Eqs. 5.19, 5.36-5.38). Keywords: the scenario's [controller.estimator] keys."
);
