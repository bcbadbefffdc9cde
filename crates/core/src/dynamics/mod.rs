//! Rigid-body algorithms on a [`Model`], one per file.
//!
//! Every hot function takes `&Model`, a preallocated workspace of its family and caller
//! buffers, and allocates nothing. Joint order, `q`, `qd`, `qdd` and `tau` follow the model's
//! body order; matrices are `nalgebra::DMatrix` sized by the caller (`n x n`, `6 x n`,
//! `n x 10 n`). Sizes are checked and reported as [`DynError::Dimension`].
//!
//! Equations follow Featherstone, *Rigid Body Dynamics Algorithms* (2008), with spatial
//! vectors ordered `(linear, angular)` as in Pinocchio.

pub mod aba;
pub mod all_terms;
pub mod base_parameters;
pub mod batch;
pub mod coriolis;
pub mod crba;
pub mod energy;
pub mod energy_regressor;
pub mod generated;
pub mod kinematics;
pub mod lanes;
pub mod momentum_regressor;
pub mod regressor;
pub mod rnea;
pub mod slotine_li_regressor;
pub mod thesis_closed_form;
pub mod thesis_kinematics;
mod workspace;

pub use aba::aba;
pub use base_parameters::BaseParameters;
pub use batch::{aba_batch, regressor_batch, rnea_batch, BatchWs};
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use energy::{kinetic_energy, potential_energy};
pub use energy_regressor::energy_regressor;
pub use kinematics::{forward_kinematics, frame_jacobian, frame_pose};
pub use momentum_regressor::momentum_regressor;
pub use regressor::joint_torque_regressor;
pub use rnea::{gravity_torque, nonlinear_effects, rnea};
pub use slotine_li_regressor::{slotine_li_regressor, slotine_li_torque};
pub use workspace::Workspace;

use thiserror::Error;

use nalgebra::Matrix3;

use crate::model::{AxisKind, Model};
use crate::sin_cos::sin_cos;
use crate::spatial::{axis_angle, Motion, Se3};

/// Errors of the dynamics algorithms.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DynError {
    #[error("{what} has size {got}, expected {expected}")]
    Dimension {
        what: &'static str,
        got: String,
        expected: String,
    },
    #[error("{what}: the articulated inertia of joint '{joint}' is {value:e}, expected > 0 (singular mass matrix)")]
    Singular {
        what: &'static str,
        joint: String,
        value: f64,
    },
    #[error("batched forward dynamics, state {state}: the articulated inertia of joint '{joint}' is {value:e}, expected > 0 (singular mass matrix)")]
    SingularState {
        state: usize,
        joint: String,
        value: f64,
    },
    #[error("workspace was made for a model with {got} dof, this model has {expected}")]
    Workspace { got: usize, expected: usize },
}

#[inline(always)]
pub(crate) fn check_len(what: &'static str, v: &[f64], n: usize) -> Result<(), DynError> {
    if v.len() != n {
        return Err(length_error(what, v.len(), n));
    }
    Ok(())
}

/// The error of [`check_len`], out of the hot path.
#[cold]
#[inline(never)]
fn length_error(what: &'static str, got: usize, expected: usize) -> DynError {
    DynError::Dimension {
        what,
        got: got.to_string(),
        expected: expected.to_string(),
    }
}

/// A body mask (`bodies[i]`: body `i`'s columns wanted) has one entry per body.
#[inline]
pub(crate) fn check_body_mask(model: &Model, bodies: &[bool]) -> Result<(), DynError> {
    if bodies.len() != model.dof() {
        return Err(DynError::Dimension {
            what: "body mask",
            got: bodies.len().to_string(),
            expected: model.dof().to_string(),
        });
    }
    Ok(())
}

#[inline]
pub(crate) fn check_mat(
    what: &'static str,
    m: &nalgebra::DMatrix<f64>,
    r: usize,
    c: usize,
) -> Result<(), DynError> {
    if m.nrows() != r || m.ncols() != c {
        return Err(DynError::Dimension {
            what,
            got: format!("{}x{}", m.nrows(), m.ncols()),
            expected: format!("{r}x{c}"),
        });
    }
    Ok(())
}

#[inline]
pub(crate) fn check_ws(n_ws: usize, model: &Model) -> Result<(), DynError> {
    if n_ws != model.dof() {
        return Err(DynError::Workspace {
            got: n_ws,
            expected: model.dof(),
        });
    }
    Ok(())
}

/// Pose of body `i` in its parent's frame at joint position `q`.
#[inline(always)]
pub(crate) fn joint_pose(model: &Model, i: usize, q: f64) -> Se3 {
    let p = &model.placements[i];
    let u = &model.axes[i];
    if model.prismatic[i] {
        return Se3 {
            rot: p.rot,
            trans: p.rot * (u * q) + p.trans,
        };
    }
    let r = &p.rot;
    let (c0, c1, c2) = (
        r.column(0).into_owned(),
        r.column(1).into_owned(),
        r.column(2).into_owned(),
    );
    // P R(q) column by column for coordinate axes: R(q) about -e is R(-q) about e.
    let rot = match model.axis_kind[i] {
        AxisKind::Z(sign) => {
            let (s, c) = sin_cos(sign * q);
            Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2])
        }
        AxisKind::X(sign) => {
            let (s, c) = sin_cos(sign * q);
            Matrix3::from_columns(&[c0, c1 * c + c2 * s, c2 * c - c1 * s])
        }
        AxisKind::Y(sign) => {
            let (s, c) = sin_cos(sign * q);
            Matrix3::from_columns(&[c0 * c - c2 * s, c1, c0 * s + c2 * c])
        }
        AxisKind::General => r * axis_angle(u, q),
    };
    Se3 {
        rot,
        trans: p.trans,
    }
}

/// The transforms `parent <- body` of every joint at `q` (to share between algorithms).
pub fn joint_poses(model: &Model, q: &[f64], out: &mut [Se3]) -> Result<(), DynError> {
    let n = model.dof();
    check_len("q", q, n)?;
    if out.len() != n {
        return Err(DynError::Dimension {
            what: "joint poses",
            got: out.len().to_string(),
            expected: n.to_string(),
        });
    }
    for i in 0..n {
        out[i] = joint_pose(model, i, q[i]);
    }
    Ok(())
}

/// Motion subspace of joint `i` (a unit twist in body `i`'s frame).
#[inline]
pub(crate) fn joint_axis(model: &Model, i: usize) -> Motion {
    let u = model.axes[i];
    if model.prismatic[i] {
        Motion {
            v: u,
            w: nalgebra::Vector3::zeros(),
        }
    } else {
        Motion {
            v: nalgebra::Vector3::zeros(),
            w: u,
        }
    }
}

/// Spatial acceleration of the base that stands for gravity (`-g`, Featherstone's trick).
#[inline]
pub(crate) fn base_acceleration(model: &Model) -> Motion {
    Motion {
        v: -model.gravity(),
        w: nalgebra::Vector3::zeros(),
    }
}
