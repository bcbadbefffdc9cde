//! Vectors, matrices and spatial vectors over a [`Real`], and their products with the
//! model's constants (`f64` vectors and matrices shared by every state of a batch).

use nalgebra::{Matrix3, Vector3};

use super::real::Real;

/// A 3-vector.
#[derive(Clone, Copy, Debug)]
pub struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Real> V3<T> {
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        Self { x, y, z }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(T::zero(), T::zero(), T::zero())
    }
    /// A constant in every lane.
    #[inline(always)]
    pub fn splat(c: &Vector3<f64>) -> Self {
        Self::new(T::splat(c.x), T::splat(c.y), T::splat(c.z))
    }
    #[inline(always)]
    pub fn get(&self, k: usize) -> T {
        match k {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
    #[inline(always)]
    pub fn neg(&self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
    #[inline(always)]
    pub fn scale(&self, s: T) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    #[inline(always)]
    pub fn scale_c(&self, s: f64) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        Self::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// `c x self` for a constant `c`.
    #[inline(always)]
    pub fn c_cross(&self, c: &Vector3<f64>) -> Self {
        Self::new(
            self.z * c.y - self.y * c.z,
            self.x * c.z - self.z * c.x,
            self.y * c.x - self.x * c.y,
        )
    }
    /// `self . c` for a constant `c`.
    #[inline(always)]
    pub fn dot_c(&self, c: &Vector3<f64>) -> T {
        self.x * c.x + self.y * c.y + self.z * c.z
    }
    /// `r self` for a constant matrix.
    #[inline(always)]
    pub fn mat_c(&self, r: &Matrix3<f64>) -> Self {
        Self::new(
            self.x * r[(0, 0)] + self.y * r[(0, 1)] + self.z * r[(0, 2)],
            self.x * r[(1, 0)] + self.y * r[(1, 1)] + self.z * r[(1, 2)],
            self.x * r[(2, 0)] + self.y * r[(2, 1)] + self.z * r[(2, 2)],
        )
    }
    /// `r^T self` for a constant matrix.
    #[inline(always)]
    pub fn mat_c_tr(&self, r: &Matrix3<f64>) -> Self {
        Self::new(
            self.x * r[(0, 0)] + self.y * r[(1, 0)] + self.z * r[(2, 0)],
            self.x * r[(0, 1)] + self.y * r[(1, 1)] + self.z * r[(2, 1)],
            self.x * r[(0, 2)] + self.y * r[(1, 2)] + self.z * r[(2, 2)],
        )
    }
}

/// `e_k x u`.
#[inline(always)]
pub(crate) fn e_cross<T: Real>(k: usize, u: &V3<T>) -> V3<T> {
    let z = T::zero();
    match k {
        0 => V3::new(z, -u.z, u.y),
        1 => V3::new(u.z, z, -u.x),
        _ => V3::new(-u.y, u.x, z),
    }
}

/// A linear map of 3-vectors (a rotation), applied column by column by [`M3::conjugate`].
pub trait Rotation<T> {
    fn apply(&self, v: &V3<T>) -> V3<T>;
}

impl<T: Real> Rotation<T> for M3<T> {
    #[inline(always)]
    fn apply(&self, v: &V3<T>) -> V3<T> {
        self.mul_vec(v)
    }
}

/// A 3x3 matrix by columns.
#[derive(Clone, Copy, Debug)]
pub struct M3<T> {
    pub c: [V3<T>; 3],
}

impl<T: Real> M3<T> {
    #[inline(always)]
    pub fn zero() -> Self {
        Self { c: [V3::zero(); 3] }
    }
    #[inline(always)]
    pub fn splat(m: &Matrix3<f64>) -> Self {
        let col = |j: usize| {
            V3::new(
                T::splat(m[(0, j)]),
                T::splat(m[(1, j)]),
                T::splat(m[(2, j)]),
            )
        };
        Self {
            c: [col(0), col(1), col(2)],
        }
    }
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        let [a, b, c] = self.c;
        Self {
            c: [
                V3::new(a.x, b.x, c.x),
                V3::new(a.y, b.y, c.y),
                V3::new(a.z, b.z, c.z),
            ],
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            c: [
                self.c[0].add(&o.c[0]),
                self.c[1].add(&o.c[1]),
                self.c[2].add(&o.c[2]),
            ],
        }
    }
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        Self {
            c: [
                self.c[0].sub(&o.c[0]),
                self.c[1].sub(&o.c[1]),
                self.c[2].sub(&o.c[2]),
            ],
        }
    }
    #[inline(always)]
    pub fn mul_vec(&self, v: &V3<T>) -> V3<T> {
        self.c[0]
            .scale(v.x)
            .add(&self.c[1].scale(v.y))
            .add(&self.c[2].scale(v.z))
    }
    /// `self^T v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: &V3<T>) -> V3<T> {
        V3::new(self.c[0].dot(v), self.c[1].dot(v), self.c[2].dot(v))
    }
    /// `a b^T`.
    #[inline(always)]
    pub fn outer(a: &V3<T>, b: &V3<T>) -> Self {
        Self {
            c: [a.scale(b.x), a.scale(b.y), a.scale(b.z)],
        }
    }
    /// `R self R^T` for the rotation `r` applies (a [`Rotation`]: no closure, so that it is
    /// always inlined).
    #[inline(always)]
    pub fn conjugate<R: Rotation<T>>(&self, r: &R) -> Self {
        let m = Self {
            c: [
                r.apply(&self.c[0]),
                r.apply(&self.c[1]),
                r.apply(&self.c[2]),
            ],
        }
        .transpose();
        Self {
            c: [r.apply(&m.c[0]), r.apply(&m.c[1]), r.apply(&m.c[2])],
        }
        .transpose()
    }
    /// `self [p]x`, column `j` being `self (p x e_j)`.
    #[inline(always)]
    pub fn mul_skew(&self, p: &V3<T>) -> Self {
        let [m0, m1, m2] = self.c;
        Self {
            c: [
                m1.scale(p.z).sub(&m2.scale(p.y)),
                m2.scale(p.x).sub(&m0.scale(p.z)),
                m0.scale(p.y).sub(&m1.scale(p.x)),
            ],
        }
    }
    /// `[p]x self`, column `j` being `p x self_j`.
    #[inline(always)]
    pub fn skew_mul(&self, p: &V3<T>) -> Self {
        Self {
            c: [
                p.cross(&self.c[0]),
                p.cross(&self.c[1]),
                p.cross(&self.c[2]),
            ],
        }
    }
}

