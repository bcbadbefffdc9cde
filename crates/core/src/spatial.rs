//! Spatial algebra on 3-vectors: rigid transforms, motions (twists) and forces (wrenches).
//!
//! Conventions (as Pinocchio): a motion is `(v, w)` (linear velocity of the frame origin,
//! angular velocity), a force is `(f, n)` (force, moment about the frame origin), both in the
//! coordinates of one frame. A [`Se3`] `X = (R, p)` is the pose of a child frame in a parent
//! frame: a point `x_c` of the child has parent coordinates `R x_c + p`.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// 3x3 matrix of the cross product: `skew(a) b = a x b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rotation about a unit axis by an angle (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Rotation from roll, pitch, yaw (URDF: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    axis_angle(&Vector3::z(), yaw)
        * axis_angle(&Vector3::y(), pitch)
        * axis_angle(&Vector3::x(), roll)
}

/// Rigid transform: pose of a child frame in a parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    #[inline]
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }
    pub fn translation(t: Vector3<f64>) -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: t,
        }
    }
    pub fn rotation(r: Matrix3<f64>) -> Self {
        Self {
            rot: r,
            trans: Vector3::zeros(),
        }
    }
    /// `self * other`: pose of `other`'s child in `self`'s parent.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }
    /// Parent coordinates of a child point.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
    /// Child motion expressed in the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot * m.w;
        Motion {
            v: self.rot * m.v + self.trans.cross(&w),
            w,
        }
    }
    /// Parent motion expressed in the child frame.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion {
            v: rt * (m.v - self.trans.cross(&m.w)),
            w: rt * m.w,
        }
    }
    /// Child force expressed in the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.f;
        Force {
            f: lin,
            n: self.rot * f.n + self.trans.cross(&lin),
        }
    }
    /// Parent force expressed in the child frame.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let rt = self.rot.transpose();
        Force {
            f: rt * f.f,
            n: rt * (f.n - self.trans.cross(&f.f)),
        }
    }
    /// 6x6 matrix of [`Se3::act_motion`] on `(v, w)`.
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let pr = skew(&self.trans) * self.rot;
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&pr);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x
    }
}

/// Spatial motion (twist or spatial acceleration).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub v: Vector3<f64>,
    pub w: Vector3<f64>,
}

impl Motion {
    #[inline]
    pub fn zero() -> Self {
        Self {
            v: Vector3::zeros(),
            w: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn new(v: Vector3<f64>, w: Vector3<f64>) -> Self {
        Self { v, w }
    }
    /// Motion cross motion: `self x m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
            w: self.w.cross(&m.w),
        }
    }
    /// Motion cross force: `self x* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            f: self.w.cross(&f.f),
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
        }
    }
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            v: self.v * s,
            w: self.w * s,
        }
    }
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            v: self.v + o.v,
            w: self.w + o.w,
        }
    }
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z)
    }
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            v: Vector3::new(x[0], x[1], x[2]),
            w: Vector3::new(x[3], x[4], x[5]),
        }
    }
    /// Power of a force on this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.v.dot(&f.f) + self.w.dot(&f.n)
    }
}

/// Spatial force (wrench).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub f: Vector3<f64>,
    pub n: Vector3<f64>,
}

impl Force {
    #[inline]
    pub fn zero() -> Self {
        Self {
            f: Vector3::zeros(),
            n: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force {
            f: self.f + o.f,
            n: self.n + o.n,
        }
    }
    #[inline]
    pub fn sub(&self, o: &Force) -> Force {
        Force {
            f: self.f - o.f,
            n: self.n - o.n,
        }
    }
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.f.x, self.f.y, self.f.z, self.n.x, self.n.y, self.n.z)
    }
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            f: Vector3::new(x[0], x[1], x[2]),
            n: Vector3::new(x[3], x[4], x[5]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_preserve_power_and_invert() {
        let x = Se3::new(rpy(0.3, -0.7, 1.1), Vector3::new(0.2, -0.5, 0.9));
        let m = Motion::new(Vector3::new(1.0, 2.0, -0.5), Vector3::new(-0.3, 0.4, 0.8));
        let f = Force {
            f: Vector3::new(0.1, -2.0, 0.3),
            n: Vector3::new(1.5, 0.2, -0.7),
        };
        let p0 = m.dot(&f);
        let p1 = x.act_motion(&m).dot(&x.act_force(&f));
        assert!((p0 - p1).abs() < 1e-12);
        let back = x.inv_act_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-12);
        let fb = x.inv_act_force(&x.act_force(&f));
        assert!((fb.to_vector() - f.to_vector()).norm() < 1e-12);
        let mv = x.motion_matrix() * m.to_vector();
        assert!((mv - x.act_motion(&m).to_vector()).norm() < 1e-12);
    }

    #[test]
    fn axis_angle_is_a_rotation_about_its_axis() {
        let a = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let r = axis_angle(&a, 0.83);
        assert!((r * a - a).norm() < 1e-14);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        let rz = axis_angle(&Vector3::z(), 0.5);
        assert!(
            (rz[(0, 0)] - 0.5f64.cos()).abs() < 1e-15 && (rz[(1, 0)] - 0.5f64.sin()).abs() < 1e-15
        );
    }
}
