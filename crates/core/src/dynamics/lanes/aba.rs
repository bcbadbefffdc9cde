//! The articulated-body algorithm over a [`Real`] (see [`crate::dynamics::aba`] for the
//! passes), with articulated inertias moved to the parent by the two-stage transforms: a
//! rotation about a coordinate axis costs 24 multiplications per 3x3 block instead of 45.

use super::algebra::{Frc, Mot, M3};
use super::real::Real;
use super::rigid::{cross_axis, inertia_mul};
use super::rnea::{gravity_motion, Xfs};
use super::xf::JointXf;
use crate::model::{JointGeom, JointMotion};
use crate::model::{Model, BASE};

/// An articulated inertia by blocks acting on `(v, w)`: `f = A v + B w`, `n = B^T v + C w`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Art<T> {
    pub a: M3<T>,
    pub b: M3<T>,
    pub c: M3<T>,
}

impl<T: Real> Art<T> {
    #[inline(always)]
    fn mul(&self, m: &Mot<T>) -> Frc<T> {
        Frc {
            f: self.a.mul_vec(&m.v).add(&self.b.mul_vec(&m.w)),
            n: self.b.tr_mul_vec(&m.v).add(&self.c.mul_vec(&m.w)),
        }
    }
    /// `pXi* Ia iXp`: blocks rotated to the parent's axes, then the reference point shifted
    /// by the body origin `p`: `A' = A`, `B' = B - A [p]`, `C' = C + [p] B + ([p] B)^T - [p] A [p]`.
    #[inline(always)]
    fn in_parent(&self, g: &JointGeom, x: &JointXf<T>) -> Self {
        let a = g.rotate_block(x, &self.a);
        let b = g.rotate_block(x, &self.b);
        let c = g.rotate_block(x, &self.c);
        let Some(p) = g.origin(x) else {
            return Self { a, b, c };
        };
        let ap = a.mul_skew(&p);
        let pb = b.skew_mul(&p);
        let pap = ap.skew_mul(&p);
        Self {
            a,
            b: b.sub(&ap),
            c: c.add(&pb).add(&pb.transpose()).sub(&pap),
        }
    }
}

/// Scratch of the articulated-body algorithm.
#[derive(Clone, Debug)]
pub(crate) struct AbaLanes<T> {
    pub xf: Vec<JointXf<T>>,
    pub v: Vec<Mot<T>>,
    pub c: Vec<Mot<T>>,
    pub ia: Vec<Art<T>>,
    pub pa: Vec<Frc<T>>,
    pub u_vec: Vec<Frc<T>>,
    pub d: Vec<T>,
    pub u: Vec<T>,
    pub a: Vec<Mot<T>>,
}

impl<T: Real> AbaLanes<T> {
    pub fn new(n: usize) -> Self {
        let z = Art {
            a: M3::zero(),
            b: M3::zero(),
            c: M3::zero(),
        };
        Self {
            xf: vec![JointXf::zero(); n],
            v: vec![Mot::zero(); n],
            c: vec![Mot::zero(); n],
            ia: vec![z; n],
            pa: vec![Frc::zero(); n],
            u_vec: vec![Frc::zero(); n],
            d: vec![T::zero(); n],
            u: vec![T::zero(); n],
            a: vec![Mot::zero(); n],
        }
    }
    pub fn len(&self) -> usize {
        self.v.len()
    }
}

/// `IA S`.
#[inline(always)]
fn times_axis<T: Real>(g: &JointGeom, ia: &Art<T>) -> Frc<T> {
    match g.motion {
        JointMotion::Axis { axis, neg } => Frc {
            f: ia.b.c[axis],
            n: ia.c.c[axis],
        }
        .negated_if(neg),
        _ => ia.mul(&g.axis_times(T::splat(1.0))),
    }
}

/// Forward dynamics `qdd` from `tau` at `(q, qd)`; `Err((joint, lane, value))` when a joint's
/// articulated inertia `D` is not positive (in that lane's state).
#[inline(always)]
pub(crate) fn aba<T: Real>(
    model: &Model,
    ws: &mut AbaLanes<T>,
    q: &[T],
    qd: &[T],
    tau: &[T],
    qdd: &mut [T],
) -> Result<(), (usize, usize, f64)> {
    let n = model.dof();
    Xfs::At(q).fill(model, &mut ws.xf);
    for i in 0..n {
        let g = &model.geometry[i];
        let x = ws.xf[i];
        let p = model.parents[i];
        let vj = g.axis_times(qd[i]);
        let v = if p == BASE {
            vj
        } else {
            g.inv_motion(&x, &ws.v[p]).add(&vj)
        };
        ws.c[i] = cross_axis(g, &v, qd[i]);
        let inertia = &model.inertias[i];
        ws.ia[i] = Art {
            a: M3::splat(&nalgebra::Matrix3::from_diagonal_element(inertia.mass)),
            b: M3::splat(&-crate::spatial::skew(&inertia.h)),
            c: M3::splat(&inertia.i_o),
        };
        ws.pa[i] = v.cross_force(&inertia_mul(inertia, &v));
        ws.v[i] = v;
    }
    for i in (0..n).rev() {
        let g = &model.geometry[i];
        let ia = ws.ia[i];
        let uv = times_axis(g, &ia);
        let d = g.axis_dot(&uv) + T::splat(model.armature[i]);
        if let Some((lane, value)) = d.first_not_positive() {
            return Err((i, lane, value));
        }
        let u = tau[i] - g.axis_dot(&ws.pa[i]);
        ws.u_vec[i] = uv;
        ws.d[i] = d;
        ws.u[i] = u;
        let p = model.parents[i];
        if p != BASE {
            let inv_d = T::splat(1.0) / d;
            let (ul, ua) = (uv.f, uv.n);
            let ul_s = ul.scale(inv_d);
            let ua_s = ua.scale(inv_d);
            let art = Art {
                a: ia.a.sub(&M3::outer(&ul_s, &ul)),
                b: ia.b.sub(&M3::outer(&ul_s, &ua)),
                c: ia.c.sub(&M3::outer(&ua_s, &ua)),
            };
            let ui = u * inv_d;
            let pa = ws.pa[i].add(&art.mul(&ws.c[i])).add(&Frc {
                f: ul.scale(ui),
                n: ua.scale(ui),
            });
            let x = ws.xf[i];
            let ia_p = art.in_parent(g, &x);
            let pa_p = g.act_force(&x, &pa);
            let parent = &mut ws.ia[p];
            parent.a = parent.a.add(&ia_p.a);
            parent.b = parent.b.add(&ia_p.b);
            parent.c = parent.c.add(&ia_p.c);
            ws.pa[p] = ws.pa[p].add(&pa_p);
        }
    }
    let a0 = gravity_motion::<T>(model, true);
    for i in 0..n {
        let g = &model.geometry[i];
        let p = model.parents[i];
        let ap = if p == BASE { a0 } else { ws.a[p] };
        let a = g.inv_motion(&ws.xf[i], &ap).add(&ws.c[i]);
        let uv = &ws.u_vec[i];
        let qddi = (ws.u[i] - (a.v.dot(&uv.f) + a.w.dot(&uv.n))) / ws.d[i];
        qdd[i] = qddi;
        ws.a[i] = a.add(&g.axis_times(qddi));
    }
    Ok(())
}
