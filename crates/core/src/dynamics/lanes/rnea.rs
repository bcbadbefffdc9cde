//! Newton-Euler inverse dynamics and the composite-rigid-body mass matrix over a [`Real`]
//! (one state or four), on the two-stage joint transforms of [`super::xf`].

use super::algebra::{Frc, Mot, V3};
use super::real::Real;
use super::rigid::{cross_axis, inertia_mul};
use super::xf::JointXf;
use crate::model::{Model, BASE};

/// Where the joint transforms come from: computed from `q`, or given (computed once and
/// shared between algorithms at the same `q`).
#[derive(Clone, Copy)]
pub(crate) enum Xfs<'a, T> {
    At(&'a [T]),
    Given(&'a [JointXf<T>]),
}

impl<T: Real> Xfs<'_, T> {
    /// Every joint's transform into `out`, the sines of all joints taken together
    /// ([`Real::sin_cos_each`]).
    #[inline(always)]
    pub fn fill(&self, model: &Model, out: &mut [JointXf<T>]) {
        match self {
            Xfs::At(q) => T::sin_cos_each(&q[..model.dof()], |i, s, c| {
                out[i] = model.geometry[i].at_sin_cos(q[i], s, c);
            }),
            Xfs::Given(x) => out[..model.dof()].copy_from_slice(&x[..model.dof()]),
        }
    }
}

/// Scratch of the Newton-Euler recursion.
#[derive(Clone, Debug)]
pub(crate) struct RneaLanes<T> {
    pub xf: Vec<JointXf<T>>,
    pub v: Vec<Mot<T>>,
    pub a: Vec<Mot<T>>,
    pub f: Vec<Frc<T>>,
}

impl<T: Real> RneaLanes<T> {
    pub fn new(n: usize) -> Self {
        Self {
            xf: vec![JointXf::zero(); n],
            v: vec![Mot::zero(); n],
            a: vec![Mot::zero(); n],
            f: vec![Frc::zero(); n],
        }
    }
    pub fn len(&self) -> usize {
        self.v.len()
    }
}

/// The base's spatial acceleration standing for gravity (`-g`).
#[inline(always)]
pub(crate) fn gravity_motion<T: Real>(model: &Model, gravity: bool) -> Mot<T> {
    let mut a0 = Mot::zero();
    if gravity {
        a0.v = V3::splat(&-model.gravity());
    }
    a0
}

/// `tau = M qdd + C qd + g` with each of velocity, acceleration and gravity optional (the
/// joints' armatures add `armature qdd`). Sizes are the caller's to check.
#[inline(always)]
pub(crate) fn rnea<T: Real>(
    model: &Model,
    ws: &mut RneaLanes<T>,
    xfs: Xfs<T>,
    qd: Option<&[T]>,
    qdd: Option<&[T]>,
    gravity: bool,
    tau: &mut [T],
) {
    let n = model.dof();
    let a0 = gravity_motion::<T>(model, gravity);
    xfs.fill(model, &mut ws.xf);
    for i in 0..n {
        let g = &model.geometry[i];
        let x = ws.xf[i];
        let p = model.parents[i];
        let (mut v, mut a) = if p == BASE {
            (Mot::zero(), g.inv_motion(&x, &a0))
        } else {
            (g.inv_motion(&x, &ws.v[p]), g.inv_motion(&x, &ws.a[p]))
        };
        if let Some(qd) = qd {
            v = v.add(&g.axis_times(qd[i]));
            a = a.add(&cross_axis(g, &v, qd[i]));
        }
        if let Some(qdd) = qdd {
            a = a.add(&g.axis_times(qdd[i]));
        }
        let inertia = &model.inertias[i];
        let mut f = inertia_mul(inertia, &a);
        if qd.is_some() {
            f = f.add(&v.cross_force(&inertia_mul(inertia, &v)));
        }
        ws.v[i] = v;
        ws.a[i] = a;
        ws.f[i] = f;
    }
    for i in (0..n).rev() {
        let g = &model.geometry[i];
        let f = ws.f[i];
        let mut t = g.axis_dot(&f);
        if let Some(qdd) = qdd {
            t += qdd[i] * model.armature[i];
        }
        tau[i] = t;
        let p = model.parents[i];
        if p != BASE {
            let fp = g.act_force(&ws.xf[i], &f);
            ws.f[p] = ws.f[p].add(&fp);
        }
    }
}
