//! Errors of loading and parsing.

use sacm_core::ModelError;
use thiserror::Error;

#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    #[error("cannot read '{path}': {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("malformed URDF '{path}': {message}")]
    Urdf { path: String, message: String },
    #[error("URDF '{path}': {message}")]
    UnsupportedUrdf { path: String, message: String },
    #[error("URDF '{path}': link '{link}' (moved by joint '{joint}') has no <inertial>, and no link fixed to it has one: expected a mass and an inertia (or lock the joint)")]
    MissingInertial {
        path: String,
        link: String,
        joint: String,
    },
    #[error("'{path}': {message}")]
    Toml { path: String, message: String },
    #[error("'{path}': {source}")]
    Json {
        path: String,
        source: serde_json::Error,
    },
    #[error("{field} is {value}, expected {expected}")]
    Field {
        field: String,
        value: String,
        expected: String,
    },
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("'{path}': {source}")]
    InModel { path: String, source: ModelError },
    /// An error of a field or model built from the file `path`.
    #[error("'{path}': {source}")]
    InFile {
        path: String,
        source: Box<LoadError>,
    },
}

impl LoadError {
    /// `self` naming the file `path` when it does not already.
    pub fn in_file(self, path: &str) -> Self {
        match self {
            LoadError::Field { .. } | LoadError::Model(_) => LoadError::InFile {
                path: path.into(),
                source: Box::new(self),
            },
            other => other,
        }
    }
}
