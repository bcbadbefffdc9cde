//! Joints and frames: how a joint moves its body, its limits, friction and armature, and
//! the named frames attached to bodies.

use nalgebra::Vector3;

use crate::spatial::Se3;

/// How a joint moves its body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis without limits; `q` is an angle.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
    pub fn is_prismatic(self) -> bool {
        self == JointKind::Prismatic
    }
}

/// Optional joint limits (position in rad or m, velocity, effort).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLimits {
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub velocity: Option<f64>,
    pub effort: Option<f64>,
}

/// Per-joint friction, kept apart from the rigid-body terms: `tau_f = viscous qd + coulomb sign(qd)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Friction {
    /// N m s / rad (or N s / m).
    pub viscous: f64,
    /// N m (or N).
    pub coulomb: f64,
}

/// Which coordinate axis (with sign) a joint axis is, if any; the rotation `R(q)` about it is
/// then formed column by column instead of by Rodrigues' formula.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AxisKind {
    X(f64),
    Y(f64),
    Z(f64),
    General,
}

impl AxisKind {
    pub(crate) fn of(u: &Vector3<f64>) -> Self {
        let exact = |a: f64, b: f64, c: f64| a.abs() == 1.0 && b == 0.0 && c == 0.0;
        if exact(u.x, u.y, u.z) {
            AxisKind::X(u.x)
        } else if exact(u.y, u.x, u.z) {
            AxisKind::Y(u.y)
        } else if exact(u.z, u.x, u.y) {
            AxisKind::Z(u.z)
        } else {
            AxisKind::General
        }
    }
}

/// A movable joint and the body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    /// Name of the body (URDF link) this joint moves.
    pub body: String,
    pub kind: JointKind,
    /// Parent body, or [`BASE`](super::BASE).
    pub parent: usize,
    /// Pose of the joint frame in the parent body's frame at `q = 0`.
    pub placement: Se3,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    pub limits: JointLimits,
    pub friction: Friction,
    /// Armature: the reflected rotor inertia `J_m G^2` of the joint's drive, kg m^2 (kg for a
    /// prismatic joint). It adds `armature qdd` to the joint's torque and `armature` to
    /// `M_ii`; the rotor's gyroscopic coupling is neglected (as in Pinocchio, Drake's
    /// reflected inertia and the Robotics Toolbox). Not an inertial parameter of `pi`.
    pub armature: f64,
}

/// A named frame rigidly attached to a body (or to the base when `body` is
/// [`BASE`](super::BASE)).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub placement: Se3,
}

pub(crate) fn frictionless(joints: &[Joint]) -> bool {
    joints
        .iter()
        .all(|j| j.friction.viscous == 0.0 && j.friction.coulomb == 0.0)
}
