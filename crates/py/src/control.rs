//! The controllers in the host's own loop: `sacm.Supervisor`, `sacm.PD`,
//! `sacm.ComputedTorque`, `sacm.Adaptive`. Each is the core's builder (`build_controller`)
//! on the scenario's `[controller]` keys given as keyword arguments, behind the core's
//! period check (`Periodic`); every default is the core's.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacm_core::config::{build_guarded, BuildContext, GuardSpec};
use sacm_core::control::{Controller, Periodic};
use sacm_core::model::Model;
use sacm_core::signals::{Measurement, Reference};
use sacm_core::sim::tape::EventRecord;

use crate::convert::{
    config_to_py, estimate_dict, json_to_py, kind_table, measurement, runtime_error, state,
    value_error,
};
use crate::model::PyModel;

/// What every controller class holds.
pub struct Core {
    c: Periodic,
    period: f64,
    model: Model,
    config: sacm_core::config::ControllerSpec,
    guard: GuardSpec,
    /// The last command (the torque applied over the last period unless measured).
    last: Option<Vec<f64>>,
    events: Vec<EventRecord>,
    view: Vec<f64>,
    mode_column: Option<usize>,
    safe_column: Option<usize>,
}

impl Core {
    /// Builds the controller of `kind` from the keyword arguments `config` (the scenario's
    /// `[controller]` keys; nested sections as dicts).
    pub fn build(
        model: &PyModel,
        kind: &str,
        class: &str,
        period: f64,
        q0: Option<Bound<'_, PyAny>>,
        acceleration_measured: bool,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let arm = model.model.clone();
        let n = arm.dof();
        if !(period.is_finite() && period > 0.0) {
            return Err(value_error(format!(
                "period is {period}, expected a positive number of seconds"
            )));
        }
        let q0 = match q0 {
            None => vec![0.0; n],
            Some(a) => state(&a, "q0", n)?,
        };
        let mut t = kind_table(config, "controller", kind, class)?;
        let origin = format!("sacm.{class}");
        let guard = match t.remove("guard") {
            None => GuardSpec::default(),
            Some(toml::Value::Table(g)) => sacm_io::guard_spec(g, &origin).map_err(value_error)?,
            Some(other) => {
                return Err(value_error(format!(
                    "guard is {other}, expected a dict of the guard's settings (docs/FAULTS.md)"
                )))
            }
        };
        let spec = sacm_io::controller_spec(t, &origin).map_err(value_error)?;
        Self::from_spec(arm, spec, guard, period, &q0, acceleration_measured)
    }

    /// Builds the controller of `spec` behind the measurement guard `guard` (the derived
    /// defaults of both filled in) for `arm`.
    pub fn from_spec(
        arm: Model,
        mut spec: sacm_core::config::ControllerSpec,
        mut guard: GuardSpec,
        period: f64,
        q0: &[f64],
        acceleration_measured: bool,
    ) -> PyResult<Self> {
        let ctx = BuildContext {
            period,
            q0,
            acceleration_measured,
            path: &[],
        };
        let inner = build_guarded(&arm, &mut spec, &mut guard, &ctx).map_err(value_error)?;
        let column = |name: &str| inner.view_columns().iter().position(|(c, _)| c == name);
        let (mode_column, safe_column) = (column("mode"), column("safe_mode"));
        let view = vec![0.0; inner.view_columns().len()];
        let c = Periodic::new(inner, period).map_err(value_error)?;
        Ok(Self {
            c,
            period,
            model: arm,
            config: spec,
            guard,
            last: None,
            events: Vec::new(),
            view,
            mode_column,
            safe_column,
        })
    }

