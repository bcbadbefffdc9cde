//! Articulated-body algorithm: forward dynamics `qdd = M^-1 (tau - C qd - g)` in O(n).
//!
//! Featherstone 2008, Table 7.1. Pass 1: velocities `v_i`, bias accelerations
//! `c_i = v_i x S_i qd_i`, articulated inertias `IA_i = I_i` and bias forces
//! `pA_i = v_i x* I_i v_i`. Pass 2 (leaves first): `U = IA S`, `D = S^T U`,
//! `u = tau - S^T pA`, `Ia = IA - U U^T / D` (`D` includes the joint's armature), `pa = pA + Ia c + U u / D`, added to the parent
//! through `pXi* Ia iXp`. Pass 3: `a_i = iXp a_p + c_i`, `qdd_i = (u - U^T a_i) / D`,
//! `a_i += S qdd_i`, with the base accelerating at `-g`.

use nalgebra::{Matrix3, Vector3};

use super::{base_acceleration, check_len, check_ws, generated, joint_axis, joint_pose, DynError};
use crate::model::{Inertia, Model, BASE};
use crate::spatial::{skew, Force, Motion, Se3};

/// An articulated-body inertia in blocks, acting on `(v, w)`: `f = A v + B w`,
/// `n = B^T v + C w` (`A`, `C` symmetric).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArticulatedInertia {
    pub a: Matrix3<f64>,
    pub b: Matrix3<f64>,
    pub c: Matrix3<f64>,
}

impl ArticulatedInertia {
    pub fn zero() -> Self {
        Self {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            c: Matrix3::zeros(),
        }
    }
    /// A rigid body: `A = m 1`, `B = -[h]x`, `C = I_O`.
    #[inline]
    pub fn from_inertia(i: &Inertia) -> Self {
        Self {
            a: Matrix3::from_diagonal_element(i.mass),
            b: -skew(&i.h),
            c: i.i_o,
        }
    }
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            f: self.a * m.v + self.b * m.w,
            n: self.b.tr_mul(&m.v) + self.c * m.w,
        }
    }
}

/// Workspace of the articulated-body family.
#[derive(Clone, Debug)]
pub struct AbaWs {
    pub li: Vec<Se3>,
    pub v: Vec<Motion>,
    /// Bias accelerations `v_i x S_i qd_i`.
    pub c: Vec<Motion>,
    pub ia: Vec<ArticulatedInertia>,
    pub pa: Vec<Force>,
    /// `U_i = IA_i S_i`.
    pub u_vec: Vec<Force>,
    pub d: Vec<f64>,
    pub u: Vec<f64>,
    pub a: Vec<Motion>,
}

impl AbaWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            li: vec![Se3::identity(); n],
            v: vec![Motion::zero(); n],
            c: vec![Motion::zero(); n],
            ia: vec![ArticulatedInertia::zero(); n],
            pa: vec![Force::zero(); n],
            u_vec: vec![Force::zero(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            a: vec![Motion::zero(); n],
        }
    }
}

/// `R S R^T` for a symmetric `S`: `T = S R^T`, then the lower triangle of `R T`, mirrored.
#[inline]
fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let t = s * r.transpose();
    let mut o = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..=i {
            let v = r[(i, 0)] * t[(0, j)] + r[(i, 1)] * t[(1, j)] + r[(i, 2)] * t[(2, j)];
            o[(i, j)] = v;
            o[(j, i)] = v;
        }
    }
    o
}

/// `M [p]x`, column `j` being `M (p x e_j)`.
#[inline]
fn mul_skew(m: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix3<f64> {
    let (m0, m1, m2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[
        m1 * p.z - m2 * p.y,
        m2 * p.x - m0 * p.z,
        m0 * p.y - m1 * p.x,
    ])
}

/// `[p]x M`, column `j` being `p x M_j`.
#[inline]
fn skew_mul(p: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        p.cross(&m.column(0)),
        p.cross(&m.column(1)),
        p.cross(&m.column(2)),
    ])
}

