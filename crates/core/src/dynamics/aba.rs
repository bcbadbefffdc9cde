//! Articulated-body algorithm: forward dynamics `qdd = M^-1 (tau - C qd - g)` in O(n).
//!
//! Featherstone 2008, Table 7.1. Pass 1: velocities `v_i`, bias accelerations
//! `c_i = v_i x S_i qd_i`, articulated inertias `IA_i = I_i` and bias forces
//! `pA_i = v_i x* I_i v_i`. Pass 2 (leaves first): `U = IA S`, `D = S^T U`,
//! `u = tau - S^T pA`, `Ia = IA - U U^T / D`, `pa = pA + Ia c + U u / D`, added to the parent
//! through `pXi* Ia iXp`. Pass 3: `a_i = iXp a_p + c_i`, `qdd_i = (u - U^T a_i) / D`,
//! `a_i += S qdd_i`, with the base accelerating at `-g`.

use nalgebra::{Matrix6, Vector6};

use super::{base_acceleration, check_len, check_ws, joint_axis, joint_pose, DynError};
use crate::model::{Inertia, Model, BASE};
use crate::spatial::{skew, Motion, Se3};

/// Workspace of the articulated-body family.
#[derive(Clone, Debug)]
pub struct AbaWs {
    pub li: Vec<Se3>,
    pub v: Vec<Motion>,
    pub c: Vec<Vector6<f64>>,
    pub ia: Vec<Matrix6<f64>>,
    pub pa: Vec<Vector6<f64>>,
    pub u_vec: Vec<Vector6<f64>>,
    pub d: Vec<f64>,
    pub u: Vec<f64>,
    pub a: Vec<Vector6<f64>>,
}

impl AbaWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            c: vec![Vector6::zeros(); n],
            ia: vec![Matrix6::zeros(); n],
            pa: vec![Vector6::zeros(); n],
            u_vec: vec![Vector6::zeros(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            a: vec![Vector6::zeros(); n],
        }
    }
}

/// 6x6 spatial inertia `[[m 1, -[h]x], [[h]x, I_O]]` acting on `(v, w)`.
#[inline]
pub fn spatial_matrix(i: &Inertia) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let sh = skew(&i.h);
    m[(0, 0)] = i.mass;
    m[(1, 1)] = i.mass;
    m[(2, 2)] = i.mass;
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sh));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&sh);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&i.i_o);
    m
}

/// `pXi* Ia iXp`: an articulated inertia of body `i` expressed in its parent, where `x` is the
/// pose of `i` in the parent. With `X = [[R, [p]R], [0, R]]` (motion, child to parent) this is
/// `X^-T Ia X^-1`, computed blockwise.
#[inline]
fn inertia_to_parent(x: &Se3, ia: &Matrix6<f64>) -> Matrix6<f64> {
    let r = &x.rot;
    let rt = r.transpose();
    let sp = skew(&x.trans);
    // Rotate: blocks A, B, C of [[A, B], [B^T, C]] to parent axes.
    let a = r * ia.fixed_view::<3, 3>(0, 0) * rt;
    let b = r * ia.fixed_view::<3, 3>(0, 3) * rt;
    let c = r * ia.fixed_view::<3, 3>(3, 3) * rt;
    // Shift the reference point by p: force moment n' = n + p x f, motion v = v' - p x w'.
    // Ia' = [[A, B - A[p]], [B^T + [p]A, C + [p]B - B^T[p] - [p]A[p]]] (with [p]^T = -[p]).
    let a_sp = a * sp;
    let b2 = b - a_sp;
    let c2 = c + sp * b - b.transpose() * sp - sp * a_sp;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b2);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b2.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c2);
    out
}

#[inline]
fn force_to_parent(x: &Se3, f: &Vector6<f64>) -> Vector6<f64> {
    let lin = x.rot * f.fixed_rows::<3>(0);
    let n = x.rot * f.fixed_rows::<3>(3) + x.trans.cross(&lin);
    Vector6::new(lin.x, lin.y, lin.z, n.x, n.y, n.z)
}

#[inline]
fn motion_from_parent(x: &Se3, m: &Vector6<f64>) -> Vector6<f64> {
    let w = m.fixed_rows::<3>(3).into_owned();
    let v = m.fixed_rows::<3>(0).into_owned();
    let rt = x.rot.transpose();
    let w2 = rt * w;
    let v2 = rt * (v - x.trans.cross(&w));
    Vector6::new(v2.x, v2.y, v2.z, w2.x, w2.y, w2.z)
}

/// Forward dynamics: joint accelerations `qdd` produced by torques `tau` at `(q, qd)`.
pub fn aba(
    model: &Model,
    ws: &mut AbaWs,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("tau", tau, n)?;
    check_len("qdd", qdd, n)?;
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        let vj = joint_axis(model, i).scale(qd[i]);
        let p = model.parents[i];
        let v = if p == BASE {
            vj
        } else {
            li.inv_act_motion(&ws.v[p]).add(&vj)
        };
        ws.c[i] = v.cross_motion(&vj).to_vector();
        let inertia = &model.inertias[i];
        ws.ia[i] = spatial_matrix(inertia);
        ws.pa[i] = v.cross_force(&inertia.mul_motion(&v)).to_vector();
        ws.li[i] = li;
        ws.v[i] = v;
    }
    for i in (0..n).rev() {
        let s = joint_axis(model, i).to_vector();
        let u_vec = ws.ia[i] * s;
        let d = s.dot(&u_vec);
        if d.is_nan() || d <= 0.0 {
            return Err(DynError::Singular {
                what: "forward dynamics",
                joint: model.joints()[i].name.clone(),
                value: d,
            });
        }
        let u = tau[i] - s.dot(&ws.pa[i]);
        ws.u_vec[i] = u_vec;
        ws.d[i] = d;
        ws.u[i] = u;
        let p = model.parents[i];
        if p != BASE {
            let ia = ws.ia[i] - u_vec * (u_vec.transpose() / d);
            let pa = ws.pa[i] + ia * ws.c[i] + u_vec * (u / d);
            let ia_p = inertia_to_parent(&ws.li[i], &ia);
            let pa_p = force_to_parent(&ws.li[i], &pa);
            ws.ia[p] += ia_p;
            ws.pa[p] += pa_p;
        }
    }
    let a0 = base_acceleration(model).to_vector();
    for i in 0..n {
        let p = model.parents[i];
        let ap = if p == BASE { a0 } else { ws.a[p] };
        let a = motion_from_parent(&ws.li[i], &ap) + ws.c[i];
        let qddi = (ws.u[i] - ws.u_vec[i].dot(&a)) / ws.d[i];
        qdd[i] = qddi;
        ws.a[i] = a + joint_axis(model, i).to_vector() * qddi;
    }
    Ok(())
}
