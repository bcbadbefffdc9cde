//! The `[controller]` table of a scenario, read into the core's configurations with every
//! error naming its key path (`controller.adaptive.law`), which serde's internally tagged
//! enums alone would lose.

use serde::de::{DeserializeOwned, Error};
use serde::{Deserialize, Deserializer};

use crate::scenario::ControllerSpec;

const KINDS: &str = "\"pd\", \"computed-torque\", \"adaptive\", \"supervisor\" or \"open-loop\"";

fn typed<T: DeserializeOwned>(table: toml::Table) -> Result<T, String> {
    typed_at(table, "controller")
}

/// `table` read into `T`, an error naming its key path under `root`.
fn typed_at<T: DeserializeOwned>(table: toml::Table, root: &str) -> Result<T, String> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        if path == "." {
            format!("{root}: {}", e.inner())
        } else {
            format!("{root}.{path}: {}", e.inner())
        }
    })
}

/// Deserializes the controller by its `kind`, then the variant's fields over the core's
/// defaults.
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ControllerSpec, D::Error> {
    let mut table = toml::Table::deserialize(d)?;
    let kind = match table.remove("kind") {
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(D::Error::custom(format!(
                "controller.kind is {other}, expected {KINDS}"
            )))
        }
        None => {
            return Err(D::Error::custom(format!(
                "controller.kind is missing, expected {KINDS}"
            )))
        }
    };
    match kind.as_str() {
        "pd" => typed(table).map(ControllerSpec::Pd),
        "computed-torque" => typed(table).map(ControllerSpec::ComputedTorque),
        "adaptive" => typed(table).map(ControllerSpec::Adaptive),
        "supervisor" => typed(table).map(ControllerSpec::Supervisor),
        "open-loop" => typed(table).map(ControllerSpec::OpenLoop),
        other => Err(format!("controller.kind is '{other}', expected {KINDS}")),
    }
    .map_err(D::Error::custom)
}

/// A controller's table (its `kind` and the variant's keys, as in a scenario's
/// `[controller]`) read into the core's configuration over its defaults: what a host builds
/// a controller from (the Python package's keyword arguments). Errors name the key path
/// (`controller.detection.window`), under `origin`.
pub fn controller_spec(
    table: toml::Table,
    origin: &str,
) -> Result<ControllerSpec, crate::LoadError> {
    deserialize(toml::Value::Table(table)).map_err(|e| crate::LoadError::Toml {
        path: origin.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// An estimator's table (as a scenario's `[controller.estimator]`, `kind` included) over the
/// core's defaults; errors name the key path under `controller.estimator`.
pub fn estimator_spec(
    table: toml::Table,
    origin: &str,
) -> Result<sacm_core::config::EstimatorSpec, crate::LoadError> {
    typed_at(table, "controller.estimator").map_err(|message| crate::LoadError::Toml {
        path: origin.to_string(),
        message,
    })
}

/// The measurement guard's table (as a scenario's `[guard]`) over the core's defaults; errors
/// name the key path under `guard`.
pub fn guard_spec(
    table: toml::Table,
    origin: &str,
) -> Result<sacm_core::config::GuardSpec, crate::LoadError> {
    typed_at(table, "guard").map_err(|message| crate::LoadError::Toml {
        path: origin.to_string(),
        message,
    })
}
