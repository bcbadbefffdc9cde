//! The joint-torque regressor over a [`Real`] (see [`crate::dynamics::regressor`] for the
//! wrench basis `A_i(v_i, a_i)`): Newton-Euler's forward pass, each ancestor's joint axis
//! carried down into the body's frame, and `Y[j, 10 i + k] = S_j^T A_i[:, k]`.

use super::algebra::{e_cross, Mot, V3};
use super::real::Real;
use super::rigid::cross_axis;
use super::rnea::{gravity_motion, Xfs};
use super::xf::JointXf;
use crate::model::{Model, BASE, PARAMS_PER_BODY};

/// Scratch of the regressor.
#[derive(Clone, Debug)]
pub(crate) struct RegressorLanes<T> {
    pub xf: Vec<JointXf<T>>,
    pub v: Vec<Mot<T>>,
    pub a: Vec<Mot<T>>,
    /// `axes[i * n + j]`: joint `j`'s axis in body `i`'s frame (`j` an ancestor of `i`).
    pub axes: Vec<Mot<T>>,
}

impl<T: Real> RegressorLanes<T> {
    pub fn new(n: usize) -> Self {
        Self {
            xf: vec![JointXf::zero(); n],
            v: vec![Mot::zero(); n],
            a: vec![Mot::zero(); n],
            axes: vec![Mot::zero(); n * n],
        }
    }
    pub fn len(&self) -> usize {
        self.v.len()
    }
}

/// The body wrench basis `A(v, a)`: the mass column's force (its moment is zero), the three
/// first-moment columns `(force, moment)`, and the six inertia columns' moments (their forces
/// are zero).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn wrench_basis<T: Real>(v: &Mot<T>, a: &Mot<T>) -> (V3<T>, [(V3<T>, V3<T>); 3], [V3<T>; 6]) {
    let (vl, w) = (&v.v, &v.w);
    let (al, alpha) = (&a.v, &a.w);
    let mass = al.add(&w.cross(vl));
    let z = T::zero();
    // E alpha + w x (E w) for the symmetric basis matrices E of I_xx, I_xy, I_yy, I_xz, I_yz, I_zz.
    let inertia = [
        V3::new(alpha.x, z, z).add(&w.cross(&V3::new(w.x, z, z))),
        V3::new(alpha.y, alpha.x, z).add(&w.cross(&V3::new(w.y, w.x, z))),
        V3::new(z, alpha.y, z).add(&w.cross(&V3::new(z, w.y, z))),
        V3::new(alpha.z, z, alpha.x).add(&w.cross(&V3::new(w.z, z, w.x))),
        V3::new(z, alpha.z, alpha.y).add(&w.cross(&V3::new(z, w.z, w.y))),
        V3::new(z, z, alpha.z).add(&w.cross(&V3::new(z, z, w.z))),
    ];
    (
        mass,
        [
            first_moment_column(0, v, a),
            first_moment_column(1, v, a),
            first_moment_column(2, v, a),
        ],
        inertia,
    )
}

/// The wrench basis column of `m c` along `e_k`: `(-e_k x alpha - w x (e_k x w),
/// e_k x a + w x (e_k x v) - v x (e_k x w))`.
#[inline(always)]
fn first_moment_column<T: Real>(k: usize, v: &Mot<T>, a: &Mot<T>) -> (V3<T>, V3<T>) {
    let (vl, w) = (&v.v, &v.w);
    let (al, alpha) = (&a.v, &a.w);
    let ekw = e_cross(k, w);
    (
        e_cross(k, alpha).neg().sub(&w.cross(&ekw)),
        e_cross(k, al)
            .add(&w.cross(&e_cross(k, vl)))
            .sub(&vl.cross(&ekw)),
    )
}

/// `Y(q, qd, qdd)`: `set(row, column, value)` receives every entry of the columns of the
/// bodies with `bodies[i]` (all when `None`), zeros included.
#[inline(always)]
pub(crate) fn regressor<T: Real>(
    model: &Model,
    ws: &mut RegressorLanes<T>,
    xfs: Xfs<T>,
    qd: &[T],
    qdd: &[T],
    bodies: Option<&[bool]>,
    mut set: impl FnMut(usize, usize, T),
) {
    let n = model.dof();
    let a0 = gravity_motion::<T>(model, true);
    xfs.fill(model, &mut ws.xf);
    for i in 0..n {
        let g = &model.geometry[i];
        let x = ws.xf[i];
        let p = model.parents[i];
        let (vp, ap) = if p == BASE {
            (Mot::zero(), g.inv_motion(&x, &a0))
        } else {
            (g.inv_motion(&x, &ws.v[p]), g.inv_motion(&x, &ws.a[p]))
        };
        let v = vp.add(&g.axis_times(qd[i]));
        let a = ap.add(&g.axis_times(qdd[i])).add(&cross_axis(g, &v, qd[i]));
        ws.v[i] = v;
        ws.a[i] = a;
        ws.axes[i * n + i] = g.axis_times(T::splat(1.0));
        let mut j = p;
        while j != BASE {
            ws.axes[i * n + j] = g.inv_motion(&x, &ws.axes[p * n + j]);
            j = model.parents[j];
        }
        if bodies.is_some_and(|b| !b[i]) {
            continue;
        }
        let (mass, h, inertia) = wrench_basis(&v, &a);
        let c0 = PARAMS_PER_BODY * i;
        for row in 0..n {
            if !model.supports(row, i) {
                for k in 0..PARAMS_PER_BODY {
                    set(row, c0 + k, T::zero());
                }
                continue;
            }
            let s = &ws.axes[i * n + row];
            set(row, c0, s.v.dot(&mass));
            for (k, (f, m)) in h.iter().enumerate() {
                set(row, c0 + 1 + k, s.v.dot(f) + s.w.dot(m));
            }
            for (k, m) in inertia.iter().enumerate() {
                set(row, c0 + 4 + k, s.w.dot(m));
            }
        }
    }
}
