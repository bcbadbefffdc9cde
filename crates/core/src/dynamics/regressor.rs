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

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{
    base_acceleration, check_body_mask, check_len, check_mat, check_ws, joint_axis, DynError, Poses,
};
use crate::model::{Model, BASE, PARAMS_PER_BODY};
use crate::spatial::{Motion, Se3};

/// Workspace of the regressor family.
#[derive(Clone, Debug)]
pub struct RegressorWs {
    pub li: Vec<Se3>,
    pub v: Vec<Motion>,
    pub a: Vec<Motion>,
    /// `axes[i * n + j]`: joint `j`'s axis expressed in body `i`'s frame (for ancestors `j`).
    pub axes: Vec<Motion>,
}

impl RegressorWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            axes: vec![Motion::zero(); n * n],
        }
    }
}

/// Columns of the body wrench basis `A(v, a)` (6 x 10), as (force, moment) pairs.
#[inline]
pub(crate) fn wrench_basis(
    v: &Motion,
    a: &Motion,
) -> [(Vector3<f64>, Vector3<f64>); PARAMS_PER_BODY] {
    let (vl, w) = (&v.v, &v.w);
    let (al, alpha) = (&a.v, &a.w);
    let z = Vector3::zeros();
    let e = [Vector3::x(), Vector3::y(), Vector3::z()];
    let hcol = |ek: &Vector3<f64>| {
        let ekw = ek.cross(w);
        (
            -ek.cross(alpha) - w.cross(&ekw),
            ek.cross(al) + w.cross(&ek.cross(vl)) - vl.cross(&ekw),
        )
    };
    let icol = |emat: Matrix3<f64>| (z, emat * alpha + w.cross(&(emat * w)));
    let sym = |r: usize, c: usize| {
        let mut m = Matrix3::zeros();
        m[(r, c)] = 1.0;
        m[(c, r)] = 1.0;
        m
    };
    [
        (al + w.cross(vl), z),
        hcol(&e[0]),
        hcol(&e[1]),
        hcol(&e[2]),
        icol(sym(0, 0)),
        icol(sym(0, 1)),
        icol(sym(1, 1)),
        icol(sym(0, 2)),
        icol(sym(1, 2)),
        icol(sym(2, 2)),
    ]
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
    regressor_poses(model, ws, Poses::At(q), qd, qdd, bodies, y)
}

pub(crate) fn regressor_poses(
    model: &Model,
    ws: &mut RegressorWs,
    poses: Poses,
    qd: &[f64],
    qdd: &[f64],
    bodies: Option<&[bool]>,
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    check_len("qd", qd, n)?;
    check_len("qdd", qdd, n)?;
    check_mat("regressor", y, n, PARAMS_PER_BODY * n)?;
    let a0 = base_acceleration(model);
    for i in 0..n {
        let li = poses.get(model, i);
        let s = joint_axis(model, i);
        let p = model.parents[i];
        let (vp, ap) = if p == BASE {
            (Motion::zero(), a0)
        } else {
            (ws.v[p], ws.a[p])
        };
        let vj = s.scale(qd[i]);
        let v = li.inv_act_motion(&vp).add(&vj);
        let a = li
            .inv_act_motion(&ap)
            .add(&s.scale(qdd[i]))
            .add(&v.cross_motion(&vj));
        ws.li[i] = li;
        ws.v[i] = v;
        ws.a[i] = a;
        // Ancestor axes in this body's frame.
        ws.axes[i * n + i] = s;
        let mut j = p;
        while j != BASE {
            ws.axes[i * n + j] = li.inv_act_motion(&ws.axes[p * n + j]);
            j = model.parents[j];
        }
        if bodies.is_some_and(|b| !b[i]) {
            continue;
        }
        let basis = wrench_basis(&v, &a);
        for row in 0..n {
            if model.supports(row, i) {
                let sx = &ws.axes[i * n + row];
                for (k, (f, m)) in basis.iter().enumerate() {
                    y[(row, PARAMS_PER_BODY * i + k)] = sx.v.dot(f) + sx.w.dot(m);
                }
            } else {
                for k in 0..PARAMS_PER_BODY {
                    y[(row, PARAMS_PER_BODY * i + k)] = 0.0;
                }
            }
        }
    }
    Ok(())
}