/// A spatial motion `(v, w)`.
#[derive(Clone, Copy, Debug)]
pub struct Mot<T> {
    pub v: V3<T>,
    pub w: V3<T>,
}

/// A spatial force `(f, n)`.
#[derive(Clone, Copy, Debug)]
pub struct Frc<T> {
    pub f: V3<T>,
    pub n: V3<T>,
}

impl<T: Real> Mot<T> {
    #[inline(always)]
    pub fn zero() -> Self {
        Self {
            v: V3::zero(),
            w: V3::zero(),
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            v: self.v.add(&o.v),
            w: self.w.add(&o.w),
        }
    }
    /// `self x m`.
    #[inline(always)]
    pub fn cross_motion(&self, m: &Self) -> Self {
        Self {
            v: self.w.cross(&m.v).add(&self.v.cross(&m.w)),
            w: self.w.cross(&m.w),
        }
    }
    /// `self x* f`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Frc<T>) -> Frc<T> {
        Frc {
            f: self.w.cross(&f.f),
            n: self.w.cross(&f.n).add(&self.v.cross(&f.f)),
        }
    }
}

impl<T: Real> Frc<T> {
    /// `-self` when `neg`.
    #[inline(always)]
    pub fn negated_if(self, neg: bool) -> Self {
        if neg {
            Self {
                f: self.f.neg(),
                n: self.n.neg(),
            }
        } else {
            self
        }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self {
            f: V3::zero(),
            n: V3::zero(),
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            f: self.f.add(&o.f),
            n: self.n.add(&o.n),
        }
    }
}
