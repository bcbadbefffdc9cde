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

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{base_acceleration, check_len, check_mat, check_ws, joint_axis, joint_pose, DynError};
use crate::model::{Model, BASE, PARAMS_PER_BODY};
use crate::spatial::{Force, Motion, Se3};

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

/// `E_k x` for the ten parameters: the columns of `I x` as a linear map of `pi`.
#[inline]
fn momentum_basis(x: &Motion) -> [Force; PARAMS_PER_BODY] {
    let (xl, w) = (&x.v, &x.w);
    let z = Vector3::zeros();
    let e = [Vector3::x(), Vector3::y(), Vector3::z()];
    let hcol = |ek: &Vector3<f64>| Force {
        f: -ek.cross(w),
        n: ek.cross(xl),
    };
    let icol = |emat: Matrix3<f64>| Force { f: z, n: emat * w };
    let sym = |r: usize, c: usize| {
        let mut m = Matrix3::zeros();
        m[(r, c)] = 1.0;
        m[(c, r)] = 1.0;
        m
    };
    [
        Force { f: *xl, n: z },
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
        let mom = momentum_basis(&v);
        let grav = momentum_basis(&g);
        for row in 0..n {
            let col = PARAMS_PER_BODY * i;
            if model.supports(row, i) {
                let sx = &ws.axes[i * n + row];
                let sd = &ws.sdot[i * n + row];
                for k in 0..PARAMS_PER_BODY {
                    y_p[(row, col + k)] = sx.dot(&mom[k]);
                    y_r[(row, col + k)] = sx.dot(&grav[k]) - sd.dot(&mom[k]);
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
