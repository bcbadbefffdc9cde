//! Rigid-body inertias over a [`Real`]: the model's constant ones applied to motions, and
//! composite ones moved into a parent's frame.

use super::algebra::{e_cross, Frc, Mot, M3, V3};
use super::real::Real;
use super::xf::JointXf;
use crate::model::Inertia;
use crate::model::{JointGeom, JointMotion};

/// `I m` for a constant inertia: `f = m v - h x w`, `n = I_O w + h x v`.
#[inline(always)]
pub(crate) fn inertia_mul<T: Real>(i: &Inertia, m: &Mot<T>) -> Frc<T> {
    Frc {
        f: m.v.scale_c(i.mass).sub(&m.w.c_cross(&i.h)),
        n: m.w.mat_c(&i.i_o).add(&m.v.c_cross(&i.h)),
    }
}

/// `m x S x` for the joint's motion subspace `S` (cheap for a coordinate axis).
#[inline(always)]
pub(crate) fn cross_axis<T: Real>(g: &JointGeom, m: &Mot<T>, x: T) -> Mot<T> {
    match g.motion {
        JointMotion::Axis { axis, neg } => {
            // m x (0, e_k x) = (v x e_k x, w x e_k x).
            let xs = if neg { -x } else { x };
            let ex = |a: &V3<T>| match axis {
                0 => V3::new(T::zero(), a.z * xs, -(a.y * xs)),
                1 => V3::new(-(a.z * xs), T::zero(), a.x * xs),
                _ => V3::new(a.y * xs, -(a.x * xs), T::zero()),
            };
            Mot {
                v: ex(&m.v),
                w: ex(&m.w),
            }
        }
        _ => m.cross_motion(&g.axis_times(x)),
    }
}

/// A rigid-body inertia that changes with the state (a composite inertia).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rig<T> {
    pub m: T,
    pub h: V3<T>,
    pub i: M3<T>,
}

impl<T: Real> Rig<T> {
    #[inline(always)]
    pub fn splat(i: &Inertia) -> Self {
        Self {
            m: T::splat(i.mass),
            h: V3::splat(&i.h),
            i: M3::splat(&i.i_o),
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h.add(&o.h),
            i: self.i.add(&o.i),
        }
    }
    #[inline(always)]
    pub fn mul(&self, m: &Mot<T>) -> Frc<T> {
        Frc {
            f: m.v.scale(self.m).sub(&self.h.cross(&m.w)),
            n: self.i.mul_vec(&m.w).add(&self.h.cross(&m.v)),
        }
    }
    /// `I S` for the joint's motion subspace: for a coordinate axis `e_k`, `(e_k x h, I e_k)`
    /// (signed), read off without products.
    #[inline(always)]
    pub fn mul_axis(&self, g: &JointGeom) -> Frc<T> {
        match g.motion {
            JointMotion::Axis { axis, neg } => Frc {
                f: e_cross(axis, &self.h),
                n: self.i.c[axis],
            }
            .negated_if(neg),
            _ => self.mul(&g.axis_times(T::splat(1.0))),
        }
    }
    /// This inertia, of the body the joint moves, in the parent's frame about its origin:
    /// rotated, then shifted by the body origin `p` (parallel axes: `I' = I + (p . (h + h'))
    /// 1 - h p^T - p h'^T`, `h' = h + m p`).
    #[inline(always)]
    pub fn in_parent(&self, g: &JointGeom, x: &JointXf<T>) -> Self {
        let h = g.rotate_vec(x, &self.h);
        let i = g.rotate_block(x, &self.i);
        let Some(p) = g.origin(x) else {
            return Self { m: self.m, h, i };
        };
        let h2 = h.add(&p.scale(self.m));
        let d = p.dot(&h.add(&h2));
        let mut i2 = i.sub(&M3::outer(&h, &p)).sub(&M3::outer(&p, &h2));
        i2.c[0].x += d;
        i2.c[1].y += d;
        i2.c[2].z += d;
        Self {
            m: self.m,
            h: h2,
            i: i2,
        }
    }
}
