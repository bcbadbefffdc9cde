//! The thesis arm's closed-form dynamics (Eqs. 4.10-4.16 as corrected by ERRATA), with the
//! payload description of Eqs. 4.41-4.49 (last link a point mass `m` at distance `e`,
//! misalignment `delta`), and the energy model of Eq. 5.7. Written out term by term,
//! independently of the recursive algorithms, to cross-check them.

use nalgebra::{Matrix3, Vector3};

use crate::model::builtin::ThesisArmParams;

/// Point-mass parameters with the payload's misalignment angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedFormParams {
    pub m2: f64,
    pub e2: f64,
    pub a2: f64,
    /// Mass of link 3 with its payload.
    pub m: f64,
    /// Distance of that mass from joint 3.
    pub e: f64,
    /// Misalignment angle of the mass from link 3's x axis, rad.
    pub delta: f64,
    /// Gravity magnitude (acting along -z), m/s^2.
    pub g: f64,
}

impl ClosedFormParams {
    pub fn from_set(p: &ThesisArmParams, g: f64) -> Self {
        Self {
            m2: p.m2,
            e2: p.e2,
            a2: p.a2,
            m: p.m3,
            e: p.e3,
            delta: 0.0,
            g,
        }
    }
}

struct Trig {
    c2: f64,
    s3d: f64,
    c3d: f64,
    c23d: f64,
    s23d: f64,
    s2_2: f64,
    s_223d: f64,
    s_2233d: f64,
}

fn trig(p: &ClosedFormParams, q: &[f64; 3]) -> Trig {
    let (t2, t3) = (q[1], q[2] + p.delta);
    Trig {
        c2: t2.cos(),
        s3d: t3.sin(),
        c3d: t3.cos(),
        c23d: (t2 + t3).cos(),
        s23d: (t2 + t3).sin(),
        s2_2: (2.0 * t2).sin(),
        s_223d: (2.0 * t2 + t3).sin(),
        s_2233d: (2.0 * t2 + 2.0 * t3).sin(),
    }
}

/// `H(q)` (ERRATA, "Dynamics, Eqs. 4.10-4.16 corrected").
pub fn mass_matrix(p: &ClosedFormParams, q: &[f64; 3]) -> Matrix3<f64> {
    let t = trig(p, q);
    let (m2, e2, a2, m, e) = (p.m2, p.e2, p.a2, p.m, p.e);
    let r = a2 * t.c2 + e * t.c23d;
    let h11 = m2 * e2 * e2 * t.c2 * t.c2 + m * r * r;
    let h22 = m2 * e2 * e2 + m * (a2 * a2 + e * e + 2.0 * a2 * e * t.c3d);
    let h23 = m * e * (e + a2 * t.c3d);
    let h33 = m * e * e;
    Matrix3::new(h11, 0.0, 0.0, 0.0, h22, h23, 0.0, h23, h33)
}

/// Centrifugal and Coriolis torques `V(q, qd)`.
pub fn velocity_terms(p: &ClosedFormParams, q: &[f64; 3], qd: &[f64; 3]) -> Vector3<f64> {
    let t = trig(p, q);
    let (m2, e2, a2, m, e) = (p.m2, p.e2, p.a2, p.m, p.e);
    let (d1, d2, d3) = (qd[0], qd[1], qd[2]);
    let k = m2 * e2 * e2 + m * a2 * a2;
    let r = a2 * t.c2 + e * t.c23d;
    let v1 = -d1 * d2 * (k * t.s2_2 + 2.0 * m * a2 * e * t.s_223d + m * e * e * t.s_2233d)
        - 2.0 * d1 * d3 * m * e * t.s23d * r;
    let v2 = d1 * d1 * (0.5 * k * t.s2_2 + m * a2 * e * t.s_223d + 0.5 * m * e * e * t.s_2233d)
        - m * a2 * e * t.s3d * (2.0 * d2 * d3 + d3 * d3);
    let v3 = m * a2 * e * t.s3d * d2 * d2 + d1 * d1 * m * e * t.s23d * r;
    Vector3::new(v1, v2, v3)
}

/// Gravity torques `G(q)`.
pub fn gravity(p: &ClosedFormParams, q: &[f64; 3]) -> Vector3<f64> {
    let t = trig(p, q);
    let g2 = p.g * (p.m2 * p.e2 * t.c2 + p.m * (p.a2 * t.c2 + p.e * t.c23d));
    let g3 = p.g * p.m * p.e * t.c23d;
    Vector3::new(0.0, g2, g3)
}

/// `T = H qdd + V + G`.
pub fn torque(p: &ClosedFormParams, q: &[f64; 3], qd: &[f64; 3], qdd: &[f64; 3]) -> Vector3<f64> {
    mass_matrix(p, q) * Vector3::from(*qdd) + velocity_terms(p, q, qd) + gravity(p, q)
}

/// Kinetic energy `1/2 qd^T H qd` and potential energy `m2 g e2 s2 + m g (a2 s2 + e s23)`.
pub fn energies(p: &ClosedFormParams, q: &[f64; 3], qd: &[f64; 3]) -> (f64, f64) {
    let v = Vector3::from(*qd);
    let k = 0.5 * v.dot(&(mass_matrix(p, q) * v));
    let s2 = q[1].sin();
    let s23d = (q[1] + q[2] + p.delta).sin();
    (k, p.g * (p.m2 * p.e2 * s2 + p.m * (p.a2 * s2 + p.e * s23d)))
}

/// Parameter functions of the energy model, Eq. 5.7 (no misalignment):
/// `rho = [m2 e2^2 + m3 a2^2, m3 e3^2, m3 e3, m2 e2 + m3 a2]`.
pub fn energy_parameters(p: &ClosedFormParams) -> [f64; 4] {
    [
        p.m2 * p.e2 * p.e2 + p.m * p.a2 * p.a2,
        p.m * p.e * p.e,
        p.m * p.e,
        p.m2 * p.e2 + p.m * p.a2,
    ]
}

/// Energy regressor `V(q, qd)` of Eq. 5.7 (ERRATA), `E = V rho`.
pub fn energy_regressor(a2: f64, g: f64, q: &[f64; 3], qd: &[f64; 3]) -> [f64; 4] {
    let (c2, s2) = (q[1].cos(), q[1].sin());
    let c3 = q[2].cos();
    let (c23, s23) = ((q[1] + q[2]).cos(), (q[1] + q[2]).sin());
    let (d1, d2, d3) = (qd[0], qd[1], qd[2]);
    [
        0.5 * (c2 * c2 * d1 * d1 + d2 * d2),
        0.5 * c23 * c23 * d1 * d1 + 0.5 * (d2 + d3) * (d2 + d3),
        a2 * c2 * c23 * d1 * d1 + a2 * c3 * (d2 * d2 + d2 * d3) + g * s23,
        g * s2,
    ]
}
