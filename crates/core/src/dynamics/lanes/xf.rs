//! Joint transforms applied by the cheapest operations their kind allows: the joint's motion
//! (a rotation about a coordinate axis: four multiplications per vector; about a general
//! axis; or a translation), then the constant placement's rotation (none for the identity;
//! four multiplications per vector for one about a coordinate axis; a general one is composed
//! with the joint's rotation once per state, `P J(q)`, so each use costs one 3x3 product) and
//! its offset (skipped when zero).
//!
//! The body's pose in its parent is `X = (P, t) . J(q)`, the same transform as
//! [`crate::dynamics::joint_pose`] (`rot = P R(q)`, `trans = t`, or `trans = t + P u q` for a
//! prismatic joint), so every algorithm computes the same quantities as with full 3x3
//! products, in fewer operations (Featherstone's axis-aligned joint trick, specialised at
//! load time: the kinds are found when the model is built, [`crate::model::JointGeom`]).

use super::algebra::{Frc, Mot, Rotation, M3, V3};
use super::real::Real;
use crate::model::{JointGeom, JointMotion, PlaceRot};

impl JointGeom {
    /// `P v`.
    #[inline(always)]
    pub fn place<T: Real>(&self, v: &V3<T>) -> V3<T> {
        match &self.rot {
            PlaceRot::Identity => *v,
            PlaceRot::Axis { axis, s, c } => rotate_axis(*axis, T::splat(*s), T::splat(*c), v),
            PlaceRot::General(r) => v.mat_c(r),
        }
    }

    /// `P^T v`.
    #[inline(always)]
    pub fn place_tr<T: Real>(&self, v: &V3<T>) -> V3<T> {
        match &self.rot {
            PlaceRot::Identity => *v,
            PlaceRot::Axis { axis, s, c } => rotate_axis(*axis, T::splat(-*s), T::splat(*c), v),
            PlaceRot::General(r) => v.mat_c_tr(r),
        }
    }

    /// `t x v`.
    #[inline(always)]
    fn t_cross<T: Real>(&self, v: &V3<T>) -> V3<T> {
        v.c_cross(&self.t)
    }

    /// The joint's transform at `q`, given `(sin q, cos q)` (ignored by a prismatic joint;
    /// [`crate::dynamics::lanes::rnea::Xfs::fill`] takes the sines of all joints at once). A
    /// general placement rotation is composed with the joint's rotation once here (`P J(q)`,
    /// 12 multiplications for a coordinate axis), so that each later use costs one 3x3
    /// product instead of two.
    #[inline(always)]
    pub fn at_sin_cos<T: Real>(&self, q: T, s: T, c: T) -> JointXf<T> {
        let (s, c) = match self.motion {
            JointMotion::Prismatic(_) => (q, T::zero()),
            JointMotion::Axis { neg: true, .. } => (-s, c),
            _ => (s, c),
        };
        let mut x = JointXf { s, c, r: None };
        if let PlaceRot::General(p) = &self.rot {
            let p = M3::splat(p);
            x.r = Some(match self.motion {
                JointMotion::Prismatic(_) => p,
                JointMotion::Axis { axis, .. } => {
                    let [p0, p1, p2] = p.c;
                    let mix = |a: &V3<T>, b: &V3<T>| {
                        (a.scale(c).add(&b.scale(s)), b.scale(c).sub(&a.scale(s)))
                    };
                    match axis {
                        0 => {
                            let (c1, c2) = mix(&p1, &p2);
                            M3 { c: [p0, c1, c2] }
                        }
                        1 => {
                            let (c2, c0) = mix(&p2, &p0);
                            M3 { c: [c0, p1, c2] }
                        }
                        _ => {
                            let (c0, c1) = mix(&p0, &p1);
                            M3 { c: [c0, c1, p2] }
                        }
                    }
                }
                JointMotion::General(_) => {
                    let col = |k: usize| {
                        let mut e = V3::zero();
                        match k {
                            0 => e.x = T::splat(1.0),
                            1 => e.y = T::splat(1.0),
                            _ => e.z = T::splat(1.0),
                        }
                        p.mul_vec(&rotate(&self.motion, s, c, &e))
                    };
                    M3 {
                        c: [col(0), col(1), col(2)],
                    }
                }
            });
        }
        x
    }

