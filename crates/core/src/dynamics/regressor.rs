//! Joint-torque regressor: `Y(q, qd, qdd)` with `Y pi = tau` (rigid-body terms; a joint's
//! armature is not an inertial parameter: `tau = Y pi + armature . qdd`, see
//! [`crate::model::Model::add_armature_times`]).
//!
//! The wrench of body `i` is linear in its ten parameters, `f_i = A_i(v_i, a_i) pi_i`
//! (Atkeson, An & Hollerbach 1986), with `v_i`, `a_i` from the Newton-Euler forward pass
//! (base accelerating at `-g`). Writing `v = (v, w)`, `a = (a, alpha)`, the columns of `A_i`
//! are, for `m`: `(a + w x v, 0)`; for `h = m c` along `e_k`:
//! `(-e_k x alpha - w x (e_k x w), e_k x a + w x (e_k x v) - v x (e_k x w))`; for the inertia
//! entry with basis `E`: `(0, E alpha + w x (E w))`. Joint `j` feels body `i` (a descendant
//! or itself) through `Y[j, 10 i + k] = (S_j expressed in frame i)^T A_i[:, k]`.

use nalgebra::DMatrix;

use super::lanes::regressor::{regressor as regressor_lanes, RegressorLanes};
use super::lanes::rnea::Xfs;
use super::{check_body_mask, check_len, check_mat, check_ws, DynError};
use crate::model::{Model, PARAMS_PER_BODY};

/// Workspace of the regressor family.
#[derive(Clone, Debug)]
pub struct RegressorWs {
    pub(crate) lanes: RegressorLanes<f64>,
}

impl RegressorWs {
    pub fn new(model: &Model) -> Self {
        Self {
            lanes: RegressorLanes::new(model.dof()),
        }
    }
}

/// Joint-torque regressor `Y` (`n x 10 n`, body `i`'s parameters in columns `10 i .. 10 i + 10`).
pub fn joint_torque_regressor(
    model: &Model,
    ws: &mut RegressorWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    regressor_impl(model, ws, q, qd, qdd, None, y)
}

/// The columns of the bodies with `bodies[i]` only (the others are left as they are): what an
/// adaptive law needs when only some bodies are estimated.
pub fn joint_torque_regressor_of_bodies(
    model: &Model,
    ws: &mut RegressorWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    bodies: &[bool],
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    check_body_mask(model, bodies)?;
    regressor_impl(model, ws, q, qd, qdd, Some(bodies), y)
}

fn regressor_impl(
    model: &Model,
    ws: &mut RegressorWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    bodies: Option<&[bool]>,
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    check_len("q", q, model.dof())?;
    regressor_poses(model, ws, Xfs::At(q), qd, qdd, bodies, y)
}

pub(crate) fn regressor_poses(
    model: &Model,
    ws: &mut RegressorWs,
    poses: Xfs<f64>,
    qd: &[f64],
    qdd: &[f64],
    bodies: Option<&[bool]>,
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.lanes.len(), model)?;
    check_len("qd", qd, n)?;
    check_len("qdd", qdd, n)?;
    check_mat("regressor", y, n, PARAMS_PER_BODY * n)?;
    let data = y.as_mut_slice();
    regressor_lanes(model, &mut ws.lanes, poses, qd, qdd, bodies, |r, c, v| {
        data[r + c * n] = v;
    });
    Ok(())
}
