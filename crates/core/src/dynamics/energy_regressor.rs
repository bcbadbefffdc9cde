//! Energy regressor: `h(q, qd)` with `h . pi = K + P`, split into kinetic and potential rows.
//!
//! For body `i` with twist `(v, w)` in its frame and world pose `(R_i, p_i)`:
//! `K_i = 1/2 m |v|^2 + h . (v x w) + 1/2 w^T I_O w` and `P_i = -m g . p_i - h . (R_i^T g)`.
//! The rotors' energy `1/2 sum armature_i qd_i^2` is not in `h . pi`; it is part of the a
//! priori energy [`energy_regressor_of_bodies`] returns.

use super::kinematics::{forward_kinematics, KinematicsWs};
use super::rnea::RneaWs;
use super::{check_body_mask, check_len, check_ws, joint_axis, DynError};
use crate::model::{Model, BASE, PARAMS_PER_BODY};

/// Writes the kinetic-energy row into `kinetic` and the potential-energy row into `potential`
/// (each of length `10 n`). Uses the kinematics workspace for poses and the velocity part of
/// the Newton-Euler workspace for twists.
pub fn energy_regressor(
    model: &Model,
    kin: &mut KinematicsWs,
    rnea: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    kinetic: &mut [f64],
    potential: &mut [f64],
) -> Result<(), DynError> {
    energy_impl(model, kin, rnea, q, qd, None, kinetic, potential).map(|_| ())
}

/// The rows of the bodies with `bodies[i]` only (the others' entries are left as they are);
/// returns the energy `K + P` of the other bodies with the model's parameters plus the rotors'
/// kinetic energy (armature), the a priori part of an estimator's energy equation.
#[allow(clippy::too_many_arguments)]
pub fn energy_regressor_of_bodies(
    model: &Model,
    kin: &mut KinematicsWs,
    rnea: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    bodies: &[bool],
    kinetic: &mut [f64],
    potential: &mut [f64],
) -> Result<f64, DynError> {
    check_body_mask(model, bodies)?;
    let other = energy_impl(model, kin, rnea, q, qd, Some(bodies), kinetic, potential)?;
    Ok(other + model.armature_energy(qd))
}

#[allow(clippy::too_many_arguments)]
fn energy_impl(
    model: &Model,
    kin: &mut KinematicsWs,
    rnea: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    bodies: Option<&[bool]>,
    kinetic: &mut [f64],
    potential: &mut [f64],
) -> Result<f64, DynError> {
    let n = model.dof();
    check_ws(rnea.twists.len(), model)?;
    check_len("qd", qd, n)?;
    check_len("kinetic energy regressor", kinetic, PARAMS_PER_BODY * n)?;
    check_len("potential energy regressor", potential, PARAMS_PER_BODY * n)?;
    forward_kinematics(model, kin, q)?;
    let g = model.gravity();
    let mut other = 0.0;
    for i in 0..n {
        let li = &kin.li[i];
        let p = model.parents[i];
        let vj = joint_axis(model, i).scale(qd[i]);
        let v = if p == BASE {
            vj
        } else {
            li.inv_act_motion(&rnea.twists[p]).add(&vj)
        };
        rnea.twists[i] = v;
        let (vl, w) = (v.v, v.w);
        let vxw = vl.cross(&w);
        let o = &kin.o[i];
        let gb = o.rot.transpose() * g;
        if bodies.is_some_and(|b| !b[i]) {
            let inertia = model.inertia(i);
            other +=
                inertia.kinetic_energy(&v) - inertia.mass * g.dot(&o.trans) - inertia.h.dot(&gb);
            continue;
        }
        let k = &mut kinetic[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)];
        k.copy_from_slice(&[
            0.5 * vl.norm_squared(),
            vxw.x,
            vxw.y,
            vxw.z,
            0.5 * w.x * w.x,
            w.x * w.y,
            0.5 * w.y * w.y,
            w.x * w.z,
            w.y * w.z,
            0.5 * w.z * w.z,
        ]);
        let pp = &mut potential[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)];
        pp.copy_from_slice(&[
            -g.dot(&o.trans),
            -gb.x,
            -gb.y,
            -gb.z,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]);
    }
    Ok(other)
}