    /// The motion subspace `S` (a unit twist in the body's frame) times `x`.
    #[inline(always)]
    pub fn axis_times<T: Real>(&self, x: T) -> Mot<T> {
        let mut m = Mot::zero();
        match self.motion {
            JointMotion::Axis { axis, neg } => {
                let xs = if neg { -x } else { x };
                match axis {
                    0 => m.w.x = xs,
                    1 => m.w.y = xs,
                    _ => m.w.z = xs,
                }
            }
            JointMotion::General(u) => m.w = V3::splat(&u).scale(x),
            JointMotion::Prismatic(u) => m.v = V3::splat(&u).scale(x),
        }
        m
    }

    /// `S^T f`.
    #[inline(always)]
    pub fn axis_dot<T: Real>(&self, f: &Frc<T>) -> T {
        match self.motion {
            JointMotion::Axis { axis, neg } => {
                let x = f.n.get(axis);
                if neg {
                    -x
                } else {
                    x
                }
            }
            JointMotion::General(u) => f.n.dot_c(&u),
            JointMotion::Prismatic(u) => f.f.dot_c(&u),
        }
    }

    /// `J(q) v` for the rotation part of the joint's motion (identity for a prismatic joint).
    #[inline(always)]
    pub fn joint_rot<T: Real>(&self, x: &JointXf<T>, v: &V3<T>) -> V3<T> {
        rotate(&self.motion, x.s, x.c, v)
    }

    /// `J(q)^T v`.
    #[inline(always)]
    pub fn joint_rot_tr<T: Real>(&self, x: &JointXf<T>, v: &V3<T>) -> V3<T> {
        rotate(&self.motion, -x.s, x.c, v)
    }

    /// The prismatic joint's displacement `u q` (zero for a revolute one).
    #[inline(always)]
    fn slide<T: Real>(&self, x: &JointXf<T>) -> Option<V3<T>> {
        match self.motion {
            JointMotion::Prismatic(u) => Some(V3::splat(&u).scale(x.s)),
            _ => None,
        }
    }

    /// Parent motion in the body's frame: `X^-1 m`.
    #[inline(always)]
    pub fn inv_motion<T: Real>(&self, x: &JointXf<T>, m: &Mot<T>) -> Mot<T> {
        let vt = if self.t_zero {
            m.v
        } else {
            m.v.sub(&self.t_cross(&m.w))
        };
        if let (Some(r), None) = (&x.r, self.slide(x)) {
            return Mot {
                v: r.tr_mul_vec(&vt),
                w: r.tr_mul_vec(&m.w),
            };
        }
        let w1 = self.place_tr(&m.w);
        let v1 = self.place_tr(&vt);
        match self.slide(x) {
            Some(d) => Mot {
                v: v1.sub(&d.cross(&w1)),
                w: w1,
            },
            None => Mot {
                v: self.joint_rot_tr(x, &v1),
                w: self.joint_rot_tr(x, &w1),
            },
        }
    }

    /// Body force in the parent's frame: `X^* f`.
    #[inline(always)]
    pub fn act_force<T: Real>(&self, x: &JointXf<T>, f: &Frc<T>) -> Frc<T> {
        let (f2, n2) = match (&x.r, self.slide(x)) {
            (Some(r), None) => (r.mul_vec(&f.f), r.mul_vec(&f.n)),
            (_, Some(d)) => (self.place(&f.f), self.place(&f.n.add(&d.cross(&f.f)))),
            (None, None) => (
                self.place(&self.joint_rot(x, &f.f)),
                self.place(&self.joint_rot(x, &f.n)),
            ),
        };
        Frc {
            n: if self.t_zero {
                n2
            } else {
                n2.add(&self.t_cross(&f2))
            },
            f: f2,
        }
    }

