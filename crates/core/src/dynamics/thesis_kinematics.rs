//! The thesis arm's closed-form kinematics: forward (Eq. 4.3) and inverse (Eqs. 4.4-4.6, here
//! re-derived because the seed's forms are garbled) for position, velocity and acceleration.
//!
//! With base offset `(a, b, c)`, `r = a2 c2 + a3 c23` (horizontal reach) and
//! `z' = a2 s2 + a3 s23`, the tip is `(a + c1 r, b + s1 r, c + z')`. Position IK:
//! `theta1 = atan2(y - b, x - a)` (shoulder front; `+ pi` with `r < 0` behind),
//! `c3 = (r^2 + z'^2 - a2^2 - a3^2) / (2 a2 a3)`, `s3 = -/+ sqrt(1 - c3^2)` (elbow up / down),
//! `theta2 = atan2(z', r) - atan2(a3 s3, a2 + a3 c3)`. Velocity IK: in cylindrical
//! coordinates `qd1 = (-s1 xd + c1 yd) / r`, `rd = c1 xd + s1 yd`, and the planar Jacobian
//! `[[-z', -a3 s23], [r, a3 c23]]` (determinant `a2 a3 s3`) gives `qd2, qd3`. Acceleration IK:
//! `qdd1 = (-s1 xdd + c1 ydd - 2 rd qd1) / r`, `rdd = c1 xdd + s1 ydd + r qd1^2`, then the same
//! planar Jacobian on `(rdd, zdd)` minus the velocity-product terms.

use nalgebra::Vector3;
use thiserror::Error;

/// Geometry of the thesis arm (link lengths and base offset `Z` of Eq. 4.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThesisGeometry {
    pub a2: f64,
    pub a3: f64,
    pub base: Vector3<f64>,
}

/// Shoulder branch: arm in front of (`r >= 0`) or behind joint 1's axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shoulder {
    Front,
    Back,
}

/// Elbow branch: `theta3 <= 0` (up, for the front shoulder) or `theta3 >= 0` (down).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elbow {
    Up,
    Down,
}

/// Why an inverse-kinematics request has no (unique, regular) answer.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    #[error("target {point:?} is out of reach: distance {distance} m from joint 2, reachable band is [{min}, {max}] m")]
    Unreachable {
        point: [f64; 3],
        distance: f64,
        min: f64,
        max: f64,
    },
    /// No allocation: the reason is static, the deciding value and where it happened typed.
    #[error("singular configuration: {what} = {value:e} at {at:?}")]
    Singular {
        what: &'static str,
        value: f64,
        /// The target point (m), or the configuration (rad) that is singular.
        at: [f64; 3],
    },
}

const SINGULAR_TOL: f64 = 1e-9;

impl ThesisGeometry {
    pub fn new(a2: f64, a3: f64) -> Self {
        Self {
            a2,
            a3,
            base: Vector3::zeros(),
        }
    }

