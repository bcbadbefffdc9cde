//! The composite-rigid-body mass matrix in the bodies' own frames (Pinocchio's local CRBA),
//! over a [`Real`], and a single-state variant that carries four columns of `M` at once in
//! SIMD lanes.

use super::algebra::{Frc, M3, V3};
use super::real::{Real, F4};
use super::rigid::Rig;
use super::rnea::Xfs;
use super::xf::JointXf;
use crate::model::{Model, BASE};

/// The mass matrix in the bodies' own frames (Pinocchio's local CRBA): composite inertias
/// `Ic_p += pXi* Ic_i iXp`; `F = Ic_i S_i` carried up the chain, `M_ji = S_j^T F` in frame
/// `j`. `set(r, c, value)` receives each entry of the lower-or-upper pair once per pair
/// (`r` an ancestor of `c`, or `c` itself); entries of bodies on different branches are not
/// visited.
#[inline(always)]
pub(crate) fn crba<T: Real>(
    model: &Model,
    ws: &mut CrbaLanes<T>,
    xfs: Xfs<T>,
    mut set: impl FnMut(usize, usize, T),
) {
    let n = model.dof();
    start(model, ws, xfs);
    for i in (0..n).rev() {
        let g = &model.geometry[i];
        let ic = ws.ic[i];
        let mut f = ic.mul_axis(g);
        set(i, i, g.axis_dot(&f) + T::splat(model.armature[i]));
        let mut j = i;
        while model.parents[j] != BASE {
            f = model.geometry[j].act_force(&ws.xf[j], &f);
            j = model.parents[j];
            set(j, i, model.geometry[j].axis_dot(&f));
        }
        let p = model.parents[i];
        if p != BASE {
            let c = ic.in_parent(g, &ws.xf[i]);
            ws.ic[p] = ws.ic[p].add(&c);
        }
    }
}

/// Scratch of the composite-inertia recursion: the joint transforms and composite inertias.
#[derive(Clone, Debug)]
pub(crate) struct CrbaLanes<T> {
    pub xf: Vec<JointXf<T>>,
    pub ic: Vec<Rig<T>>,
}

impl<T: Real> CrbaLanes<T> {
    pub fn new(n: usize) -> Self {
        let zero = Rig {
            m: T::zero(),
            h: V3::zero(),
            i: M3::zero(),
        };
        Self {
            xf: vec![JointXf::zero(); n],
            ic: vec![zero; n],
        }
    }
    pub fn len(&self) -> usize {
        self.xf.len()
    }
}

/// The joint transforms at the state, and every body's own inertia as its composite one.
#[inline(always)]
fn start<T: Real>(model: &Model, ws: &mut CrbaLanes<T>, xfs: Xfs<T>) {
    xfs.fill(model, &mut ws.xf);
    for i in 0..model.dof() {
        ws.ic[i] = Rig::splat(&model.inertias[i]);
    }
}

/// The single-state mass matrix with the columns `F_k = Ic_k S_k` held four to a SIMD
/// register (column `k` in lane `k % 4` of `cols[k / 4]`): at body `i` (leaves first) the
/// columns of its subtree `i .. end_i` are all in `i`'s frame, give `M_ik = S_i^T F_k`, and
/// move to the parent's frame together, one transform per four columns instead of one per
/// column (the same operations per column as [`crba`], so the same bits). Needs the
/// depth-first order ([`Model::subtree_end`](crate::model::Model)); `cols` has
/// `ceil(n / 4)` entries.
#[inline(always)]
pub(crate) fn crba_columns(
    model: &Model,
    ws: &mut CrbaLanes<f64>,
    cols: &mut [Frc<F4>],
    ends: &[usize],
    xfs: Xfs<f64>,
    mut set: impl FnMut(usize, usize, f64),
) {
    let n = model.dof();
    start(model, ws, xfs);
    for i in (0..n).rev() {
        let g = &model.geometry[i];
        let ic = ws.ic[i];
        let f = ic.mul_axis(g);
        let (chunk, lane) = (i / 4, i % 4);
        let col = &mut cols[chunk];
        for (dst, src) in [
            (&mut col.f.x, f.f.x),
            (&mut col.f.y, f.f.y),
            (&mut col.f.z, f.f.z),
            (&mut col.n.x, f.n.x),
            (&mut col.n.y, f.n.y),
            (&mut col.n.z, f.n.z),
        ] {
            dst.0[lane] = src;
        }
        let end = ends[i];
        let last = (end - 1) / 4;
        for c in chunk..=last {
            let d = g.axis_dot(&cols[c]);
            for l in 0..4 {
                let k = 4 * c + l;
                if k >= i && k < end {
                    let v = if k == i {
                        d.0[l] + model.armature[i]
                    } else {
                        d.0[l]
                    };
                    set(i, k, v);
                }
            }
        }
        let p = model.parents[i];
        if p == BASE {
            continue;
        }
        let x = ws.xf[i];
        let x4 = JointXf {
            s: F4::splat(x.s),
            c: F4::splat(x.c),
            r: x.r.map(|r| M3 {
                c: r.c.map(|v| {
                    super::algebra::V3::new(F4::splat(v.x), F4::splat(v.y), F4::splat(v.z))
                }),
            }),
        };
        for c in chunk..=last {
            let moved = g.act_force(&x4, &cols[c]);
            // Lanes past the subtree hold other subtrees' columns (in their own frames):
            // kept. Lanes before it are not computed yet: free.
            if 4 * c + 4 > end && end < n {
                let keep = end - 4 * c;
                let old = cols[c];
                cols[c] = moved;
                for l in keep..4 {
                    for (dst, src) in [
                        (&mut cols[c].f.x, old.f.x),
                        (&mut cols[c].f.y, old.f.y),
                        (&mut cols[c].f.z, old.f.z),
                        (&mut cols[c].n.x, old.n.x),
                        (&mut cols[c].n.y, old.n.y),
                        (&mut cols[c].n.z, old.n.z),
                    ] {
                        dst.0[l] = src.0[l];
                    }
                }
            } else {
                cols[c] = moved;
            }
        }
        let cp = ic.in_parent(g, &ws.xf[i]);
        ws.ic[p] = ws.ic[p].add(&cp);
    }
}
