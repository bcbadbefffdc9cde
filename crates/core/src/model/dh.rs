//! Denavit-Hartenberg tables to kinematic trees (serial chains).
//!
//! Standard convention (Denavit-Hartenberg 1955, as in Craig's first edition and the Robotics
//! Toolbox `DHRobot`): `T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`, the link frame `i` at the
//! far end of link `i`, joint `i` turning about `z_{i-1}`. Modified convention (Craig):
//! `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`, the link frame at joint `i`.
//!
//! Link masses, centres of mass and inertias are given in the DH link frame `i`, as the
//! Robotics Toolbox does; they are moved into the body (joint) frame used by the algorithms.
//! For the standard convention the body frame of link `i` is `frame_{i-1} Rz(theta_i) Tz(d_i)`
//! and the DH frame `i` sits at `Tx(a_i) Rx(alpha_i)` in it (a frame named `link{i}` is added
//! there); for the modified convention both coincide.

use nalgebra::{Matrix3, Vector3};

use super::{
    Friction, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder, ModelError, BASE,
};
use crate::spatial::{axis_angle, Se3};

/// Which DH convention a table uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DhConvention {
    Standard,
    Modified,
}

/// One row of a DH table with the link's dynamics.
#[derive(Clone, Debug)]
pub struct DhLink {
    pub name: String,
    /// Revolute or prismatic (continuous is accepted as revolute without limits).
    pub kind: JointKind,
    /// Joint angle offset (revolute) or constant angle (prismatic), rad.
    pub theta: f64,
    /// Link offset (revolute) or displacement offset (prismatic), m.
    pub d: f64,
    pub a: f64,
    pub alpha: f64,
    pub mass: f64,
    /// Centre of mass in the DH link frame.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, in the DH link frame axes.
    pub inertia: Matrix3<f64>,
    pub limits: JointLimits,
    pub friction: Friction,
    /// Reflected rotor inertia `J_m G^2`, kg m^2 (see [`super::Joint::armature`]).
    pub armature: f64,
}

impl DhLink {
    /// A massless revolute row.
    pub fn revolute(name: &str, theta: f64, d: f64, a: f64, alpha: f64) -> Self {
        Self {
            name: name.into(),
            kind: JointKind::Revolute,
            theta,
            d,
            a,
            alpha,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            limits: JointLimits::default(),
            friction: Friction::default(),
            armature: 0.0,
        }
    }
    pub fn with_dynamics(mut self, mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        self.mass = mass;
        self.com = com;
        self.inertia = inertia;
        self
    }
}

fn rz(t: f64) -> Se3 {
    Se3::rotation(axis_angle(&Vector3::z(), t))
}
fn rx(t: f64) -> Se3 {
    Se3::rotation(axis_angle(&Vector3::x(), t))
}
fn tz(d: f64) -> Se3 {
    Se3::translation(Vector3::new(0.0, 0.0, d))
}
fn tx(a: f64) -> Se3 {
    Se3::translation(Vector3::new(a, 0.0, 0.0))
}

/// Builds a serial chain from a DH table. `base` is the pose of frame 0 in the world, `tool`
/// the pose of the tip frame in the last DH frame.
pub fn model_from_dh(
    name: &str,
    convention: DhConvention,
    links: &[DhLink],
    base: Se3,
    tool: Se3,
    gravity: Vector3<f64>,
) -> Result<Model, ModelError> {
    model_from_dh_with(
        ModelBuilder::new(name).gravity(gravity),
        convention,
        links,
        base,
        tool,
    )
}

/// As [`model_from_dh`], starting from a configured builder (name, gravity, leniency).
pub fn model_from_dh_with(
    mut b: ModelBuilder,
    convention: DhConvention,
    links: &[DhLink],
    base: Se3,
    tool: Se3,
) -> Result<Model, ModelError> {
    let name = b.name().to_string();
    // Pose, in the previous body frame, of what the next joint's placement starts from.
    let mut carry = base;
    for (i, l) in links.iter().enumerate() {
        for (what, v) in [
            ("theta", l.theta),
            ("d", l.d),
            ("a", l.a),
            ("alpha", l.alpha),
            ("mass", l.mass),
        ] {
            if !v.is_finite() {
                return Err(ModelError::InvalidValue {
                    field: format!("link {} ('{}') {what}", i + 1, l.name),
                    value: v.to_string(),
                    expected: "a finite number".into(),
                });
            }
        }
        let prismatic = l.kind == JointKind::Prismatic;
        // Constant part before the joint motion, and the DH link frame in the body frame.
        let (placement, link_frame) = match convention {
            DhConvention::Standard => {
                let pre = if prismatic {
                    rz(l.theta).compose(&tz(l.d))
                } else {
                    tz(l.d).compose(&rz(l.theta))
                };
                (carry.compose(&pre), tx(l.a).compose(&rx(l.alpha)))
            }
            DhConvention::Modified => {
                let pre = rx(l.alpha).compose(&tx(l.a));
                let post = if prismatic {
                    rz(l.theta).compose(&tz(l.d))
                } else {
                    tz(l.d).compose(&rz(l.theta))
                };
                (carry.compose(&pre).compose(&post), Se3::identity())
            }
        };
        let inertia =
            Inertia::from_mass_com_inertia(l.mass, l.com, l.inertia).transformed(&link_frame);
        let body = format!("link{}", i + 1);
        let spec = JointSpec {
            name: l.name.clone(),
            body: body.clone(),
            kind: l.kind,
            parent: if i == 0 { BASE } else { i - 1 },
            placement,
            axis: Vector3::z(),
            limits: l.limits,
            friction: l.friction,
            armature: l.armature,
            inertia,
        };
        let k = b.add_joint(spec);
        b.add_frame(&format!("{body}_dh"), k, link_frame);
        carry = match convention {
            DhConvention::Standard => link_frame,
            DhConvention::Modified => Se3::identity(),
        };
    }
    if links.is_empty() {
        return Err(ModelError::NoJoints { model: name });
    }
    b.add_frame("tip", links.len() - 1, carry.compose(&tool));
    b.set_tip("tip");
    b.build()
}
