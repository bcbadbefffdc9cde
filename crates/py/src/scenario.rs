//! `sacm.Scenario`: a scenario resolved as `sacm run` resolves it (every default derived),
//! for a host that runs the loop itself: its arm, its reference trajectory, its start, its
//! period and its controller, built fresh.

use numpy::PyArray1;
use pyo3::prelude::*;
use sacm_core::model::Model;
use sacm_core::sim::trajectory::Trajectory;

use crate::control::{Core, PyAdaptive, PyComputedTorque, PyPd, PySupervisor};
use crate::convert::{json_to_py, runtime_error, value_error};
use crate::model::PyModel;

/// A resolved scenario: `Scenario(name_or_path, set=None)` (as `sacm.run` takes them).
#[pyclass(name = "Scenario", module = "sacm")]
pub struct PyScenario {
    scenario: sacm_io::scenario::Scenario,
    arm: Model,
    trajectory: Box<dyn Trajectory>,
    last_t: f64,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    period: f64,
    acceleration: bool,
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (name_or_path, set=None))]
    fn new(name_or_path: &str, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let sets = crate::runs::sets(set)?;
        let s = sacm_io::scenario::load_scenario(name_or_path, &sets).map_err(value_error)?;
        let r = sacm_io::resolve::resolve(&s).map_err(value_error)?;
        let sim = r.simulation;
        Ok(Self {
            scenario: r.scenario,
            arm: sim.plant.model.clone(),
            trajectory: sim.trajectory,
            last_t: f64::NEG_INFINITY,
            q0: sim.q0,
            qd0: sim.qd0,
            period: sim.cfg.control_period,
            acceleration: sim.sensors.has_acceleration(),
        })
    }

    /// The resolved scenario (every default spelled out), as a dict.
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let v = serde_json::to_value(&self.scenario).map_err(runtime_error)?;
        json_to_py(py, &v)
    }

    /// The arm as the plant starts (its own parameters; the scenario's events change the
    /// plant later, not this model).
    #[getter]
    fn model(&self) -> PyModel {
        PyModel::new(self.arm.clone())
    }

    /// Control period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// The initial joint positions (rad or m) and velocities.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.q0)
    }

    #[getter]
    fn qd0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.qd0)
    }

    /// The reference at `t` (s): `(q_d, qd_d, qdd_d)`.
    #[allow(clippy::type_complexity)]
    fn reference<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        if !t.is_finite() {
            return Err(value_error(format!("t is {t}, expected a finite time (s)")));
        }
        if t < self.last_t {
            self.trajectory.reset();
        }
        let n = self.trajectory.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.trajectory
            .eval(t, &mut q, &mut qd, &mut qdd)
            .map_err(value_error)?;
        self.last_t = t;
        Ok((
            PyArray1::from_vec(py, q),
            PyArray1::from_vec(py, qd),
            PyArray1::from_vec(py, qdd),
        ))
    }

    /// A new controller of the scenario's kind and resolved configuration (a
    /// `sacm.Supervisor`, `PD`, `ComputedTorque` or `Adaptive`), built for its period, start
    /// and sensors, exactly as `sacm run` builds it.
    fn controller(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let spec = self.scenario.controller.clone();
        let kind = spec.kind();
        let core = Core::from_spec(
            self.arm.clone(),
            spec,
            self.scenario.guard.clone(),
            self.period,
            &self.q0,
            self.acceleration,
        )?;
        Ok(match kind {
            "supervisor" => Py::new(py, PySupervisor(core))?.into_any(),
            "pd" => Py::new(py, PyPd(core))?.into_any(),
            "computed-torque" => Py::new(py, PyComputedTorque(core))?.into_any(),
            "adaptive" => Py::new(py, PyAdaptive(core))?.into_any(),
            other => {
                return Err(value_error(format!(
                    "controller.kind is '{other}', expected a feedback controller (supervisor, pd, computed-torque or adaptive)"
                )))
            }
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "sacm.Scenario({:?}, {} s at {} Hz, controller {})",
            self.scenario.name,
            self.scenario.duration,
            1.0 / self.period,
            self.scenario.controller.kind()
        )
    }
}