    /// One control period: the torque to apply until the next instant.
    #[allow(clippy::too_many_arguments)]
    pub fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: Bound<'py, PyAny>,
        qd: Bound<'py, PyAny>,
        q_d: Bound<'py, PyAny>,
        qd_d: Bound<'py, PyAny>,
        qdd_d: Bound<'py, PyAny>,
        tau_measured: Option<Bound<'py, PyAny>>,
        qdd: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        if !t.is_finite() {
            return Err(value_error(format!("t is {t}, expected a finite time (s)")));
        }
        // The measurements as they come: a non-finite one is a sensor fault, refused by the
        // measurement guard (the last command held, then the safe mode), not an error.
        let (q, qd) = (measurement(&q, "q", n)?, measurement(&qd, "qd", n)?);
        let (rq, rqd, rqdd) = (
            state(&q_d, "q_d", n)?,
            state(&qd_d, "qd_d", n)?,
            state(&qdd_d, "qdd_d", n)?,
        );
        let tau_m = tau_measured
            .map(|a| measurement(&a, "tau_measured", n))
            .transpose()?;
        let qdd = qdd.map(|a| measurement(&a, "qdd", n)).transpose()?;
        let applied: Option<&[f64]> = tau_m.as_deref().or(self.last.as_deref());
        let y = Measurement {
            q: &q,
            qd: &qd,
            qdd: qdd.as_deref(),
            tau: applied,
        };
        let r = Reference {
            q: &rq,
            qd: &rqd,
            qdd: &rqdd,
        };
        let mut tau = vec![0.0; n];
        self.c.step(t, &y, &r, &mut tau).map_err(value_error)?;
        while let Some(ev) = self.c.poll_event() {
            self.events.push(EventRecord {
                t,
                kind: format!("controller:{}", ev.kind),
                detail: ev.detail,
                data: ev.data,
            });
        }
        let out = PyArray1::from_slice(py, &tau);
        self.last = Some(tau);
        Ok(out)
    }

    pub fn reset(&mut self) {
        self.c.reset();
        self.last = None;
        self.events.clear();
    }

    pub fn events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &sacm_report::events_value(&self.events))
    }

    /// The estimate by parameter name, and `payload` where the estimate is a payload.
    pub fn estimate(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match (self.c.parameterization(), self.c.estimate()) {
            (Some(par), Some(theta)) => estimate_dict(py, par, theta, &self.model),
            _ => Ok(PyDict::new(py).into_any().unbind()),
        }
    }

    /// The controller's configuration with the guard's under `guard`, every derived default
    /// spelt out.
    pub fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let mut j = serde_json::to_value(&self.config).map_err(runtime_error)?;
        let g = serde_json::to_value(&self.guard).map_err(runtime_error)?;
        if let Some(m) = j.as_object_mut() {
            m.insert("guard".into(), g);
        }
        config_to_py(py, &j)
    }

    pub fn mode(&mut self) -> Option<&'static str> {
        self.c.view(&mut self.view);
        if self.safe_column.is_some_and(|k| self.view[k] != 0.0) {
            return Some("safe");
        }
        let k = self.mode_column?;
        Some(if self.view[k] == 0.0 {
            "pd"
        } else {
            "adaptive"
        })
    }

    /// ns per Rust step over `steps` steps at `t0 + k T` on one state, no Python in the
    /// loop (the benchmark's peer of `step`).
    #[allow(clippy::too_many_arguments)]
    pub fn rust_step_ns(
        &mut self,
        t0: f64,
        q: &[f64],
        qd: &[f64],
        q_d: &[f64],
        qd_d: &[f64],
        qdd_d: &[f64],
        steps: usize,
    ) -> PyResult<f64> {
        let n = self.model.dof();
        let mut tau = vec![0.0; n];
        let applied = self.last.clone().unwrap_or_else(|| vec![0.0; n]);
        let period = self.period;
        let t1 = std::time::Instant::now();
        for k in 0..steps.max(1) {
            let y = Measurement {
                q,
                qd,
                qdd: None,
                tau: Some(&applied),
            };
            let r = Reference {
                q: q_d,
                qd: qd_d,
                qdd: qdd_d,
            };
            self.c
                .step(
                    t0 + k as f64 * period,
                    &y,
                    &r,
                    std::hint::black_box(&mut tau),
                )
                .map_err(value_error)?;
            while self.c.poll_event().is_some() {}
        }
        Ok(t1.elapsed().as_secs_f64() * 1e9 / steps.max(1) as f64)
    }

    pub fn view<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.c.view(&mut self.view);
        let d = PyDict::new(py);
        for ((name, _), v) in self.c.view_columns().iter().zip(&self.view) {
            d.set_item(name, *v)?;
        }
        Ok(d)
    }
}

