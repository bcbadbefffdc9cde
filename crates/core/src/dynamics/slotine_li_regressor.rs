//! Slotine-Li regressor: `Y(q, qd, qd_r, qdd_r)` with
//! `Y pi = M(q) qdd_r + C(q, qd) qd_r + g(q)`, `C` the Coriolis matrix of
//! [`coriolis_matrix`](super::coriolis_matrix) (`Mdot - 2 C` skew). The joints' armature is
//! not in `pi`: its share is `armature . qdd_r`, added by [`slotine_li_torque`] and by the
//! controllers as a known term.
//!
//! That `C` is `sum_i J_i^T (I_i Jdot_i + B_i(v_i) J_i)` with
//! `B(v) u = 1/2 [ v x* (I u) + u x* (I v) - I (v x u) ]`, so `M qdd_r + C qd_r + g` is the
//! Newton-Euler torque of body wrenches built from three recursions in body frames (base at
//! rest, accelerating at `-g`):
//! `v_i = iXp v_p + S_i qd_i`, `vr_i = iXp vr_p + S_i qdr_i`,
//! `ar_i = iXp ar_p + S_i qddr_i + v_i x S_i qdr_i` (`= J_i qdd_r + Jdot_i qd_r - a_g`), and
//! `f_i = I_i ar_i + B_i(v_i) vr_i = I_i a~_i + 1/2 [ v_i x* (I_i vr_i) + vr_i x* (I_i v_i) ]`
//! with `a~_i = ar_i - 1/2 v_i x vr_i`; `tau_j = S_j^T sum_{i in subtree(j)} jXi* f_i`.
//! (Equivalently `ar'_i = iXp ar'_p + S_i qddr_i + vr_i x S_i qd_i` with
//! `a~_i = ar'_i + 1/2 v_i x vr_i`: both sums differ from `ar_i` by `-/+ 1/2 v_i x vr_i`.)
//! With `qd_r = qd`, `qdd_r = qdd` this is the Newton-Euler wrench `I a + v x* I v`.
//!
//! `f_i` is linear in body `i`'s ten parameters; with `v = (v, w)`, `vr = (vr, wr)`,
//! `a~ = (a, alpha)` the columns are, for `m`: `(a + 1/2 (w x vr + wr x v), 0)`; for `h = m c`
//! along `e_k`: `-e_k x alpha - 1/2 (w x (e_k x wr) + wr x (e_k x w))` (force) and
//! `e_k x a + 1/2 (w x (e_k x vr) + wr x (e_k x v) - v x (e_k x wr) - vr x (e_k x w))`
//! (moment); for the inertia entry with basis `E`: `(0, E alpha + 1/2 (w x E wr + wr x E w))`.
//! `Y[j, 10 i + k] = (S_j in frame i)^T f_i[:, k]` for `j` an ancestor of `i` (or `i`).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{
    base_acceleration, check_body_mask, check_len, check_mat, check_ws, joint_axis, joint_pose,
    DynError,
};
use crate::model::{Model, BASE, PARAMS_PER_BODY};
use crate::spatial::{Force, Motion, Se3};

/// Workspace of the Slotine-Li family (body-frame quantities).
#[derive(Clone, Debug)]
pub struct SlotineLiWs {
    pub li: Vec<Se3>,
    /// Twists from `qd`.
    pub v: Vec<Motion>,
    /// Reference twists from `qd_r`.
    pub vr: Vec<Motion>,
    /// Reference accelerations `J qdd_r + Jdot qd_r - a_g`.
    pub ar: Vec<Motion>,
    /// Body wrenches (for [`slotine_li_torque`]).
    pub f: Vec<Force>,
    /// `axes[i * n + j]`: joint `j`'s axis expressed in body `i`'s frame (for ancestors `j`).
    pub axes: Vec<Motion>,
}

impl SlotineLiWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            vr: vec![Motion::zero(); n],
            ar: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            axes: vec![Motion::zero(); n * n],
        }
    }
}

/// Checks the sizes shared by both entry points.
#[inline]
fn check_inputs(
    model: &Model,
    ws: &SlotineLiWs,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("qd_r", qd_r, n)?;
    check_len("qdd_r", qdd_r, n)
}

/// Forward pass for body `i` at its joint's `[q, qd, qdr, qddr]`: pose, `v_i`, `vr_i`, `ar_i`
/// into the workspace; returns `a~_i = ar_i - 1/2 v_i x vr_i`.
#[inline(always)]
fn forward_body(
    model: &Model,
    ws: &mut SlotineLiWs,
    a0: &Motion,
    i: usize,
    [q, qd, qdr, qddr]: [f64; 4],
) -> Motion {
    let li = joint_pose(model, i, q);
    let s = joint_axis(model, i);
    let p = model.parents[i];
    let (vp, vrp, arp) = if p == BASE {
        (Motion::zero(), Motion::zero(), *a0)
    } else {
        (ws.v[p], ws.vr[p], ws.ar[p])
    };
    let sr = s.scale(qdr);
    let v = li.inv_act_motion(&vp).add(&s.scale(qd));
    let vr = li.inv_act_motion(&vrp).add(&sr);
    let ar = li
        .inv_act_motion(&arp)
        .add(&s.scale(qddr))
        .add(&v.cross_motion(&sr));
    ws.li[i] = li;
    ws.v[i] = v;
    ws.vr[i] = vr;
    ws.ar[i] = ar;
    ar.add(&v.cross_motion(&vr).scale(-0.5))
}

