//! Momentum regressors: `Y_p(q, qd)` with `Y_p pi = M(q) qd` (generalized momentum; a
//! joint's armature adds the known `armature . qd`, which is not in `pi`) and
//! `Y_r(q, qd)` with `Y_r pi = g(q) - dK/dq (q, qd)`, so that Lagrange's equation reads
//! `tau = d/dt (Y_p pi) + Y_r pi`: a least-squares estimator can filter or integrate it and
//! needs no joint accelerations.
//!
//! With body twists `v_i = iXp v_p + S_i qd_i`, the base's `-g` carried into each body,
//! `g_i = iXp g_p` (`g_base = -g`), and the basis inertia `E_k` of parameter `k`
//! (`E_k x = (x, 0)` for `m`, `(-e_k x w, e_k x v)` for `h = m c` along `e_k`, `(0, E w)` for
//! the inertia entry with basis `E`):
//! - `p_j = S_j^T sum_{i in subtree(j)} jXi* I_i v_i`, so `Y_p[j, 10 i + k] = S_j^T (E_k v_i)`;
//! - `dK/dq_j = (v_j x S_j)^T h_j` with `h_j` the momentum of `j`'s subtree in frame `j`
//!   (moving `q_j` turns the subtree about `S_j`: `d v_i = S_j x (v_i - v_j)` and
//!   `d I_i = S_j x* I_i - I_i S_j x`, which leave `-(S_j x v_j)^T I_i v_i`);
//! - `g_j = S_j^T sum_i jXi* I_i g_i`.
//!
//! Hence `Y_r[j, 10 i + k] = S_j^T (E_k g_i) - (v_j x S_j)^T (E_k v_i)`, both motions
//! expressed in frame `i`, for `j` an ancestor of `i` (or `i`); other entries are 0.

use nalgebra::DMatrix;

use super::{
    base_acceleration, check_body_mask, check_len, check_mat, check_ws, joint_axis, joint_pose,
    DynError,
};
use crate::model::{Model, BASE, PARAMS_PER_BODY};
use crate::spatial::{Motion, Se3};

/// Workspace of the momentum regressors (body-frame quantities).
#[derive(Clone, Debug)]
pub struct MomentumRegressorWs {
    pub li: Vec<Se3>,
    pub v: Vec<Motion>,
    /// The base's `-g` expressed in each body's frame.
    pub g: Vec<Motion>,
    /// `axes[i * n + j]`: joint `j`'s axis expressed in body `i`'s frame (for ancestors `j`).
    pub axes: Vec<Motion>,
    /// `sdot[i * n + j]`: `v_j x S_j` expressed in body `i`'s frame (for ancestors `j`).
    pub sdot: Vec<Motion>,
}

impl MomentumRegressorWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            g: vec![Motion::zero(); n],
            axes: vec![Motion::zero(); n * n],
            sdot: vec![Motion::zero(); n * n],
        }
    }
}

/// `s^T (E_k x)` for the ten parameters `k`, where `E_k x` is the column of `I x` for
/// parameter `k` (`(x_v, 0)` for `m`; `(-e_k x x_w, e_k x x_v)` for `h_k`; `(0, E x_w)` for the
/// inertia entry with symmetric basis `E`), in closed form: `s_v . x_v`; the components of
/// `x_v x s_w - x_w x s_v`; `s_w,r x_w,r` and `s_w,r x_w,c + s_w,c x_w,r`.
#[inline]
fn basis_dots(s: &Motion, x: &Motion) -> [f64; PARAMS_PER_BODY] {
    let h = x.v.cross(&s.w) - x.w.cross(&s.v);
    let (sw, w) = (&s.w, &x.w);
    [
        s.v.dot(&x.v),
        h.x,
        h.y,
        h.z,
        sw.x * w.x,
        sw.x * w.y + sw.y * w.x,
        sw.y * w.y,
        sw.x * w.z + sw.z * w.x,
        sw.y * w.z + sw.z * w.y,
        sw.z * w.z,
    ]
}