/// `pXi* Ia iXp`: an articulated inertia of body `i` expressed in its parent, where `x` is the
/// pose of `i` in the parent: rotate the blocks to parent axes, then shift the reference point
/// by `p` (moments `n' = n + p x f`, velocities `v = v' - p x w'`):
/// `A' = A`, `B' = B - A [p]`, `C' = C + [p] B - B^T [p] - [p] A [p]`. With `X = [p] B`,
/// `[p] B - B^T [p] = X + X^T` (`[p]^T = -[p]`); the symmetric blocks are rotated on one
/// triangle and the skew products use the structure of `[p]` (about 200 multiplications
/// instead of 270).
#[inline]
fn inertia_to_parent(x: &Se3, ia: &ArticulatedInertia) -> ArticulatedInertia {
    let r = &x.rot;
    let p = &x.trans;
    let a = rotate_symmetric(r, &ia.a);
    let b = r * ia.b * r.transpose();
    let c = rotate_symmetric(r, &ia.c);
    let a_p = mul_skew(&a, p);
    let pb = skew_mul(p, &b);
    let pap = skew_mul(p, &a_p);
    ArticulatedInertia {
        a,
        b: b - a_p,
        c: c + pb + pb.transpose() - pap,
    }
}

/// Forward dynamics: joint accelerations `qdd` produced by torques `tau` at `(q, qd)`. Runs
/// the generated kernel of the model's structure when it has one
/// ([`Model::generated_kernel`]).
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
    if let Some(k) = model.kernel {
        return generated::forward_dynamics(k, model, q, qd, tau, qdd).map_err(|(joint, value)| {
            DynError::Singular {
                what: "forward dynamics",
                joint: model.joints()[joint].name.clone(),
                value,
            }
        });
    }
    for i in 0..n {
        let li = joint_pose(model, i, q[i]);
        let vj = joint_axis(model, i).scale(qd[i]);
        let p = model.parents[i];
        let v = if p == BASE {
            vj
        } else {
            li.inv_act_motion(&ws.v[p]).add(&vj)
        };
        ws.c[i] = v.cross_motion(&vj);
        let inertia = &model.inertias[i];
        ws.ia[i] = ArticulatedInertia::from_inertia(inertia);
        ws.pa[i] = v.cross_force(&inertia.mul_motion(&v));
        ws.li[i] = li;
        ws.v[i] = v;
    }
    for i in (0..n).rev() {
        let axis = &model.axes[i];
        let ia = &ws.ia[i];
        // U = IA S with S = (0, u) (revolute) or (u, 0) (prismatic).
        let (u_vec, d, s_dot_pa) = if model.prismatic[i] {
            let ul = ia.a * axis;
            (
                Force {
                    f: ul,
                    n: ia.b.tr_mul(axis),
                },
                axis.dot(&ul),
                axis.dot(&ws.pa[i].f),
            )
        } else {
            let ua = ia.c * axis;
            (
                Force {
                    f: ia.b * axis,
                    n: ua,
                },
                axis.dot(&ua),
                axis.dot(&ws.pa[i].n),
            )
        };
        let d = d + model.armature[i];
        if d.is_nan() || d <= 0.0 {
            return Err(DynError::Singular {
                what: "forward dynamics",
                joint: model.joints()[i].name.clone(),
                value: d,
            });
        }
        let u = tau[i] - s_dot_pa;
        ws.u_vec[i] = u_vec;
        ws.d[i] = d;
        ws.u[i] = u;
        let p = model.parents[i];
        if p != BASE {
            let inv_d = 1.0 / d;
            let (ul, ua): (Vector3<f64>, Vector3<f64>) = (u_vec.f, u_vec.n);
            let ul_s = ul * inv_d;
            let ua_s = ua * inv_d;
            let art = ArticulatedInertia {
                a: ia.a - ul_s * ul.transpose(),
                b: ia.b - ul_s * ua.transpose(),
                c: ia.c - ua_s * ua.transpose(),
            };
            let pa = ws.pa[i].add(&art.mul_motion(&ws.c[i])).add(&Force {
                f: ul * (u * inv_d),
                n: ua * (u * inv_d),
            });
            let li = ws.li[i];
            let ia_p = inertia_to_parent(&li, &art);
            let pa_p = li.act_force(&pa);
            let parent = &mut ws.ia[p];
            parent.a += ia_p.a;
            parent.b += ia_p.b;
            parent.c += ia_p.c;
            ws.pa[p] = ws.pa[p].add(&pa_p);
        }
    }
    let a0 = base_acceleration(model);
    for i in 0..n {
        let p = model.parents[i];
        let ap = if p == BASE { a0 } else { ws.a[p] };
        let a = ws.li[i].inv_act_motion(&ap).add(&ws.c[i]);
        let qddi = (ws.u[i] - a.dot(&ws.u_vec[i])) / ws.d[i];
        qdd[i] = qddi;
        ws.a[i] = a.add(&joint_axis(model, i).scale(qddi));
    }
    Ok(())
}
