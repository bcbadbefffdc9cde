//! Kinetic and potential energy.
//!
//! `K = sum_i 1/2 v_i^T I_i v_i + 1/2 armature_i qd_i^2` (body twists in body frames; the
//! second term is the rotors'), `P = -sum_i m_i g . c_i` with
//! `c_i` the world position of body `i`'s centre of mass (zero at the world origin, as Pinocchio).

use super::kinematics::{forward_kinematics, KinematicsWs};
use super::rnea::RneaWs;
use super::{check_len, check_ws, joint_axis, joint_pose, DynError};
use crate::model::{Model, BASE};

/// Kinetic energy at `(q, qd)`; uses the velocity part of the Newton-Euler workspace.
pub fn kinetic_energy(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, DynError> {
    let n = model.dof();
    check_ws(ws.twists.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    let mut k = 0.0;
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        let p = model.parents[i];
        let vj = joint_axis(model, i).scale(qd[i]);
        let v = if p == BASE {
            vj
        } else {
            li.inv_act_motion(&ws.twists[p]).add(&vj)
        };
        ws.twists[i] = v;
        k += model.inertias[i].kinetic_energy(&v);
    }
    Ok(k + model.armature_energy(qd))
}

/// Potential energy at `q`.
pub fn potential_energy(model: &Model, ws: &mut KinematicsWs, q: &[f64]) -> Result<f64, DynError> {
    forward_kinematics(model, ws, q)?;
    let g = model.gravity();
    let mut e = 0.0;
    for i in 0..model.dof() {
        let o = &ws.o[i];
        let inertia = &model.inertias[i];
        e -= g.dot(&(o.trans * inertia.mass + o.rot * inertia.h));
    }
    Ok(e)
}

/// Power delivered by joint torques, `tau . qd`.
pub fn power(tau: &[f64], qd: &[f64]) -> f64 {
    tau.iter().zip(qd).map(|(t, v)| t * v).sum()
}
