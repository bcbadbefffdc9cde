//! The controller part of a scenario: built by the core's builders
//! (`sacm_core::config::build_controller`) from the scenario's configuration, which the core
//! completes with every default it derives (written back into the scenario).

use sacm_core::config::{build_controller, BuildContext};
use sacm_core::control::{ControlError, Controller};
use sacm_core::model::Model;

use crate::scenario::ControllerSpec;
use crate::LoadError;

/// A builder's error as a scenario error: its field is already the scenario key.
fn load_error(e: ControlError) -> LoadError {
    match e {
        ControlError::Config {
            field,
            value,
            expected,
        } => LoadError::Field {
            field,
            value,
            expected,
        },
        other => LoadError::Field {
            field: "controller".into(),
            value: other.to_string(),
            expected: "a valid controller".into(),
        },
    }
}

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
    build_controller(plant, spec, &ctx).map_err(load_error)
}
