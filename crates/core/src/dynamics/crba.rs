//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.
//!
//! Featherstone 2008, Table 6.2, evaluated in world coordinates (as Pinocchio does): with
//! world joint axes `S_i` and world inertias `I_i`, composite inertias accumulate by plain
//! addition, `Ic_p += Ic_i`, and `M_ji = S_j^T (Ic_i S_i)` for `j` an ancestor of `i` (or
//! `i` itself). Both triangles are written; entries of bodies on different branches are 0.
//! The joints' armatures add to the diagonal, `M_ii += armature_i`.

use nalgebra::DMatrix;

use super::{check_len, check_mat, check_ws, joint_axis, DynError, Poses};
use crate::model::{Inertia, Model, BASE};
use crate::spatial::{Motion, Se3};

/// Workspace of the composite-inertia family.
#[derive(Clone, Debug)]
pub struct CrbaWs {
    /// World pose of each body.
    pub o: Vec<Se3>,
    /// World joint axes.
    pub s: Vec<Motion>,
    /// Composite inertias in world coordinates.
    pub ic: Vec<Inertia>,
}

impl CrbaWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            o: vec![Se3::identity(); n],
            s: vec![Motion::zero(); n],
            ic: vec![Inertia::zero(); n],
        }
    }
}

/// Mass matrix `M(q)` into `m` (`n x n`, symmetric, both triangles written).
pub fn crba(
    model: &Model,
    ws: &mut CrbaWs,
    q: &[f64],
    m: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    check_len("q", q, model.dof())?;
    crba_poses(model, ws, Poses::At(q), m)
}

pub(crate) fn crba_poses(
    model: &Model,
    ws: &mut CrbaWs,
    poses: Poses,
    m: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.o.len(), model)?;
    check_mat("mass matrix", m, n, n)?;
    for i in 0..n {
        let li = poses.get(model, i);
        let p = model.parents[i];
        let o = if p == BASE { li } else { ws.o[p].compose(&li) };
        ws.s[i] = o.act_motion(&joint_axis(model, i));
        ws.ic[i] = model.inertias[i].transformed(&o);
        ws.o[i] = o;
    }
    let data = m.as_mut_slice();
    for i in (0..n).rev() {
        let f = ws.ic[i].mul_motion(&ws.s[i]);
        // Column-major storage: entry (r, c) at r + c n.
        for j in 0..n {
            let v = if model.supports(j, i) {
                ws.s[j].dot(&f)
            } else if model.supports(i, j) {
                continue;
            } else {
                0.0
            };
            data[j + i * n] = v;
            data[i + j * n] = v;
        }
        data[i + i * n] += model.armature[i];
        let p = model.parents[i];
        if p != BASE {
            let c = ws.ic[i];
            ws.ic[p] = ws.ic[p].add(&c);
        }
    }
    Ok(())
}