/// Momentum regressor `y_p` (`y_p pi = M(q) qd`) and the rest of Lagrange's equation `y_r`
/// (`y_r pi = g(q) - dK/dq`), both `n x 10 n`.
pub fn momentum_regressor(
    model: &Model,
    ws: &mut MomentumRegressorWs,
    q: &[f64],
    qd: &[f64],
    y_p: &mut DMatrix<f64>,
    y_r: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    momentum_impl(model, ws, q, qd, None, y_p, y_r)
}

/// The columns of the bodies with `bodies[i]` only (the others' columns are left as they
/// are), and the other bodies' share with the model's parameters: `p_known = sum_i Y_p,i
/// pi_i` and `r_known = sum_i Y_r,i pi_i` over the bodies not in `bodies` (one inertia
/// product per body instead of ten columns). The rotors' momentum is not included.
#[allow(clippy::too_many_arguments)]
pub fn momentum_regressor_of_bodies(
    model: &Model,
    ws: &mut MomentumRegressorWs,
    q: &[f64],
    qd: &[f64],
    bodies: &[bool],
    y_p: &mut DMatrix<f64>,
    y_r: &mut DMatrix<f64>,
    p_known: &mut [f64],
    r_known: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_body_mask(model, bodies)?;
    check_len("p_known", p_known, n)?;
    check_len("r_known", r_known, n)?;
    p_known.fill(0.0);
    r_known.fill(0.0);
    momentum_impl(model, ws, q, qd, Some((bodies, p_known, r_known)), y_p, y_r)
}

type Known<'a> = (&'a [bool], &'a mut [f64], &'a mut [f64]);

fn momentum_impl(
    model: &Model,
    ws: &mut MomentumRegressorWs,
    q: &[f64],
    qd: &[f64],
    mut known: Option<Known>,
    y_p: &mut DMatrix<f64>,
    y_r: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.v.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_mat("momentum regressor", y_p, n, PARAMS_PER_BODY * n)?;
    check_mat("momentum rest regressor", y_r, n, PARAMS_PER_BODY * n)?;
    let a0 = base_acceleration(model);
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        let s = joint_axis(model, i);
        let p = model.parents[i];
        let (vp, gp) = if p == BASE {
            (Motion::zero(), a0)
        } else {
            (ws.v[p], ws.g[p])
        };
        let v = li.inv_act_motion(&vp).add(&s.scale(qd[i]));
        let g = li.inv_act_motion(&gp);
        ws.li[i] = li;
        ws.v[i] = v;
        ws.g[i] = g;
        // Ancestor axes and their rates in this body's frame.
        ws.axes[i * n + i] = s;
        ws.sdot[i * n + i] = v.cross_motion(&s);
        let mut j = p;
        while j != BASE {
            ws.axes[i * n + j] = li.inv_act_motion(&ws.axes[p * n + j]);
            ws.sdot[i * n + j] = li.inv_act_motion(&ws.sdot[p * n + j]);
            j = model.parents[j];
        }
        if let Some((bodies, p_known, r_known)) = &mut known {
            if !bodies[i] {
                // The body's momentum and weight with its own inertia: I v and I g.
                let inertia = &model.inertias[i];
                let iv = inertia.mul_motion(&v);
                let ig = inertia.mul_motion(&g);
                let mut j = i;
                while j != BASE {
                    let sx = &ws.axes[i * n + j];
                    let sd = &ws.sdot[i * n + j];
                    p_known[j] += sx.dot(&iv);
                    r_known[j] += sx.dot(&ig) - sd.dot(&iv);
                    j = model.parents[j];
                }
                continue;
            }
        }
        for row in 0..n {
            let col = PARAMS_PER_BODY * i;
            if model.supports(row, i) {
                let sx = &ws.axes[i * n + row];
                let sd = &ws.sdot[i * n + row];
                let mom = basis_dots(sx, &v);
                let grav = basis_dots(sx, &g);
                let turn = basis_dots(sd, &v);
                for k in 0..PARAMS_PER_BODY {
                    y_p[(row, col + k)] = mom[k];
                    y_r[(row, col + k)] = grav[k] - turn[k];
                }
            } else {
                for k in 0..PARAMS_PER_BODY {
                    y_p[(row, col + k)] = 0.0;
                    y_r[(row, col + k)] = 0.0;
                }
            }
        }
    }
    Ok(())
}
