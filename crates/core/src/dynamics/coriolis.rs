//! Coriolis matrix `C(q, qd)` with `C qd` the velocity-product torque and `Mdot - 2 C` skew.
//!
//! Body-wise factorisation (Echeandia & Wensing 2021; also Pinocchio's choice): with world
//! twists `v_i`, world inertias `I_i`, world joint axes `S_j` and `Sdot_j = v_j x S_j`,
//! `C = sum_i J_i^T (I_i Jdot_i + B_i J_i)` where
//! `B(v) = 1/2 [ (v x*) I - I (v x) + (I v) xbar* ]` and `(f xbar*) m = m x* f`.
//! Then `C qd = sum_i J_i^T (I_i a_bias + v_i x* I_i v_i)` and
//! `Mdot - 2C = sum_i [Jdot^T I J - J^T I Jdot - J^T ((I v) xbar*) J]` is skew.

use nalgebra::DMatrix;

use super::{check_len, check_mat, check_ws, joint_axis, joint_pose, DynError};
use crate::model::{Inertia, Model, BASE};
use crate::spatial::{Motion, Se3};

/// Workspace of the Coriolis family (world-frame quantities).
#[derive(Clone, Debug)]
pub struct CoriolisWs {
    pub o: Vec<Se3>,
    pub v: Vec<Motion>,
    pub s: Vec<Motion>,
    pub sdot: Vec<Motion>,
    pub inertia: Vec<Inertia>,
    /// `F_k = I_i Sdot_k + B_i S_k` for the ancestors of the current body.
    pub f: Vec<crate::spatial::Force>,
}

impl CoriolisWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            o: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            s: vec![Motion::zero(); n],
            sdot: vec![Motion::zero(); n],
            inertia: vec![Inertia::zero(); n],
            f: vec![crate::spatial::Force::zero(); n],
        }
    }
}

/// Coriolis matrix into `c` (`n x n`).
pub fn coriolis_matrix(
    model: &Model,
    ws: &mut CoriolisWs,
    q: &[f64],
    qd: &[f64],
    c: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_mat("coriolis matrix", c, n, n)?;
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        let p = model.parents[i];
        let o = if p == BASE { li } else { ws.o[p].compose(&li) };
        let s = o.act_motion(&joint_axis(model, i));
        let v = if p == BASE {
            s.scale(qd[i])
        } else {
            ws.v[p].add(&s.scale(qd[i]))
        };
        ws.o[i] = o;
        ws.s[i] = s;
        ws.v[i] = v;
        ws.sdot[i] = v.cross_motion(&s);
        ws.inertia[i] = model.inertias[i].transformed(&o);
    }
    c.fill(0.0);
    for i in 0..n {
        let inertia = &ws.inertia[i];
        let v = &ws.v[i];
        let hv = inertia.mul_motion(v);
        let mut k = i;
        while k != BASE {
            let sk = &ws.s[k];
            let b_s = v
                .cross_force(&inertia.mul_motion(sk))
                .sub(&inertia.mul_motion(&v.cross_motion(sk)))
                .add(&sk.cross_force(&hv));
            let fk = inertia.mul_motion(&ws.sdot[k]);
            ws.f[k] = fk.add(&crate::spatial::Force {
                f: b_s.f * 0.5,
                n: b_s.n * 0.5,
            });
            k = model.parents[k];
        }
        let mut j = i;
        while j != BASE {
            let sj = ws.s[j];
            let mut k = i;
            while k != BASE {
                c[(j, k)] += sj.dot(&ws.f[k]);
                k = model.parents[k];
            }
            j = model.parents[j];
        }
    }
    Ok(())
}
