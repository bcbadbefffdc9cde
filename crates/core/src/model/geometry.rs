//! The constant part of each joint's transform, classified when the model is built so that
//! the recursions apply it with the cheapest operations its kind allows
//! ([`crate::dynamics::lanes`]): the placement's rotation (identity, about one coordinate
//! axis, or general), its offset, and the joint's motion (about a coordinate axis, about a
//! general axis, or along one).

use nalgebra::{Matrix3, Vector3};

use super::AxisKind;
use crate::spatial::Se3;

/// The rotation of a joint's placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlaceRot {
    Identity,
    /// About the coordinate axis `axis` by the angle whose sine and cosine these are (a URDF
    /// `rpy` with one non-zero angle, as most arms' placements are): the matrix's own
    /// entries, so exactly the same rotation.
    Axis {
        axis: usize,
        s: f64,
        c: f64,
    },
    /// Composed with the joint's rotation at each state ([`crate::dynamics::lanes`]).
    General(Matrix3<f64>),
}

/// What the joint does to its body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointMotion {
    /// About the body's coordinate axis `axis` (0, 1, 2); `neg`: about its negative.
    Axis { axis: usize, neg: bool },
    /// About the unit axis `u`.
    General(Vector3<f64>),
    /// Along the unit axis `u`.
    Prismatic(Vector3<f64>),
}

/// The constant part of one joint, found when the model is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGeom {
    pub rot: PlaceRot,
    pub t: Vector3<f64>,
    pub t_zero: bool,
    pub motion: JointMotion,
}

impl JointGeom {
    pub(crate) fn new(placement: &Se3, axis: &Vector3<f64>, prismatic: bool) -> Self {
        let r = &placement.rot;
        let rot = if *r == Matrix3::identity() {
            PlaceRot::Identity
        } else if let Some((axis, s, c)) = axis_rotation(r) {
            PlaceRot::Axis { axis, s, c }
        } else {
            PlaceRot::General(*r)
        };
        let motion = if prismatic {
            JointMotion::Prismatic(*axis)
        } else {
            match AxisKind::of(axis) {
                AxisKind::X(s) => JointMotion::Axis {
                    axis: 0,
                    neg: s < 0.0,
                },
                AxisKind::Y(s) => JointMotion::Axis {
                    axis: 1,
                    neg: s < 0.0,
                },
                AxisKind::Z(s) => JointMotion::Axis {
                    axis: 2,
                    neg: s < 0.0,
                },
                AxisKind::General => JointMotion::General(*axis),
            }
        };
        Self {
            rot,
            t: placement.trans,
            t_zero: placement.trans == Vector3::zeros(),
            motion,
        }
    }
}

/// `(axis, sin, cos)` when `r` is exactly a rotation about a coordinate axis.
fn axis_rotation(r: &Matrix3<f64>) -> Option<(usize, f64, f64)> {
    (0..3).find_map(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let fixed = r[(k, k)] == 1.0
            && r[(k, a)] == 0.0
            && r[(k, b)] == 0.0
            && r[(a, k)] == 0.0
            && r[(b, k)] == 0.0;
        // About e_k: [[c, -s], [s, c]] on the axes (a, b) that follow k cyclically.
        let (c, s) = (r[(a, a)], r[(b, a)]);
        (fixed && r[(b, b)] == c && r[(a, b)] == -s).then_some((k, s, c))
    })
}
