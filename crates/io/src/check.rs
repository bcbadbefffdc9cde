//! Small checks of scenario fields, each failing with a [`LoadError::Field`] that names the
//! field, the value and what was expected (the core's checks, whose errors already name the
//! key).

use sacm_core::control::ControlError;

use crate::LoadError;

pub(crate) fn field(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> LoadError {
    LoadError::Field {
        field: field.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// A core error as a scenario error: its field is already the scenario key.
pub(crate) fn from_control(e: ControlError) -> LoadError {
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
        other => field("controller", other, "a valid controller"),
    }
}

pub(crate) fn positive(name: &str, v: f64) -> Result<(), LoadError> {
    sacm_core::config::positive(name, v).map_err(from_control)
}

pub(crate) fn per_joint(name: &str, v: &[f64], n: usize) -> Result<(), LoadError> {
    sacm_core::config::per_joint(name, v, n).map_err(from_control)
}
