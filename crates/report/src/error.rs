//! The error type of this crate: every variant names the file it was about.

use std::path::PathBuf;

/// A boxed error from the plotting backend (plotters' error types are generic over the backend).
pub type BoxedError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What went wrong while writing a report file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// Creating, writing or flushing a file or directory failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Building the Arrow record batch failed.
    #[cfg(feature = "parquet")]
    #[error("Arrow error while writing {path}: {source}")]
    Arrow {
        path: PathBuf,
        #[source]
        source: arrow_schema::ArrowError,
    },
    /// The Parquet writer failed.
    #[cfg(feature = "parquet")]
    #[error("Parquet error while writing {path}: {source}")]
    Parquet {
        path: PathBuf,
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// Serialising JSON failed.
    #[error("JSON error while writing {path}: {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// Drawing a figure failed.
    #[error("plotting error while drawing {path}: {source}")]
    Plot {
        path: PathBuf,
        #[source]
        source: BoxedError,
    },
    /// Encoding a PNG failed.
    #[error("PNG encoding error while writing {path}: {source}")]
    Png {
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },
    /// The tape cannot be written as asked (ragged columns, no `t` column, ...).
    #[error("invalid tape for {path}: {reason}")]
    InvalidTape { path: PathBuf, reason: String },
    /// A robot log cannot be read as asked (a missing column, a cell that is not a number).
    #[error("{path}: {field} = {value}: expected {expected}")]
    Log {
        path: PathBuf,
        field: String,
        value: String,
        expected: String,
    },
}

impl ReportError {
    /// The file (or directory) the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            ReportError::Io { path, .. }
            | ReportError::Json { path, .. }
            | ReportError::Plot { path, .. }
            | ReportError::Png { path, .. }
            | ReportError::InvalidTape { path, .. }
            | ReportError::Log { path, .. } => path,
            #[cfg(feature = "parquet")]
            ReportError::Arrow { path, .. } | ReportError::Parquet { path, .. } => path,
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
