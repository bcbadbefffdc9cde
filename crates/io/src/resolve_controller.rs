//! The controller part of a scenario: built by the core's builders
//! (`sacm_core::config::build_controller`) from the scenario's configuration, which the core
//! completes with every default it derives (written back into the scenario).

use sacm_core::config::{build_guarded, BuildContext, GuardSpec};
use sacm_core::control::Controller;
use sacm_core::model::Model;

use crate::scenario::ControllerSpec;
use crate::LoadError;

/// An open-loop controller's `file` read into its samples (then cleared: the resolved
/// scenario spells the samples out).
fn read_samples(spec: &mut ControllerSpec) -> Result<(), LoadError> {
    let ControllerSpec::OpenLoop(o) = spec else {
        return Ok(());
    };
    let Some(path) = o.file.take() else {
        return Ok(());
    };
    if !o.t.is_empty() || !o.tau.is_empty() {
        return Err(LoadError::Field {
            field: "controller.file".into(),
            value: format!("'{path}' with controller.t and controller.tau also given"),
            expected: "the samples either in a file or inline, not both".into(),
        });
    }
    let samples = crate::torque_csv::load_torque_csv(&path)?;
    o.t = samples.t;
    o.tau = samples.tau;
    Ok(())
}

/// Builds the controller of a scenario behind its measurement guard; fills in the defaults
/// it derives (an open-loop controller's file is read here).
pub(crate) fn controller(
    spec: &mut ControllerSpec,
    guard: &mut GuardSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
    path: &[Vec<f64>],
) -> Result<Box<dyn Controller>, LoadError> {
    read_samples(spec)?;
    let ctx = BuildContext {
        period,
        q0,
        acceleration_measured,
        path,
    };
    build_guarded(plant, spec, guard, &ctx).map_err(crate::check::from_control)
}
