//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.
//!
//! Featherstone 2008, Table 6.2: composite inertias `Ic_p += pXi* Ic_i iXp`, then
//! `F = Ic_i S_i`, `M_ii = S_i^T F`, and `M_ji = S_j^T (jXi* F)` up the ancestors of `i`.
//! Both triangles are written.

use nalgebra::DMatrix;

use super::{check_len, check_mat, check_ws, joint_axis, joint_pose, DynError};
use crate::model::{Inertia, Model, BASE};
use crate::spatial::Se3;

/// Workspace of the composite-inertia family.
#[derive(Clone, Debug)]
pub struct CrbaWs {
    pub li: Vec<Se3>,
    pub ic: Vec<Inertia>,
}

impl CrbaWs {
    pub fn new(model: &Model) -> Self {
        Self { li: vec![Se3::identity(); model.dof()], ic: vec![Inertia::zero(); model.dof()] }
    }
}

/// Mass matrix `M(q)` into `m` (`n x n`, symmetric, both triangles written).
pub fn crba(model: &Model, ws: &mut CrbaWs, q: &[f64], m: &mut DMatrix<f64>) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.li.len(), model)?;
    check_len("q", q, n)?;
    check_mat("mass matrix", m, n, n)?;
    for i in 0..n {
        ws.li[i] = joint_pose(model, i, q[i]);
        ws.ic[i] = model.inertias[i];
    }
    // Composite inertias and the rows of M, leaves first.
    for i in (0..n).rev() {
        let mut f = ws.ic[i].mul_motion(&joint_axis(model, i));
        m[(i, i)] = joint_axis(model, i).dot(&f);
        let mut j = i;
        while model.parents[j] != BASE {
            f = ws.li[j].act_force(&f);
            j = model.parents[j];
            let mji = joint_axis(model, j).dot(&f);
            m[(j, i)] = mji;
            m[(i, j)] = mji;
        }
        let p = model.parents[i];
        if p != BASE {
            let t = ws.ic[i].transformed(&ws.li[i]);
            ws.ic[p] = ws.ic[p].add(&t);
        }
    }
    // Entries between bodies on different branches are zero.
    for i in 0..n {
        for j in 0..i {
            if !model.supports(j, i) {
                m[(i, j)] = 0.0;
                m[(j, i)] = 0.0;
            }
        }
    }
    Ok(())
}
