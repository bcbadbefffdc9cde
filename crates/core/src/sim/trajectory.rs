//! Desired joint motions: the harmonic family of Eq. 4.80, set points, quintic
//! point-to-point, and Cartesian paths of the thesis arm through its inverse kinematics.

use nalgebra::Vector3;
use thiserror::Error;

use crate::dynamics::thesis_kinematics::{IkError, ThesisGeometry};
use crate::sin_cos::sin_cos_n;

/// Why a trajectory cannot be followed.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    #[error("{field} is {value}, expected {expected}")]
    Config {
        field: String,
        value: String,
        expected: String,
    },
    #[error("trajectory at t = {t} s, tip target {point:?}: {source}")]
    Ik {
        t: f64,
        point: [f64; 3],
        source: IkError,
    },
}

/// A desired motion `q_d(t)` with its first two derivatives.
pub trait Trajectory: Send + Sync {
    fn dof(&self) -> usize;
    /// Writes `q_d(t)`, `qd_d(t)`, `qdd_d(t)`; called with non-decreasing `t`.
    fn eval(
        &mut self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), TrajectoryError>;
    /// Back to the state before the first `eval` (paths that remember their last solution).
    fn reset(&mut self) {}
}

/// Eq. 4.80: `q_i = A_i + B_i [sin(k1_i w t + phi_i) + sin(k2_i w t + phi_i)]`, with the
/// thesis's multipliers `(10, 8), (6, 4), (2, 1)` for three joints.
#[derive(Clone, Debug)]
pub struct Harmonic {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub phi: Vec<f64>,
    pub omega: f64,
    pub k: Vec<[f64; 2]>,
}

/// The thesis's frequency multipliers of Eq. 4.80.
pub const THESIS_MULTIPLIERS: [[f64; 2]; 3] = [[10.0, 8.0], [6.0, 4.0], [2.0, 1.0]];

impl Harmonic {
    pub fn new(
        a: Vec<f64>,
        b: Vec<f64>,
        phi: Vec<f64>,
        omega: f64,
        k: Vec<[f64; 2]>,
    ) -> Result<Self, TrajectoryError> {
        let n = a.len();
        for (name, len) in [
            ("trajectory.B", b.len()),
            ("trajectory.phi", phi.len()),
            ("trajectory.multipliers", k.len()),
        ] {
            if len != n {
                return Err(TrajectoryError::Config {
                    field: name.into(),
                    value: format!("{len} entries"),
                    expected: format!("{n} (as many as trajectory.A)"),
                });
            }
        }
        if !(omega.is_finite() && omega > 0.0) {
            return Err(TrajectoryError::Config {
                field: "trajectory.omega".into(),
                value: omega.to_string(),
                expected: "> 0 rad/s".into(),
            });
        }
        Ok(Self {
            a,
            b,
            phi,
            omega,
            k,
        })
    }
}

impl Trajectory for Harmonic {
    fn dof(&self) -> usize {
        self.a.len()
    }
    fn eval(
        &mut self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), TrajectoryError> {
        // Two joints (four angles) at a time in SIMD lanes, then the odd one.
        let n = self.a.len();
        let mut i = 0;
        while i + 1 < n {
            let (s, c) = sin_cos_n([
                self.angle(i, 0, t),
                self.angle(i, 1, t),
                self.angle(i + 1, 0, t),
                self.angle(i + 1, 1, t),
            ]);
            self.write(i, [s[0], s[1]], [c[0], c[1]], q, qd, qdd);
            self.write(i + 1, [s[2], s[3]], [c[2], c[3]], q, qd, qdd);
            i += 2;
        }
        if i < n {
            let (s, c) = sin_cos_n([self.angle(i, 0, t), self.angle(i, 1, t)]);
            self.write(i, s, c, q, qd, qdd);
        }
        Ok(())
    }
}

impl Harmonic {
    /// `k_i omega t + phi_i`, the angle of joint `i`'s harmonic `h` (0 or 1).
    #[inline(always)]
    fn angle(&self, i: usize, h: usize, t: f64) -> f64 {
        self.k[i][h] * self.omega * t + self.phi[i]
    }
    /// Joint `i`'s reference from the sines and cosines of its two angles.
    #[inline(always)]
    fn write(
        &self,
        i: usize,
        [s1, s2]: [f64; 2],
        [c1, c2]: [f64; 2],
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) {
        let (w1, w2) = (self.k[i][0] * self.omega, self.k[i][1] * self.omega);
        let b = self.b[i];
        q[i] = self.a[i] + b * (s1 + s2);
        qd[i] = b * (w1 * c1 + w2 * c2);
        qdd[i] = -b * (w1 * w1 * s1 + w2 * w2 * s2);
    }
}

/// A constant set point.
#[derive(Clone, Debug)]
pub struct SetPoint {
    pub q: Vec<f64>,
}

impl Trajectory for SetPoint {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn eval(
        &mut self,
        _t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), TrajectoryError> {
        q.copy_from_slice(&self.q);
        qd.iter_mut().for_each(|x| *x = 0.0);
        qdd.iter_mut().for_each(|x| *x = 0.0);
        Ok(())
    }
}

