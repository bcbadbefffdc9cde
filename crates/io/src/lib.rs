//! # sacm-io
//!
//! Loading models (URDF through `urdf-rs`, DH tables in TOML, built-ins by name) and reading
//! state files. Every error names the file, the field, the value and what was expected.

mod check;
pub mod control_bench;
mod controller_toml;
pub use controller_toml::{controller_spec, estimator_spec, guard_spec};
pub mod dh_toml;
pub mod error;
pub mod identify;
pub mod resolve;
mod resolve_controller;
pub mod run_dir;
pub mod run_summary;
pub mod scenario;
pub mod states;
pub mod sweep;
pub mod thesis_experiments;
pub mod torque_csv;
pub mod urdf;
pub mod urdf_export;
pub mod urdf_write;

pub use error::LoadError;

use sacm_core::model::builtin::builtin;
use sacm_core::Model;

/// Loads `spec`: a path ending in `.urdf` or `.toml`, or a built-in name. `locks` (URDF only)
/// fixes the named joints at the given positions.
///
/// ```
/// let puma = sacm_io::load_model("puma560", &[]).unwrap();
/// assert_eq!(puma.dof(), 6);
/// let err = sacm_io::load_model("puma560", &[("joint1".into(), 0.0)]).unwrap_err();
/// assert!(err.to_string().contains("--lock"));
/// ```
pub fn load_model(spec: &str, locks: &[(String, f64)]) -> Result<Model, LoadError> {
    let lower = spec.to_ascii_lowercase();
    if lower.ends_with(".urdf") {
        let opts = urdf::UrdfOptions {
            locks: locks.to_vec(),
            ..Default::default()
        };
        return urdf::load_urdf_file(spec, &opts);
    }
    if !locks.is_empty() {
        return Err(LoadError::Field {
            field: "--lock".into(),
            value: format!("{locks:?}"),
            expected: format!(
                "no locked joints: locking applies to URDF models, '{spec}' is not one"
            ),
        });
    }
    if lower.ends_with(".toml") {
        return dh_toml::load_dh_file(spec);
    }
    Ok(builtin(spec)?)
}

/// Parses `NAME=VALUE` (a `--lock` argument).
pub fn parse_lock(s: &str) -> Result<(String, f64), LoadError> {
    let (name, value) = s.split_once('=').ok_or_else(|| LoadError::Field {
        field: "--lock".into(),
        value: s.into(),
        expected: "JOINT=VALUE, e.g. panda_finger_joint1=0.02".into(),
    })?;
    let v: f64 = value.trim().parse().map_err(|_| LoadError::Field {
        field: format!("--lock {name}"),
        value: value.into(),
        expected: "a number (rad or m)".into(),
    })?;
    if !v.is_finite() {
        return Err(LoadError::Field {
            field: format!("--lock {name}"),
            value: value.into(),
            expected: "a finite number".into(),
        });
    }
    Ok((name.trim().to_string(), v))
}
