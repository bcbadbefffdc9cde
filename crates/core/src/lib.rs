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
//! - [`control`]: the controllers (PD, computed torque, the adaptive laws, the switching
//!   supervisor) behind one interface.
//! - [`estimation`]: the on-line estimators of the PD mode.
//! - [`config`]: every controller's, estimator's and the supervisor's configuration with its
//!   defaults, and the builders.
//! - [`sim`]: the closed-loop simulator (plant, sensors, actuators, disturbances, events,
//!   trajectories, metrics).
//! - [`linalg`]: small in-place symmetric positive definite routines; [`sin_cos`]: `(sin x,
//!   cos x)` together for the recursions.
//!
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use sacm_core::dynamics::{joint_torque_regressor, rnea, Workspace};
//! use sacm_core::model::builtin::builtin;
//!
//! let model = builtin("thesis-arm").unwrap();
//! let mut ws = Workspace::new(&model); // preallocated once, reused every step
//! let (q, qd, qdd) = ([0.1, 0.5, -0.9], [0.2, -0.1, 0.4], [1.0, 2.0, 3.0]);
//! let mut tau = [0.0; 3];
//! rnea(&model, &mut ws.rnea, &q, &qd, &qdd, &mut tau).unwrap();
//! let mut y = DMatrix::zeros(3, model.n_parameters());
//! joint_torque_regressor(&model, &mut ws.regressor, &q, &qd, &qdd, &mut y).unwrap();
//! let tau_y = &y * DVector::from_vec(model.parameters());
//! assert!((tau_y[1] - tau[1]).abs() < 1e-10);
//! ```

// Joint indices address parallel model and workspace arrays in tree order.
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod control;
pub mod dynamics;
pub mod estimation;
pub mod identification;
pub mod linalg;
pub mod model;
pub mod signals;
pub mod sim;
pub mod sin_cos;
pub mod spatial;
pub mod stats;

pub use model::{Model, ModelError};
