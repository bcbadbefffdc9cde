//! The scalar of the recursions: one state (`f64`) or four states at once ([`F4`], one lane
//! per state, laid out so that every operation is one SIMD instruction across the states).
//!
//! The recursions of [`super`] are written once over [`Real`]; a lane of an `F4` result is
//! bit for bit the `f64` result of its state (the same operations in the same order: no fused
//! multiply-add, which Rust never forms on its own).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A scalar of the recursions: `f64`, or [`F4`] (four states).
pub trait Real:
    Copy
    + Send
    + Sync
    + std::fmt::Debug
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
{
    /// States per value.
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// `(sin, cos)` of every lane ([`crate::sin_cos`]'s method, the same bits per lane).
    fn sin_cos(self) -> (Self, Self);
    /// The first lane that is not `> 0` (NaN included), with its value.
    fn first_not_positive(self) -> Option<(usize, f64)>;
    /// `each(i, sin x_i, cos x_i)` for every `x_i` of `x`, each the bits of
    /// [`Real::sin_cos`]; `f64` takes four at a time in SIMD lanes
    /// ([`crate::sin_cos::sin_cos_n`]), without the quadrant's branch that random angles
    /// mispredict.
    #[inline(always)]
    fn sin_cos_each(x: &[Self], mut each: impl FnMut(usize, Self, Self)) {
        for (i, v) in x.iter().enumerate() {
            let (s, c) = v.sin_cos();
            each(i, s, c);
        }
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
}

impl Real for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        crate::sin_cos::sin_cos(self)
    }
    #[inline(always)]
    fn first_not_positive(self) -> Option<(usize, f64)> {
        (self.is_nan() || self <= 0.0).then_some((0, self))
    }
    #[inline(always)]
    fn sin_cos_each(x: &[Self], mut each: impl FnMut(usize, Self, Self)) {
        let n = x.len();
        for k in (0..n).step_by(4) {
            let v: [f64; 4] = match x.get(k..k + 4) {
                Some(c) => [c[0], c[1], c[2], c[3]],
                None => std::array::from_fn(|l| x.get(k + l).copied().unwrap_or(0.0)),
            };
            let (s, c) = crate::sin_cos::sin_cos_n(v);
            for l in 0..4.min(n - k) {
                each(k + l, s[l], c[l]);
            }
        }
    }
}

/// Four states, one per lane (32-byte aligned: one AVX register, or two SSE2 ones).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Mul<f64> for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, b: f64) -> F4 {
        let a = self.0;
        F4([a[0] * b, a[1] * b, a[2] * b, a[3] * b])
    }
}

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl AddAssign for F4 {
    #[inline(always)]
    fn add_assign(&mut self, o: F4) {
        *self = *self + o;
    }
}

impl SubAssign for F4 {
    #[inline(always)]
    fn sub_assign(&mut self, o: F4) {
        *self = *self - o;
    }
}

impl Real for F4 {
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F4([x; 4])
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = crate::sin_cos::sin_cos_n(self.0);
        (F4(s), F4(c))
    }
    #[inline]
    fn first_not_positive(self) -> Option<(usize, f64)> {
        self.0
            .iter()
            .position(|x| x.is_nan() || *x <= 0.0)
            .map(|k| (k, self.0[k]))
    }
}
