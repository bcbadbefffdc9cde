//! The 10 inertial parameters of a rigid body.
//!
//! Order (Pinocchio's `toDynamicParameters`): `m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz,
//! I_yz, I_zz`, with `c` the centre of mass and `I` the rotational inertia about the body
//! frame's origin, both in body coordinates. The joint torque is linear in these ten numbers,
//! which is what makes the regressors of [`crate::dynamics`] possible.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::model::ModelError;
use crate::spatial::{skew, Force, Motion, Se3};

/// Number of inertial parameters per body.
pub const PARAMS_PER_BODY: usize = 10;

/// Names of the ten parameters, in vector order.
pub const PARAMETER_NAMES: [&str; PARAMS_PER_BODY] = [
    "m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz",
];

/// Rigid-body inertia about the body frame's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass `m c`, kg m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin, kg m^2 (symmetric).
    pub i_o: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }

    /// From mass, centre of mass and inertia about the centre of mass (parallel-axis theorem).
    pub fn from_mass_com_inertia(mass: f64, com: Vector3<f64>, i_c: Matrix3<f64>) -> Self {
        let s = skew(&com);
        Self {
            mass,
            h: com * mass,
            i_o: i_c - s * s * mass,
        }
    }

    /// A point mass at `p`.
    pub fn point_mass(mass: f64, p: Vector3<f64>) -> Self {
        Self::from_mass_com_inertia(mass, p, Matrix3::zeros())
    }

    /// From the 10-vector (see the module doc for the order).
    pub fn from_parameters(p: &[f64]) -> Self {
        assert_eq!(
            p.len(),
            PARAMS_PER_BODY,
            "inertial parameter vector must have 10 entries"
        );
        Self {
            mass: p[0],
            h: Vector3::new(p[1], p[2], p[3]),
            i_o: Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
        }
    }

    /// Writes the 10-vector into `out`.
    pub fn write_parameters(&self, out: &mut [f64]) {
        let i = &self.i_o;
        out[..PARAMS_PER_BODY].copy_from_slice(&[
            self.mass,
            self.h.x,
            self.h.y,
            self.h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]);
    }

    pub fn parameters(&self) -> [f64; PARAMS_PER_BODY] {
        let mut p = [0.0; PARAMS_PER_BODY];
        self.write_parameters(&mut p);
        p
    }

    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        if self.mass > 0.0 {
            let c = self.com();
            let s = skew(&c);
            self.i_o + s * s * self.mass
        } else {
            self.i_o
        }
    }

    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i_o: self.i_o + o.i_o,
        }
    }

    pub fn sub(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass - o.mass,
            h: self.h - o.h,
            i_o: self.i_o - o.i_o,
        }
    }

    /// This inertia, given in a child frame whose pose in the parent is `x`, expressed about
    /// the parent's origin in parent coordinates.
    #[inline]
    pub fn transformed(&self, x: &Se3) -> Inertia {
        // I' = R I R^T + 2 (p.h') 1 - h' p^T - p h'^T + m (|p|^2 1 - p p^T), with h' = R h
        // (parallel-axis theorem for a shift by p of a body whose first moment is h').
        let r = &x.rot;
        let p = &x.trans;
        let h_r = r * self.h;
        let a = r * self.i_o;
        let m = self.mass;
        let ph = 2.0 * p.dot(&h_r);
        let pp = m * p.norm_squared();
        let e = |i: usize, j: usize| {
            let rir = a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)];
            let d = if i == j { ph + pp } else { 0.0 };
            rir + d - h_r[i] * p[j] - p[i] * h_r[j] - m * p[i] * p[j]
        };
        let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        Inertia {
            mass: m,
            h: h_r + p * m,
            i_o: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// Spatial momentum `I v` (the wrench `I a` when `m` is an acceleration).
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            f: m.v * self.mass - self.h.cross(&m.w),
            n: self.i_o * m.w + self.h.cross(&m.v),
        }
    }

    /// Kinetic energy `1/2 v^T I v` of a body moving with twist `v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }

    /// Physical consistency: `m >= 0`; a massless body must carry no moments at all; a massive
    /// one must have an inertia about its centre of mass that is positive semi-definite and
    /// satisfies the triangle inequalities of its principal moments. `body` names the body in
    /// the error.
    pub fn validate(&self, body: &str) -> Result<(), ModelError> {
        self.validate_basic(body)?;
        if let Some(reason) = self.triangle_violation() {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason,
            });
        }
        Ok(())
    }

    /// The checks without the triangle inequalities: finite, `m >= 0`, a massless body has no
    /// first moment, the inertia about the centre of mass is symmetric positive semi-definite.
    pub fn validate_basic(&self, body: &str) -> Result<(), ModelError> {
        let p = self.parameters();
        if let Some(k) = p.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!(
                    "parameter {} is {}, expected a finite number",
                    PARAMETER_NAMES[k], p[k]
                ),
            });
        }
        if self.mass < 0.0 {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!("mass is {} kg, expected >= 0", self.mass),
            });
        }
        let tol = 1e-10 * self.moment_scale();
        if self.mass == 0.0 && self.h.abs().max() > tol {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!(
                    "mass is 0 but the first moment m c is {:?}: expected zero",
                    [self.h.x, self.h.y, self.h.z]
                ),
            });
        }
        let ic = self.inertia_about_com();
        if ic.iter().any(|x| !x.is_finite()) {
            // Finite parameters whose inertia about the centre of mass overflows (an
            // eigenvalue iteration on it would not end).
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!(
                    "the inertia about the centre of mass is {ic:?}, expected finite numbers"
                ),
            });
        }
        let asym = (ic - ic.transpose()).abs().max();
        if asym > tol {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!("inertia is not symmetric (asymmetry {asym:e})"),
            });
        }
        let ev = SymmetricEigen::new(ic).eigenvalues;
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        if a.min(b).min(c) < -tol {
            return Err(ModelError::InvalidInertia {
                body: body.to_string(),
                reason: format!(
                    "inertia about the centre of mass has principal moments [{a}, {b}, {c}] kg m^2, expected all >= 0 (positive semi-definite)"
                ),
            });
        }
        Ok(())
    }

    /// Size of the second moments, for relative tolerances: round-off in `I_c = I_O - m [c]^2`
    /// is relative to the larger of the two terms.
    fn moment_scale(&self) -> f64 {
        let c = self.com();
        self.i_o
            .abs()
            .max()
            .max(self.mass * c.norm_squared())
            .max(1e-300)
    }

    /// Describes how the principal moments about the centre of mass violate the triangle
    /// inequalities (each at most the sum of the other two), if they do.
    pub fn triangle_violation(&self) -> Option<String> {
        let ic = self.inertia_about_com();
        if ic.iter().any(|x| !x.is_finite()) {
            return Some(format!(
                "the inertia about the centre of mass is {ic:?}: not finite"
            ));
        }
        let tol = 1e-10 * self.moment_scale();
        let ev = SymmetricEigen::new(ic).eigenvalues;
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        if a + b < c - tol || b + c < a - tol || a + c < b - tol {
            return Some(format!(
                "principal moments [{a}, {b}, {c}] kg m^2 violate the triangle inequality (each must be <= the sum of the other two)"
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::rpy;

    fn sample() -> Inertia {
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2);
        Inertia::from_mass_com_inertia(2.5, Vector3::new(0.1, -0.2, 0.05), ic)
    }

    #[test]
    fn parameters_round_trip() {
        let i = sample();
        let j = Inertia::from_parameters(&i.parameters());
        assert_eq!(i, j);
        assert!((j.com() - Vector3::new(0.1, -0.2, 0.05)).norm() < 1e-15);
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2);
        assert!((j.inertia_about_com() - ic).norm() < 1e-15);
    }

    #[test]
    fn transform_matches_kinetic_energy_in_both_frames() {
        let i = sample();
        let x = Se3::new(rpy(0.4, 0.1, -0.8), Vector3::new(0.3, 0.2, -0.1));
        let v_child = Motion::new(Vector3::new(0.2, -1.0, 0.4), Vector3::new(1.1, 0.3, -0.6));
        let v_parent = x.act_motion(&v_child);
        let e0 = i.kinetic_energy(&v_child);
        let e1 = i.transformed(&x).kinetic_energy(&v_parent);
        assert!((e0 - e1).abs() < 1e-13, "{e0} vs {e1}");
    }

    #[test]
    fn validation_rejects_unphysical_bodies() {
        assert!(sample().validate("b").is_ok());
        let mut neg = sample();
        neg.mass = -1.0;
        let e = neg.validate("link3").unwrap_err().to_string();
        assert!(e.contains("link3") && e.contains("-1"), "{e}");
        let bad = Inertia::from_mass_com_inertia(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.1)),
        );
        assert!(bad
            .validate("b")
            .unwrap_err()
            .to_string()
            .contains("semi-definite"));
        let tri = Inertia::from_mass_com_inertia(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 1.0)),
        );
        assert!(tri
            .validate("b")
            .unwrap_err()
            .to_string()
            .contains("triangle"));
        assert!(Inertia::point_mass(3.0, Vector3::new(1.0, 0.0, 0.0))
            .validate("b")
            .is_ok());
        assert!(Inertia::zero().validate("b").is_ok());
    }
}
