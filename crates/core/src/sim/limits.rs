//! The joint limits a run must respect, checked before it starts: the reference's position
//! and velocity against the model's limits (URDF `<limit lower upper velocity>`), sampled at
//! every control instant of the horizon. The plant's own divergence bound and the torque
//! limits default to the model's velocity and effort limits (`config::LimitsSpec`,
//! `config::ActuatorSpec`).

use thiserror::Error;

use super::trajectory::{Trajectory, TrajectoryError};
use crate::model::Model;

/// A reference that leaves a joint's limits.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LimitError {
    #[error(
        "the reference of joint '{joint}' reaches {what} {value} at t = {t} s, outside its \
         limit [{lower}, {upper}]"
    )]
    Outside {
        joint: String,
        what: &'static str,
        value: f64,
        t: f64,
        lower: f64,
        upper: f64,
    },
    #[error("the reference of joint '{joint}' has {what} {value} at t = {t} s, expected a finite number")]
    NonFinite {
        joint: String,
        what: &'static str,
        value: f64,
        t: f64,
    },
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

/// Samples `traj` at `t = k period` over `[0, duration]` and checks that each joint's
/// position, velocity and acceleration are finite, its position within `[lower, upper]` and
/// its speed within `velocity`, where the model gives them.
/// Resets the trajectory afterwards.
pub fn check_reference_limits(
    model: &Model,
    traj: &mut dyn Trajectory,
    duration: f64,
    period: f64,
) -> Result<(), LimitError> {
    let n = model.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = (duration / period).round() as usize;
    let joints = model.joints();
    let result = (|| {
        for k in 0..=steps {
            let t = k as f64 * period;
            traj.eval(t, &mut q, &mut qd, &mut qdd)?;
            for (i, j) in joints.iter().enumerate() {
                for (what, v) in [
                    ("position", q[i]),
                    ("velocity", qd[i]),
                    ("acceleration", qdd[i]),
                ] {
                    if !v.is_finite() {
                        return Err(LimitError::NonFinite {
                            joint: j.name.clone(),
                            what,
                            value: v,
                            t,
                        });
                    }
                }
                let l = &j.limits;
                let (lo, hi) = (
                    l.lower.unwrap_or(f64::NEG_INFINITY),
                    l.upper.unwrap_or(f64::INFINITY),
                );
                // `!(inside)`, so that a NaN is outside too.
                let inside = q[i] >= lo && q[i] <= hi;
                if !inside {
                    return Err(LimitError::Outside {
                        joint: j.name.clone(),
                        what: "position",
                        value: q[i],
                        t,
                        lower: lo,
                        upper: hi,
                    });
                }
                if let Some(v) = l.velocity {
                    let inside = qd[i].abs() <= v;
                    if !inside {
                        return Err(LimitError::Outside {
                            joint: j.name.clone(),
                            what: "velocity",
                            value: qd[i],
                            t,
                            lower: -v,
                            upper: v,
                        });
                    }
                }
            }
        }
        Ok(())
    })();
    traj.reset();
    result
}

/// The planned configurations at `count` instants spread evenly over `[0, duration]` (the
/// trajectory reset after): the path the builders check the sampled loops along
/// ([`crate::config::BuildContext::path`]).
pub fn sample_path(
    traj: &mut dyn Trajectory,
    duration: f64,
    count: usize,
) -> Result<Vec<Vec<f64>>, TrajectoryError> {
    let n = traj.dof();
    let (mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n]);
    let k = count.max(2) - 1;
    let path = (0..=k)
        .map(|i| {
            let mut q = vec![0.0; n];
            traj.eval(duration * i as f64 / k as f64, &mut q, &mut qd, &mut qdd)?;
            Ok(q)
        })
        .collect();
    traj.reset();
    path
}

/// Per joint, the model's effort limit (infinite where it gives none); `None` when no joint
/// has one.
pub fn effort_limits(model: &Model) -> Option<Vec<f64>> {
    let j = model.joints();
    j.iter().any(|j| j.limits.effort.is_some()).then(|| {
        j.iter()
            .map(|j| j.limits.effort.unwrap_or(f64::INFINITY))
            .collect()
    })
}

/// Per joint, the model's velocity limit (`fallback` where it gives none); `None` when no
/// joint has one.
pub fn velocity_limits(model: &Model, fallback: f64) -> Option<Vec<f64>> {
    let j = model.joints();
    j.iter().any(|j| j.limits.velocity.is_some()).then(|| {
        j.iter()
            .map(|j| j.limits.velocity.unwrap_or(fallback))
            .collect()
    })
}
