//! # sacm-py: `import sacm`
//!
//! Thin bindings (PyO3, rust-numpy) of the core's types: the model and its dynamics
//! ([`model`]), the controllers and the supervisor in the host's loop ([`control`]), the
//! estimators ([`estimators`]), scenario runs and sweeps ([`runs`]). They add no logic:
//! configurations are the core's (the scenario's keys, read by sacm-io), errors are the
//! core's messages as `ValueError` (bad input) or `RuntimeError`. The Python package
//! (`python/sacm`) wraps these in its documented API; docs/PYTHON.md.

pub mod control;
pub mod convert;
pub mod estimators;
mod eval;
mod identify;
pub mod model;
pub mod runs;
pub mod scenario;

use pyo3::prelude::*;

/// The extension module `sacm._sacm`.
#[pymodule]
fn _sacm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<control::PySupervisor>()?;
    m.add_class::<control::PyPd>()?;
    m.add_class::<control::PyComputedTorque>()?;
    m.add_class::<control::PyAdaptive>()?;
    m.add_class::<estimators::PyTorqueEstimator>()?;
    m.add_class::<estimators::PyEnergyEstimator>()?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::list_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(runs::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_case_json, m)?)?;
    m.add_function(wrap_pyfunction!(runs::sweep_table, m)?)?;
    m.add_function(wrap_pyfunction!(runs::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(runs::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify::replay, m)?)?;
    Ok(())
}
