//! Forward kinematics of every body and frame, and the geometric Jacobian of a frame.
//!
//! `oMi = oMparent * placement_i * exp(S_i q_i)`; a frame's pose is `oMi * placement_frame`.
//! The Jacobian maps `qd` to the frame origin's linear velocity and the frame's angular
//! velocity, both in world axes (Pinocchio's `LOCAL_WORLD_ALIGNED`), rows `(v, w)`.

use nalgebra::{DMatrix, Vector3};

use super::{check_len, check_mat, check_ws, joint_pose, DynError};
use crate::model::{Model, BASE};
use crate::spatial::Se3;

/// Workspace of the kinematics family.
#[derive(Clone, Debug)]
pub struct KinematicsWs {
    /// Pose of each body in its parent.
    pub li: Vec<Se3>,
    /// Pose of each body in the world.
    pub o: Vec<Se3>,
}

impl KinematicsWs {
    pub fn new(model: &Model) -> Self {
        Self {
            li: vec![Se3::identity(); model.dof()],
            o: vec![Se3::identity(); model.dof()],
        }
    }
    /// World pose of body `i` after [`forward_kinematics`].
    pub fn body_pose(&self, i: usize) -> &Se3 {
        &self.o[i]
    }
}

/// World poses of all bodies at `q` (by the generated kernel of the model's structure when it
/// has one, [`Model::generated_kernel`]).
pub fn forward_kinematics(model: &Model, ws: &mut KinematicsWs, q: &[f64]) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.o.len(), model)?;
    check_len("q", q, n)?;
    if let Some(k) = model.kernel {
        super::generated::forward_kinematics(k, model, q, ws);
        return Ok(());
    }
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        ws.li[i] = li;
        let p = model.parents[i];
        ws.o[i] = if p == BASE { li } else { ws.o[p].compose(&li) };
    }
    Ok(())
}

/// World pose of frame `frame` (needs [`forward_kinematics`] first).
pub fn frame_pose(model: &Model, ws: &KinematicsWs, frame: usize) -> Se3 {
    let f = &model.frames()[frame];
    if f.body == BASE {
        f.placement
    } else {
        ws.o[f.body].compose(&f.placement)
    }
}

/// World position of frame `frame`'s origin (needs [`forward_kinematics`] first): the
/// translation of [`frame_pose`] without its rotation.
#[inline]
pub fn frame_position(model: &Model, ws: &KinematicsWs, frame: usize) -> Vector3<f64> {
    let f = &model.frames()[frame];
    if f.body == BASE {
        f.placement.trans
    } else {
        let o = &ws.o[f.body];
        o.rot * f.placement.trans + o.trans
    }
}

/// World position of frame `frame`'s origin at `q`, without the other bodies' poses when it
/// can: a frame of the last body takes the generated kernel of the model's structure (about
/// 20 operations and 3 `sin_cos` for the thesis arm), any other frame [`forward_kinematics`]
/// and [`frame_position`]. `ws` is scratch: its poses afterwards are not specified.
#[inline(always)]
pub fn frame_position_at(
    model: &Model,
    ws: &mut KinematicsWs,
    q: &[f64],
    frame: usize,
) -> Result<Vector3<f64>, DynError> {
    let n = model.dof();
    let f = &model.frames()[frame];
    if let (Some(k), true, true) = (model.kernel, f.body + 1 == n, q.len() == n) {
        let t = &f.placement.trans;
        let p = super::generated::last_body_point(k, model, q, &[t.x, t.y, t.z]);
        return Ok(Vector3::new(p[0], p[1], p[2]));
    }
    frame_position_by_kinematics(model, ws, q, frame)
}

/// [`frame_position_at`] at two configurations, `q` and `qb` (say the actual and the desired
/// one): a frame of the last body takes the kernel's two-configuration variant, whose joint
/// angles share the SIMD lanes of one `sin_cos_n`.
#[inline(always)]
pub fn frame_positions_at(
    model: &Model,
    ws: &mut KinematicsWs,
    q: &[f64],
    qb: &[f64],
    frame: usize,
) -> Result<[Vector3<f64>; 2], DynError> {
    let n = model.dof();
    let f = &model.frames()[frame];
    if let (Some(k), true, true) = (model.kernel, f.body + 1 == n, q.len() == n && qb.len() == n) {
        let t = &f.placement.trans;
        let p = super::generated::last_body_point_pair(k, model, q, qb, &[t.x, t.y, t.z]);
        return Ok([
            Vector3::new(p[0], p[1], p[2]),
            Vector3::new(p[3], p[4], p[5]),
        ]);
    }
    Ok([
        frame_position_by_kinematics(model, ws, q, frame)?,
        frame_position_by_kinematics(model, ws, qb, frame)?,
    ])
}

/// [`frame_position_at`] without a kernel: [`forward_kinematics`], then [`frame_position`].
#[inline(never)]
fn frame_position_by_kinematics(
    model: &Model,
    ws: &mut KinematicsWs,
    q: &[f64],
    frame: usize,
) -> Result<Vector3<f64>, DynError> {
    forward_kinematics(model, ws, q)?;
    Ok(frame_position(model, ws, frame))
}

/// Geometric Jacobian of frame `frame` (needs [`forward_kinematics`] first), `6 x n`.
pub fn frame_jacobian(
    model: &Model,
    ws: &KinematicsWs,
    frame: usize,
    jac: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let f = &model.frames()[frame];
    let p = frame_pose(model, ws, frame).trans;
    point_jacobian(model, ws, f.body, &p, jac)
}

/// Jacobian of a point `p` (world coordinates) rigidly attached to body `body`: rows are the
/// point's linear velocity and the body's angular velocity, in world axes.
pub fn point_jacobian(
    model: &Model,
    ws: &KinematicsWs,
    body: usize,
    p: &Vector3<f64>,
    jac: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_mat("jacobian", jac, 6, n)?;
    jac.fill(0.0);
    let mut j = body;
    while j != BASE {
        let o = &ws.o[j];
        let u: Vector3<f64> = o.rot * model.axes[j];
        if model.prismatic[j] {
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&u);
        } else {
            let lin = u.cross(&(p - o.trans));
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, j).copy_from(&u);
        }
        j = model.parents[j];
    }
    Ok(())
}

/// Convenience: world position of the model's tip frame at `q`.
pub fn tip_position(
    model: &Model,
    ws: &mut KinematicsWs,
    q: &[f64],
) -> Result<Vector3<f64>, DynError> {
    forward_kinematics(model, ws, q)?;
    Ok(frame_pose(model, ws, model.tip_frame()).trans)
}

/// Checks `q` has the model's size (used by callers that skip [`forward_kinematics`]).
pub fn check_q(model: &Model, q: &[f64]) -> Result<(), DynError> {
    check_len("q", q, model.dof())
}
