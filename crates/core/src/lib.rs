//! # sacm-core
//!
//! Rigid-body dynamics of serial (tree) manipulators with regressors linear in the inertial
//! parameters, the foundation of the switching adaptive control of the thesis
//! (`shared/seed`, corrected by `shared/spec/ERRATA.md`). No I/O, no printing: usable inside
//! someone else's control loop.
//!
//! - [`model`]: kinematic trees, 10-parameter inertias, payloads, friction, built-ins.
//! - [`dynamics`]: forward kinematics, Jacobians, RNEA, CRBA, ABA, Coriolis matrix, energies,
//!   torque and energy regressors, base parameters, and the thesis arm's closed forms.
//! - [`spatial`]: spatial vectors and rigid transforms.

// Joint indices address parallel model and workspace arrays in tree order.
#![allow(clippy::needless_range_loop)]

pub mod dynamics;
pub mod model;
pub mod spatial;

pub use model::{Model, ModelError};