macro_rules! controller_class {
    ($rust:ident, $py:literal, $kind:literal, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(name = $py, module = "sacm")]
        pub struct $rust(pub Core);

        #[pymethods]
        impl $rust {
            #[new]
            #[pyo3(signature = (model, /, period=0.001, q0=None, acceleration_measured=false, **config))]
            fn new(
                model: PyRef<'_, PyModel>,
                period: f64,
                q0: Option<Bound<'_, PyAny>>,
                acceleration_measured: bool,
                config: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<Self> {
                Core::build(&model, $kind, $py, period, q0, acceleration_measured, config)
                    .map(Self)
            }

            /// One control period at time `t` (s, on the grid `t0 + k period`): the joint
            /// positions `q` (rad or m) and velocities `qd`, the desired `q_d`, `qd_d`,
            /// `qdd_d`; `tau_measured`, the torque applied over the last period as measured
            /// (N m; None: this controller's own last command); `qdd`, measured
            /// accelerations for laws that use them. Returns the torque (N m) to apply until
            /// the next instant.
            #[pyo3(signature = (t, q, qd, q_d, qd_d, qdd_d, tau_measured=None, qdd=None))]
            #[allow(clippy::too_many_arguments)]
            fn step<'py>(
                &mut self,
                py: Python<'py>,
                t: f64,
                q: Bound<'py, PyAny>,
                qd: Bound<'py, PyAny>,
                q_d: Bound<'py, PyAny>,
                qd_d: Bound<'py, PyAny>,
                qdd_d: Bound<'py, PyAny>,
                tau_measured: Option<Bound<'py, PyAny>>,
                qdd: Option<Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                self.0.step(py, t, q, qd, q_d, qd_d, qdd_d, tau_measured, qdd)
            }

            /// Back to the initial state (estimates, integrators, mode, timers, events).
            fn reset(&mut self) {
                self.0.reset()
            }

            /// The events so far: dicts with `t`, `kind`, `detail` and the typed fields (a
            /// switch's `from`, `to`, `reason`, `signal`, `threshold`, ...).
            fn events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                self.0.events(py)
            }

            /// The current estimate: parameter name to value, and `payload` (mass kg, com m,
            /// inertia kg m^2 about the com, tip frame; the exports) where a payload is
            /// estimated.
            fn estimate(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                self.0.estimate(py)
            }

            /// The configuration as built, every derived default filled in (the scenario's
            /// keys).
            #[getter]
            fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                self.0.config(py)
            }

            /// `"safe"` while the measurement guard's safe mode is on (docs/FAULTS.md), else the
            /// supervisor's mode (`"pd"` or `"adaptive"`); None for other controllers.
            #[getter]
            fn mode(&mut self) -> Option<&'static str> {
                self.0.mode()
            }

            /// The benchmark's peer (python/bench/overhead.py): ns per Rust step over
            /// `steps` steps from `t0` on one state, no Python in the loop.
            #[pyo3(signature = (t0, q, qd, q_d, qd_d, qdd_d, steps=10000))]
            #[allow(clippy::too_many_arguments)]
            fn _rust_step_ns(
                &mut self,
                t0: f64,
                q: Vec<f64>,
                qd: Vec<f64>,
                q_d: Vec<f64>,
                qd_d: Vec<f64>,
                qdd_d: Vec<f64>,
                steps: usize,
            ) -> PyResult<f64> {
                self.0.rust_step_ns(t0, &q, &qd, &q_d, &qd_d, &qdd_d, steps)
            }

            /// The controller's recorded state (the run's controller columns) by name.
            fn view<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                self.0.view(py)
            }
        }
    };
}

controller_class!(
    PySupervisor,
    "Supervisor",
    "supervisor",
    "The switching supervisor (Chapters 3 and 5): adaptive computed torque, a change detector, PD with an on-line estimator, and a switch-back criterion. Keywords: the scenario's [controller] keys (pd, estimator, adaptive, detection, switch_back, identification, blend, ...), nested sections as dicts."
);
controller_class!(
    PyPd,
    "PD",
    "pd",
    "PD regulator (Eq. 5.23) with gravity compensation and optional integral; gains derived from the arm unless given (kp, kv: per joint)."
);
controller_class!(
    PyComputedTorque,
    "ComputedTorque",
    "computed-torque",
    "Computed torque (Eqs. 4.20-4.26) on the controller's own model; lambda (rad/s per joint) derived unless given."
);
controller_class!(
    PyAdaptive,
    "Adaptive",
    "adaptive",
    "Adaptive computed torque: law = \"composite\" (default), \"slotine-li\", \"craig-hsu-sastry\" or \"thesis\" (Eq. 4.77); the scenario's kind = \"adaptive\" keys."
);