    /// A body-frame 3x3 block rotated into the parent's axes: `(P J) M (P J)^T`.
    #[inline(always)]
    pub fn rotate_block<T: Real>(&self, x: &JointXf<T>, m: &M3<T>) -> M3<T> {
        if let Some(r) = &x.r {
            return m.conjugate(r);
        }
        let m1 = if self.slide(x).is_some() {
            *m
        } else {
            m.conjugate(&JointRotation { g: self, x })
        };
        match self.rot {
            PlaceRot::Identity => m1,
            _ => m1.conjugate(&Placement(self)),
        }
    }

    /// A body-frame vector in the parent's axes: `P J v`.
    #[inline(always)]
    pub fn rotate_vec<T: Real>(&self, x: &JointXf<T>, v: &V3<T>) -> V3<T> {
        if let Some(r) = &x.r {
            r.mul_vec(v)
        } else if self.slide(x).is_some() {
            self.place(v)
        } else {
            self.place(&self.joint_rot(x, v))
        }
    }

    /// Where the body's origin is in the parent: `t` (plus `P u q` when prismatic).
    #[inline(always)]
    pub fn origin<T: Real>(&self, x: &JointXf<T>) -> Option<V3<T>> {
        match self.slide(x) {
            Some(d) => Some(V3::splat(&self.t).add(&self.place(&d))),
            None if self.t_zero => None,
            None => Some(V3::splat(&self.t)),
        }
    }
}

/// A joint's transform at one `q` (per lane): `sin`, `cos` of the (signed) angle, or the
/// displacement `s = q` of a prismatic joint; with a general placement rotation, the whole
/// rotation `P J(q)`.
#[derive(Clone, Copy, Debug)]
pub struct JointXf<T> {
    pub s: T,
    pub c: T,
    pub r: Option<M3<T>>,
}

impl<T: Real> JointXf<T> {
    pub fn zero() -> Self {
        Self {
            s: T::zero(),
            c: T::splat(1.0),
            r: None,
        }
    }
}

/// `R v` for the rotation by the angle of `(s, c)` about the joint's axis.
#[inline(always)]
fn rotate<T: Real>(motion: &JointMotion, s: T, c: T, v: &V3<T>) -> V3<T> {
    match *motion {
        JointMotion::Axis { axis, .. } => rotate_axis(axis, s, c, v),
        JointMotion::General(u) => {
            // Rodrigues: c v + s (u x v) + (1 - c)(u . v) u.
            let uv = v.dot_c(&u);
            let k = (T::splat(1.0) - c) * uv;
            v.scale(c)
                .add(&v.c_cross(&u).scale(s))
                .add(&V3::splat(&u).scale(k))
        }
        JointMotion::Prismatic(_) => *v,
    }
}

/// `R v` for the rotation about coordinate axis `axis` by the angle of `(s, c)`.
#[inline(always)]
fn rotate_axis<T: Real>(axis: usize, s: T, c: T, v: &V3<T>) -> V3<T> {
    match axis {
        0 => V3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z),
        1 => V3::new(c * v.x + s * v.z, v.y, c * v.z - s * v.x),
        _ => V3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
    }
}

/// The joint's rotation at one state, as a [`Rotation`].
struct JointRotation<'a, T> {
    g: &'a JointGeom,
    x: &'a JointXf<T>,
}

impl<T: Real> Rotation<T> for JointRotation<'_, T> {
    #[inline(always)]
    fn apply(&self, v: &V3<T>) -> V3<T> {
        self.g.joint_rot(self.x, v)
    }
}

/// The placement's rotation, as a [`Rotation`].
struct Placement<'a>(&'a JointGeom);

impl<T: Real> Rotation<T> for Placement<'_> {
    #[inline(always)]
    fn apply(&self, v: &V3<T>) -> V3<T> {
        self.0.place(v)
    }
}
