//! Small checks of scenario fields, each failing with a [`LoadError::Field`] that names the
//! field, the value and what was expected.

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

pub(crate) fn positive(name: &str, v: f64) -> Result<(), LoadError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(field(name, v, "a finite number > 0"))
    }
}

pub(crate) fn per_joint(name: &str, v: &[f64], n: usize) -> Result<(), LoadError> {
    if v.len() != n {
        return Err(field(
            name,
            format!("{v:?} ({} entries)", v.len()),
            format!("{n} entries (one per joint)"),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(field(name, x, "finite numbers"));
    }
    Ok(())
}