/// Columns of the body wrench basis of `f = I a~ + 1/2 [v x* (I vr) + vr x* (I v)]` (6 x 10).
#[inline]
fn slotine_li_basis(v: &Motion, vr: &Motion, a: &Motion) -> [Force; PARAMS_PER_BODY] {
    let (vl, w) = (&v.v, &v.w);
    let (vrl, wr) = (&vr.v, &vr.w);
    let (al, alpha) = (&a.v, &a.w);
    let z = Vector3::zeros();
    let e = [Vector3::x(), Vector3::y(), Vector3::z()];
    let hcol = |ek: &Vector3<f64>| {
        let ekw = ek.cross(w);
        let ekwr = ek.cross(wr);
        Force {
            f: -ek.cross(alpha) - 0.5 * (w.cross(&ekwr) + wr.cross(&ekw)),
            n: ek.cross(al)
                + 0.5
                    * (w.cross(&ek.cross(vrl)) + wr.cross(&ek.cross(vl))
                        - vl.cross(&ekwr)
                        - vrl.cross(&ekw)),
        }
    };
    let icol = |emat: Matrix3<f64>| Force {
        f: z,
        n: emat * alpha + 0.5 * (w.cross(&(emat * wr)) + wr.cross(&(emat * w))),
    };
    let sym = |r: usize, c: usize| {
        let mut m = Matrix3::zeros();
        m[(r, c)] = 1.0;
        m[(c, r)] = 1.0;
        m
    };
    [
        Force {
            f: al + 0.5 * (w.cross(vrl) + wr.cross(vl)),
            n: z,
        },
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

/// Slotine-Li regressor `Y` (`n x 10 n`, body `i`'s parameters in columns `10 i .. 10 i + 10`):
/// `Y pi = M(q) qdd_r + C(q, qd) qd_r + g(q)`.
pub fn slotine_li_regressor(
    model: &Model,
    ws: &mut SlotineLiWs,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    regressor_impl(model, ws, q, qd, qd_r, qdd_r, None, y)
}

/// The columns of the bodies with `bodies[i]` only (the others' columns are left as they
/// are), and into `known` the other bodies' share of `Y pi` with the model's inertias (one
/// body wrench each instead of ten columns; the rotors' `armature . qdd_r` is not included).
#[allow(clippy::too_many_arguments)]
pub fn slotine_li_regressor_of_bodies(
    model: &Model,
    ws: &mut SlotineLiWs,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    bodies: &[bool],
    y: &mut DMatrix<f64>,
    known: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_body_mask(model, bodies)?;
    check_len("known", known, n)?;
    known.fill(0.0);
    regressor_impl(model, ws, q, qd, qd_r, qdd_r, Some((bodies, known)), y)
}

/// The body wrench `I a~ + 1/2 [v x* (I vr) + vr x* (I v)]` with the body's own inertia.
#[inline]
fn body_wrench(inertia: &crate::model::Inertia, v: &Motion, vr: &Motion, a: &Motion) -> Force {
    let sym = v
        .cross_force(&inertia.mul_motion(vr))
        .add(&vr.cross_force(&inertia.mul_motion(v)));
    let f = inertia.mul_motion(a);
    Force {
        f: f.f + 0.5 * sym.f,
        n: f.n + 0.5 * sym.n,
    }
}

#[allow(clippy::too_many_arguments)]
fn regressor_impl(
    model: &Model,
    ws: &mut SlotineLiWs,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    mut known: Option<(&[bool], &mut [f64])>,
    y: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_inputs(model, ws, q, qd, qd_r, qdd_r)?;
    check_mat("slotine-li regressor", y, n, PARAMS_PER_BODY * n)?;
    let a0 = base_acceleration(model);
    for i in 0..n {
        let a = forward_body(model, ws, &a0, i, [q[i], qd[i], qd_r[i], qdd_r[i]]);
        // Ancestor axes in this body's frame.
        let li = ws.li[i];
        let p = model.parents[i];
        ws.axes[i * n + i] = joint_axis(model, i);
        let mut j = p;
        while j != BASE {
            ws.axes[i * n + j] = li.inv_act_motion(&ws.axes[p * n + j]);
            j = model.parents[j];
        }
        if let Some((bodies, known)) = &mut known {
            if !bodies[i] {
                let f = body_wrench(&model.inertias[i], &ws.v[i], &ws.vr[i], &a);
                let mut j = i;
                while j != BASE {
                    known[j] += ws.axes[i * n + j].dot(&f);
                    j = model.parents[j];
                }
                continue;
            }
        }
        let basis = slotine_li_basis(&ws.v[i], &ws.vr[i], &a);
        for row in 0..n {
            if model.supports(row, i) {
                let sx = &ws.axes[i * n + row];
                for (k, f) in basis.iter().enumerate() {
                    y[(row, PARAMS_PER_BODY * i + k)] = sx.dot(f);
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

/// `M(q) qdd_r + C(q, qd) qd_r + g(q)` into `tau`, with the model's inertias (no regressor).
pub fn slotine_li_torque(
    model: &Model,
    ws: &mut SlotineLiWs,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    tau: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_inputs(model, ws, q, qd, qd_r, qdd_r)?;
    check_len("tau", tau, n)?;
    let a0 = base_acceleration(model);
    for i in 0..n {
        let a = forward_body(model, ws, &a0, i, [q[i], qd[i], qd_r[i], qdd_r[i]]);
        ws.f[i] = body_wrench(&model.inertias[i], &ws.v[i], &ws.vr[i], &a);
    }
    for i in (0..n).rev() {
        let f = ws.f[i];
        tau[i] = joint_axis(model, i).dot(&f) + model.armature[i] * qdd_r[i];
        let p = model.parents[i];
        if p != BASE {
            let fp = ws.li[i].act_force(&f);
            ws.f[p] = ws.f[p].add(&fp);
        }
    }
    Ok(())
}
