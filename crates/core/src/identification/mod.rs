//! Off-line identification from recorded data (`sacm identify`): the signal processing that
//! turns a log into accelerations ([`signal`]), the batch least-squares fit of the base
//! parameters with friction and offsets ([`batch`]), and the physically consistent fit
//! ([`consistent`]).

pub mod batch;
pub mod consistent;
pub mod fit;
pub mod log;
pub mod prepare;
pub mod signal;
pub mod spectrum;

pub use fit::{identify, ConsistentResult, Identification, IdentifyConfig};
pub use log::{RobotLog, TorqueTiming};
pub use prepare::{Cutoff, PrepareConfig, Prepared};

/// What went wrong in an identification step; every variant names the input at fault.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum IdentError {
    #[error("{field} = {value}: expected {expected}")]
    Config {
        field: String,
        value: String,
        expected: String,
    },
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        what: String,
        got: usize,
        expected: String,
    },
    #[error("{what}: {why}")]
    Numerical { what: String, why: String },
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynError),
}
