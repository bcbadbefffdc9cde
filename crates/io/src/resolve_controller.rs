//! The controller part of a scenario: built by the core's builders
//! (`sacm_core::config::build_controller`) from the scenario's configuration, which the core
//! completes with every default it derives (written back into the scenario).

use sacm_core::config::{build_controller, BuildContext};
use sacm_core::control::Controller;
use sacm_core::model::Model;

use crate::scenario::ControllerSpec;
use crate::LoadError;

/// Builds the controller of a scenario; fills in the defaults it derives.
pub(crate) fn controller(
    spec: &mut ControllerSpec,
    plant: &Model,
    period: f64,
    q0: &[f64],
    acceleration_measured: bool,
) -> Result<Box<dyn Controller>, LoadError> {
    let ctx = BuildContext {
        period,
        q0,
        acceleration_measured,
    };
    build_controller(plant, spec, &ctx).map_err(crate::check::from_control)
}