    /// Forward kinematics of the tip (Eq. 4.3).
    pub fn forward(&self, q: &[f64; 3]) -> Vector3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let r = self.a2 * q[1].cos() + self.a3 * (q[1] + q[2]).cos();
        let z = self.a2 * q[1].sin() + self.a3 * (q[1] + q[2]).sin();
        self.base + Vector3::new(c1 * r, s1 * r, z)
    }

    /// Tip velocity `J(q) qd`.
    pub fn forward_velocity(&self, q: &[f64; 3], qd: &[f64; 3]) -> Vector3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (r, z, rd, zd) = self.planar_rates(q, qd);
        let _ = z;
        Vector3::new(-s1 * r * qd[0] + c1 * rd, c1 * r * qd[0] + s1 * rd, zd)
    }

    fn planar_rates(&self, q: &[f64; 3], qd: &[f64; 3]) -> (f64, f64, f64, f64) {
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let r = self.a2 * c2 + self.a3 * c23;
        let z = self.a2 * s2 + self.a3 * s23;
        let rd = -self.a2 * s2 * qd[1] - self.a3 * s23 * (qd[1] + qd[2]);
        let zd = self.a2 * c2 * qd[1] + self.a3 * c23 * (qd[1] + qd[2]);
        (r, z, rd, zd)
    }

    /// Position IK on the requested branch.
    pub fn inverse(
        &self,
        p: &Vector3<f64>,
        shoulder: Shoulder,
        elbow: Elbow,
    ) -> Result<[f64; 3], IkError> {
        let d = p - self.base;
        let rho = (d.x * d.x + d.y * d.y).sqrt();
        let reach = self.a2 + self.a3;
        if rho < SINGULAR_TOL * reach {
            return Err(IkError::Singular {
                what: "target on joint 1's axis (theta1 undefined): its distance from the axis, m",
                value: rho,
                at: [p.x, p.y, p.z],
            });
        }
        let (t1, r) = match shoulder {
            Shoulder::Front => (d.y.atan2(d.x), rho),
            Shoulder::Back => ((-d.y).atan2(-d.x), -rho),
        };
        let dist2 = r * r + d.z * d.z;
        let c3 = (dist2 - self.a2 * self.a2 - self.a3 * self.a3) / (2.0 * self.a2 * self.a3);
        if !(-1.0..=1.0).contains(&c3) {
            return Err(IkError::Unreachable {
                point: [p.x, p.y, p.z],
                distance: dist2.sqrt(),
                min: (self.a2 - self.a3).abs(),
                max: reach,
            });
        }
        let s3 = match elbow {
            Elbow::Up => -(1.0 - c3 * c3).sqrt(),
            Elbow::Down => (1.0 - c3 * c3).sqrt(),
        };
        let t3 = s3.atan2(c3);
        let t2 = d.z.atan2(r) - (self.a3 * s3).atan2(self.a2 + self.a3 * c3);
        Ok([t1, wrap(t2), t3])
    }

    /// Position IK on the branch nearest (in joint space, angles wrapped) to `q_ref`.
    pub fn inverse_nearest(&self, p: &Vector3<f64>, q_ref: &[f64; 3]) -> Result<[f64; 3], IkError> {
        let mut best: Option<([f64; 3], f64)> = None;
        let mut last_err = None;
        for s in [Shoulder::Front, Shoulder::Back] {
            for e in [Elbow::Up, Elbow::Down] {
                match self.inverse(p, s, e) {
                    Ok(mut q) => {
                        for k in 0..3 {
                            q[k] = q_ref[k] + wrap(q[k] - q_ref[k]);
                        }
                        let dist: f64 = (0..3).map(|k| (q[k] - q_ref[k]).powi(2)).sum();
                        if best.is_none_or(|b| dist < b.1) {
                            best = Some((q, dist));
                        }
                    }
                    Err(err) => last_err = Some(err),
                }
            }
        }
        best.map(|b| b.0)
            .ok_or_else(|| last_err.expect("four branches tried"))
    }

    fn check_regular(&self, q: &[f64; 3]) -> Result<(f64, f64), IkError> {
        let r = self.a2 * q[1].cos() + self.a3 * (q[1] + q[2]).cos();
        let s3 = q[2].sin();
        let reach = self.a2 + self.a3;
        if r.abs() < SINGULAR_TOL * reach {
            return Err(IkError::Singular {
                what: "wrist on joint 1's axis: r, m",
                value: r,
                at: *q,
            });
        }
        if s3.abs() < SINGULAR_TOL {
            return Err(IkError::Singular {
                what: "elbow stretched or folded: sin theta3",
                value: s3,
                at: *q,
            });
        }
        Ok((r, s3))
    }

    /// Velocity IK: `qd = J(q)^-1 pd`.
    pub fn inverse_velocity(&self, q: &[f64; 3], pd: &Vector3<f64>) -> Result<[f64; 3], IkError> {
        let (r, _) = self.check_regular(q)?;
        let (s1, c1) = q[0].sin_cos();
        let qd1 = (-s1 * pd.x + c1 * pd.y) / r;
        let rd = c1 * pd.x + s1 * pd.y;
        let (qd2, qd3) = self.planar_solve(q, rd, pd.z);
        Ok([qd1, qd2, qd3])
    }

    /// Acceleration IK: `qdd = J^-1 (pdd - Jdot qd)`.
    pub fn inverse_acceleration(
        &self,
        q: &[f64; 3],
        qd: &[f64; 3],
        pdd: &Vector3<f64>,
    ) -> Result<[f64; 3], IkError> {
        let (r, _) = self.check_regular(q)?;
        let (s1, c1) = q[0].sin_cos();
        let (_, _, rd, _) = self.planar_rates(q, qd);
        let qdd1 = (-s1 * pdd.x + c1 * pdd.y - 2.0 * rd * qd[0]) / r;
        let rdd = c1 * pdd.x + s1 * pdd.y + r * qd[0] * qd[0];
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let w23 = qd[1] + qd[2];
        let rdd_bias = -self.a2 * c2 * qd[1] * qd[1] - self.a3 * c23 * w23 * w23;
        let zdd_bias = -self.a2 * s2 * qd[1] * qd[1] - self.a3 * s23 * w23 * w23;
        let (qdd2, qdd3) = self.planar_solve(q, rdd - rdd_bias, pdd.z - zdd_bias);
        Ok([qdd1, qdd2, qdd3])
    }

    /// Solves `[[-z', -a3 s23], [r, a3 c23]] [x2, x3] = [rr, zz]`.
    fn planar_solve(&self, q: &[f64; 3], rr: f64, zz: f64) -> (f64, f64) {
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let r = self.a2 * c2 + self.a3 * c23;
        let z = self.a2 * s2 + self.a3 * s23;
        let det = self.a2 * self.a3 * q[2].sin();
        (
            (self.a3 * c23 * rr + self.a3 * s23 * zz) / det,
            (-r * rr - z * zz) / det,
        )
    }
}

/// Wraps an angle into `(-pi, pi]`.
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a.rem_euclid(t);
    if x > std::f64::consts::PI {
        x -= t;
    }
    x
}
