//! Errors of model construction and modification, and the checks that raise them.

use thiserror::Error;

/// Errors of model construction and modification.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    #[error("body '{body}': {reason}")]
    InvalidInertia { body: String, reason: String },
    #[error("{what} '{name}' is defined twice: names must be unique")]
    DuplicateName { what: &'static str, name: String },
    #[error("joint '{joint}': parent body index {parent} is not an earlier body (bodies must be added parent first)")]
    BadParent { joint: String, parent: usize },
    #[error("joint '{joint}': axis {axis:?} has zero length, expected a non-zero vector")]
    ZeroAxis { joint: String, axis: [f64; 3] },
    #[error("{field} is {value}, expected {expected}")]
    InvalidValue {
        field: String,
        value: String,
        expected: String,
    },
    #[error("model '{model}' has no movable joint")]
    NoJoints { model: String },
    #[error("no {what} named '{name}' (known: {known})")]
    Unknown {
        what: &'static str,
        name: String,
        known: String,
    },
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        what: String,
        got: usize,
        expected: usize,
    },
}

/// An armature must be a finite number >= 0.
pub(crate) fn check_armature(joint: &str, a: f64) -> Result<(), ModelError> {
    if a.is_finite() && a >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidValue {
            field: format!("joint '{joint}' armature"),
            value: a.to_string(),
            expected: "a finite number >= 0 (kg m^2)".into(),
        })
    }
}

/// The error for a name that is not among `known`.
pub(crate) fn unknown<'a>(
    what: &'static str,
    name: impl Into<String>,
    known: impl Iterator<Item = &'a str>,
) -> ModelError {
    ModelError::Unknown {
        what,
        name: name.into(),
        known: known.collect::<Vec<_>>().join(", "),
    }
}
