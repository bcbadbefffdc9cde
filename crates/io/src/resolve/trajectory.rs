//! The desired motion of a scenario: harmonics, set point, quintic, or a Cartesian path of
//! the thesis arm.

use nalgebra::Vector3;
use sacm_core::dynamics::thesis_kinematics::ThesisGeometry;
use sacm_core::model::Model;
use sacm_core::sim::trajectory::{
    CartesianPath, CartesianShape, Harmonic, Quintic, SetPoint, Trajectory, THESIS_MULTIPLIERS,
};

use crate::check::{field, per_joint, positive};
use crate::scenario::{Scenario, TrajectorySpec};
use crate::LoadError;

/// The thesis arm's geometry read off a 3-dof model (link 3's offset and the tip offset),
/// checked against its forward kinematics.
fn thesis_geometry(model: &Model) -> Result<ThesisGeometry, LoadError> {
    let bad = || {
        field(
            "trajectory.kind",
            "a Cartesian path",
            format!("a thesis-arm model (got '{}')", model.name()),
        )
    };
    if model.dof() != 3 {
        return Err(bad());
    }
    let a2 = model.joints()[2].placement.trans.norm();
    let a3 = model.frames()[model.tip_frame()].placement.trans.norm();
    let geo = ThesisGeometry::new(a2, a3);
    let mut ws = sacm_core::dynamics::kinematics::KinematicsWs::new(model);
    for q in [[0.3, 0.4, -0.7], [-1.2, -0.3, 1.1]] {
        let p =
            sacm_core::dynamics::kinematics::tip_position(model, &mut ws, &q).map_err(|_| bad())?;
        if (p - geo.forward(&q)).norm() > 1e-9 {
            return Err(bad());
        }
    }
    Ok(geo)
}

/// Builds the trajectory (fresh state) of a scenario for a model with `n` joints.
pub fn trajectory(s: &Scenario, model: &Model) -> Result<Box<dyn Trajectory>, LoadError> {
    let n = model.dof();
    let terr = |e: sacm_core::sim::trajectory::TrajectoryError| {
        field("trajectory", e.to_string(), "a followable trajectory")
    };
    Ok(match &s.trajectory {
        TrajectorySpec::Harmonic {
            a,
            b,
            phi,
            omega,
            multipliers,
        } => {
            per_joint("trajectory.A", a, n)?;
            per_joint("trajectory.B", b, n)?;
            per_joint("trajectory.phi", phi, n)?;
            let k = match multipliers {
                Some(k) => k.clone(),
                None => (0..n).map(|i| THESIS_MULTIPLIERS[i % 3]).collect(),
            };
            let omega = omega.ok_or_else(|| {
                field(
                    "trajectory.omega",
                    "absent",
                    "rad/s (derived when resolved)",
                )
            })?;
            Box::new(Harmonic::new(a.clone(), b.clone(), phi.clone(), omega, k).map_err(terr)?)
        }
        TrajectorySpec::Setpoint { q } => {
            per_joint("trajectory.q", q, n)?;
            Box::new(SetPoint { q: q.clone() })
        }
        TrajectorySpec::Quintic { from, to, t0, t1 } => {
            per_joint("trajectory.from", from, n)?;
            per_joint("trajectory.to", to, n)?;
            Box::new(Quintic::new(from.clone(), to.clone(), *t0, *t1).map_err(terr)?)
        }
        TrajectorySpec::CartesianCircle {
            center,
            radius,
            plane,
            omega,
            phase,
        } => {
            let geo = thesis_geometry(model)?;
            positive("trajectory.radius", *radius)?;
            positive("trajectory.omega", *omega)?;
            let (u, v) = match plane.as_str() {
                "xy" => (Vector3::x(), Vector3::y()),
                "xz" => (Vector3::x(), Vector3::z()),
                "yz" => (Vector3::y(), Vector3::z()),
                other => {
                    return Err(field(
                        "trajectory.plane",
                        format!("'{other}'"),
                        "'xy', 'xz' or 'yz'",
                    ))
                }
            };
            let shape = CartesianShape::Circle {
                center: Vector3::from(*center),
                radius: *radius,
                u,
                v,
                omega: *omega,
                phase: *phase,
            };
            Box::new(
                CartesianPath::new(geo, shape, [0.0, 0.4, -0.9], s.duration, 1e-3).map_err(terr)?,
            )
        }
        TrajectorySpec::CartesianLine { from, to, t0, t1 } => {
            let geo = thesis_geometry(model)?;
            if t1.is_nan() || t0.is_nan() || t1 <= t0 {
                return Err(field("trajectory.t1", t1, format!("> t0 = {t0}")));
            }
            let shape = CartesianShape::Line {
                p0: Vector3::from(*from),
                p1: Vector3::from(*to),
                t0: *t0,
                t1: *t1,
            };
            Box::new(
                CartesianPath::new(geo, shape, [0.0, 0.4, -0.9], s.duration, 1e-3).map_err(terr)?,
            )
        }
    })
}

/// Fills in what a harmonic trajectory leaves out with the arm's default exciting
/// trajectory (sacm_core::config::exciting_harmonic), for a loop sampled every `period` s.
pub(crate) fn derive_defaults(
    s: &mut Scenario,
    model: &Model,
    period: f64,
) -> Result<(), LoadError> {
    if let TrajectorySpec::Harmonic {
        a,
        b,
        phi,
        omega,
        multipliers,
    } = &mut s.trajectory
    {
        // The multipliers alone default to the cycled thesis pairs (in `trajectory`).
        if a.is_empty() || b.is_empty() || phi.is_empty() || omega.is_none() {
            let n = model.dof();
            let d = sacm_core::config::exciting_harmonic(model, &vec![0.0; n], period)
                .map_err(crate::check::from_control)?;
            if a.is_empty() {
                *a = d.a;
            }
            if b.is_empty() {
                *b = d.b;
            }
            if phi.is_empty() {
                *phi = d.phi;
            }
            omega.get_or_insert(d.omega);
            multipliers.get_or_insert(d.multipliers);
        }
    }
    Ok(())
}