/// Rest-to-rest quintic blend `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`, `tau = (t - t0) / T`.
#[inline]
pub fn quintic(t: f64, t0: f64, t1: f64) -> (f64, f64, f64) {
    let d = t1 - t0;
    let x = ((t - t0) / d).clamp(0.0, 1.0);
    if t <= t0 || t >= t1 {
        return (x, 0.0, 0.0);
    }
    let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let sd = 30.0 * x * x * (1.0 - x) * (1.0 - x) / d;
    let sdd = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (d * d);
    (s, sd, sdd)
}

/// Joint-space quintic from `q0` (before `t0`) to `q1` (after `t1`).
#[derive(Clone, Debug)]
pub struct Quintic {
    pub q0: Vec<f64>,
    pub q1: Vec<f64>,
    pub t0: f64,
    pub t1: f64,
}

impl Quintic {
    pub fn new(q0: Vec<f64>, q1: Vec<f64>, t0: f64, t1: f64) -> Result<Self, TrajectoryError> {
        if q0.len() != q1.len() {
            return Err(TrajectoryError::Config {
                field: "trajectory.to".into(),
                value: format!("{} entries", q1.len()),
                expected: format!("{}", q0.len()),
            });
        }
        if !(t1 > t0 && t0.is_finite() && t1.is_finite()) {
            return Err(TrajectoryError::Config {
                field: "trajectory.t1".into(),
                value: t1.to_string(),
                expected: format!("> t0 = {t0}"),
            });
        }
        Ok(Self { q0, q1, t0, t1 })
    }
}

impl Trajectory for Quintic {
    fn dof(&self) -> usize {
        self.q0.len()
    }
    fn eval(
        &mut self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), TrajectoryError> {
        let (s, sd, sdd) = quintic(t, self.t0, self.t1);
        for i in 0..self.q0.len() {
            let d = self.q1[i] - self.q0[i];
            q[i] = self.q0[i] + d * s;
            qd[i] = d * sd;
            qdd[i] = d * sdd;
        }
        Ok(())
    }
}

/// A tip path of the thesis arm in Cartesian space.
#[derive(Clone, Debug)]
pub enum CartesianShape {
    /// A circle of `radius` about `center` in the plane spanned by world axes `u` and `v`,
    /// angle `omega t + phase`.
    Circle {
        center: Vector3<f64>,
        radius: f64,
        u: Vector3<f64>,
        v: Vector3<f64>,
        omega: f64,
        phase: f64,
    },
    /// A quintic straight line from `p0` to `p1` between `t0` and `t1`.
    Line {
        p0: Vector3<f64>,
        p1: Vector3<f64>,
        t0: f64,
        t1: f64,
    },
}

impl CartesianShape {
    /// Position, velocity and acceleration of the tip target at `t`.
    pub fn eval(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        match self {
            CartesianShape::Circle {
                center,
                radius,
                u,
                v,
                omega,
                phase,
            } => {
                let (s, c) = (omega * t + phase).sin_cos();
                let p = center + (u * c + v * s) * *radius;
                let pd = (-u * s + v * c) * (*radius * omega);
                let pdd = -(u * c + v * s) * (*radius * omega * omega);
                (p, pd, pdd)
            }
            CartesianShape::Line { p0, p1, t0, t1 } => {
                let (s, sd, sdd) = quintic(t, *t0, *t1);
                let d = p1 - p0;
                (p0 + d * s, d * sd, d * sdd)
            }
        }
    }
}

/// A Cartesian tip path mapped through the thesis arm's inverse kinematics, on the branch
/// nearest to the previous solution (initially to `q_hint`).
#[derive(Clone, Debug)]
pub struct CartesianPath {
    pub geometry: ThesisGeometry,
    pub shape: CartesianShape,
    q_prev: [f64; 3],
    /// The branch hint `q_prev` starts from (and goes back to on reset).
    q_hint: [f64; 3],
}

impl CartesianPath {
    /// Builds the path and checks, every `check_step` s over `[0, duration]`, that each target
    /// is reachable and regular (away from singular poses).
    pub fn new(
        geometry: ThesisGeometry,
        shape: CartesianShape,
        q_hint: [f64; 3],
        duration: f64,
        check_step: f64,
    ) -> Result<Self, TrajectoryError> {
        let mut probe = Self {
            geometry,
            shape: shape.clone(),
            q_prev: q_hint,
            q_hint,
        };
        let steps = (duration / check_step).ceil() as usize;
        let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for k in 0..=steps {
            probe.eval(
                (k as f64 * check_step).min(duration),
                &mut q,
                &mut qd,
                &mut qdd,
            )?;
        }
        Ok(Self {
            geometry,
            shape,
            q_prev: q_hint,
            q_hint,
        })
    }
}

impl Trajectory for CartesianPath {
    fn reset(&mut self) {
        self.q_prev = self.q_hint;
    }
    fn dof(&self) -> usize {
        3
    }
    fn eval(
        &mut self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), TrajectoryError> {
        let (p, pd, pdd) = self.shape.eval(t);
        let err = |source| TrajectoryError::Ik {
            t,
            point: [p.x, p.y, p.z],
            source,
        };
        let qs = self
            .geometry
            .inverse_nearest(&p, &self.q_prev)
            .map_err(err)?;
        let qds = self.geometry.inverse_velocity(&qs, &pd).map_err(err)?;
        let qdds = self
            .geometry
            .inverse_acceleration(&qs, &qds, &pdd)
            .map_err(err)?;
        self.q_prev = qs;
        q.copy_from_slice(&qs);
        qd.copy_from_slice(&qds);
        qdd.copy_from_slice(&qdds);
        Ok(())
    }
}
