//! Recursive Newton-Euler inverse dynamics: `tau = M(q) qdd + C(q, qd) qd + g(q)`.
//!
//! Forward pass (Featherstone 2008, Table 5.1): `v_i = iXp v_p + S_i qd_i`,
//! `a_i = iXp a_p + S_i qdd_i + v_i x S_i qd_i`, with the base accelerating at `-g` so that
//! gravity enters every body. Body wrench `f_i = I_i a_i + v_i x* I_i v_i`. Backward pass:
//! `tau_i = S_i^T f_i`, `f_p += pXi* f_i`. The joint's armature adds `armature_i qdd_i`
//! wherever the acceleration enters (so `M` here is the mass matrix of [`super::crba()`]).

use super::{base_acceleration, check_len, check_ws, generated, joint_axis, DynError, Poses};
use crate::model::{Model, BASE};
use crate::spatial::{Force, Motion, Se3};

/// Workspace of the Newton-Euler family.
#[derive(Clone, Debug)]
pub struct RneaWs {
    pub li: Vec<Se3>,
    pub v: Vec<Motion>,
    pub a: Vec<Motion>,
    pub f: Vec<Force>,
}

impl RneaWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
        }
    }
}

/// What enters the recursion: velocities, accelerations and gravity can each be switched off.
#[inline]
fn rnea_impl(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
    tau: &mut [f64],
) -> Result<(), DynError> {
    check_len("q", q, model.dof())?;
    rnea_poses(model, ws, Poses::At(q), qd, qdd, gravity, tau)
}

#[inline]
pub(crate) fn rnea_poses(
    model: &Model,
    ws: &mut RneaWs,
    poses: Poses,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
    tau: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    if let Some(qd) = qd {
        check_len("qd", qd, n)?;
    }
    if let Some(qdd) = qdd {
        check_len("qdd", qdd, n)?;
    }
    check_len("tau", tau, n)?;
    let a0 = if gravity {
        base_acceleration(model)
    } else {
        Motion::zero()
    };
    for i in 0..n {
        let li = poses.get(model, i);
        let s = joint_axis(model, i);
        let p = model.parents[i];
        let (vp, ap) = if p == BASE {
            (Motion::zero(), a0)
        } else {
            (ws.v[p], ws.a[p])
        };
        let mut v = li.inv_act_motion(&vp);
        let mut a = li.inv_act_motion(&ap);
        if let Some(qd) = qd {
            let vj = s.scale(qd[i]);
            v = v.add(&vj);
            a = a.add(&v.cross_motion(&vj));
        }
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[i]));
        }
        let inertia = &model.inertias[i];
        let mut f = inertia.mul_motion(&a);
        if qd.is_some() {
            f = f.add(&v.cross_force(&inertia.mul_motion(&v)));
        }
        ws.li[i] = li;
        ws.v[i] = v;
        ws.a[i] = a;
        ws.f[i] = f;
    }
    for i in (0..n).rev() {
        let f = ws.f[i];
        tau[i] = joint_axis(model, i).dot(&f);
        if let Some(qdd) = qdd {
            tau[i] += model.armature[i] * qdd[i];
        }
        let p = model.parents[i];
        if p != BASE {
            let fp = ws.li[i].act_force(&f);
            ws.f[p] = ws.f[p].add(&fp);
        }
    }
    Ok(())
}

/// Inverse dynamics `tau = M qdd + C qd + g` (rigid-body terms; friction is separate).
pub fn rnea(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), DynError> {
    if let Some(k) = model.kernel {
        let n = model.dof();
        check_ws(ws.v.len(), model)?;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        check_len("qdd", qdd, n)?;
        check_len("tau", tau, n)?;
        generated::inverse_dynamics(k, model, q, qd, qdd, tau);
        return Ok(());
    }
    rnea_impl(model, ws, q, Some(qd), Some(qdd), true, tau)
}

/// Nonlinear effects `C(q, qd) qd + g(q)`.
pub fn nonlinear_effects(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, Some(qd), None, true, out)
}

/// Gravity torque `g(q)`.
pub fn gravity_torque(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, None, None, true, out)
}

/// Velocity-product torque `C(q, qd) qd` (no gravity).
pub fn velocity_torque(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, Some(qd), None, false, out)
}

/// `M(q) qdd` alone (no velocity, no gravity).
pub fn mass_times(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, None, Some(qdd), false, out)
}
