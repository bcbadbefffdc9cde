//! Kinematic trees of rigid bodies: an immutable, validated structure whose inertial
//! parameters (and payloads) can change at run time without rebuilding it.
//!
//! Each movable joint moves exactly one body; fixed joints are merged into their parent by
//! the loaders. Bodies are stored in topological order (a parent before its children), and
//! this order is the joint order used everywhere: in `q`, in `tau`, in the rows of every
//! matrix and in the parameter vector `pi` (10 entries per body, see [`Inertia`]).

mod builder;
pub mod builtin;
pub mod dh;
mod inertia;
mod payload;

pub use builder::{JointSpec, ModelBuilder};
pub use inertia::{Inertia, PARAMETER_NAMES, PARAMS_PER_BODY};
pub use payload::Payload;

use nalgebra::Vector3;
use std::sync::Arc;
use thiserror::Error;

use crate::spatial::Se3;

/// Index of a body (and of the joint that moves it).
pub type BodyId = usize;
/// Marks "no parent": the body hangs from the fixed base.
pub const BASE: usize = usize::MAX;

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
    /// Parent body, or [`BASE`].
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

/// A named frame rigidly attached to a body (or to the base when `body` is [`BASE`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub placement: Se3,
}

/// Errors of model construction and modification.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    #[error("body '{body}': {reason}")]
    InvalidInertia { body: String, reason: String },
    #[error("{what} '{name}' is defined twice: names must be unique")]
    DuplicateName { what: &'static str, name: String },
    #[error("joint '{joint}': parent body index {parent} is not an earlier body (bodies must be added parent first)")]
    BadParent { joint: String, parent: usize },
    #[error("joint '{joint}': axis {axis:?} has zero length, expected a non-zero vector")]
    ZeroAxis { joint: String, axis: [f64; 3] },
    #[error("{field} is {value}, expected {expected}")]
    InvalidValue {
        field: String,
        value: String,
        expected: String,
    },
    #[error("model '{model}' has no movable joint")]
    NoJoints { model: String },
    #[error("no {what} named '{name}' (known: {known})")]
    Unknown {
        what: &'static str,
        name: String,
        known: String,
    },
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        what: String,
        got: usize,
        expected: usize,
    },
}

/// An armature must be a finite number >= 0.
pub(crate) fn check_armature(joint: &str, a: f64) -> Result<(), ModelError> {
    if a.is_finite() && a >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidValue {
            field: format!("joint '{joint}' armature"),
            value: a.to_string(),
            expected: "a finite number >= 0 (kg m^2)".into(),
        })
    }
}

/// The error for a name that is not among `known`.
pub(crate) fn unknown<'a>(
    what: &'static str,
    name: impl Into<String>,
    known: impl Iterator<Item = &'a str>,
) -> ModelError {
    ModelError::Unknown {
        what,
        name: name.into(),
        known: known.collect::<Vec<_>>().join(", "),
    }
}

/// A validated kinematic tree with its current inertial parameters.
#[derive(Clone, Debug)]
pub struct Model {
    name: String,
    joints: Vec<Joint>,
    /// Shared by every clone (the structure does not change after `build`).
    frames: Arc<[Frame]>,
    tip: usize,
    gravity: Vector3<f64>,
    /// The bodies' own inertias (without payloads).
    own: Vec<Inertia>,
    payloads: Vec<Payload>,
    /// Accept bodies that violate the triangle inequalities (published data sets do), noting
    /// them in `warnings` instead of failing.
    lenient: bool,
    warnings: Vec<String>,
    // Hot, derived arrays (struct of arrays for the recursive algorithms).
    // The structure, shared by every clone of the model (Arc): a controller's copy of the
    // model costs its parameters only.
    pub(crate) parents: Arc<[usize]>,
    pub(crate) placements: Arc<[Se3]>,
    pub(crate) axes: Arc<[Vector3<f64>]>,
    pub(crate) prismatic: Arc<[bool]>,
    /// Axis-aligned joints take a cheaper rotation.
    pub(crate) axis_kind: Arc<[AxisKind]>,
    /// `support[a * n + b]`: body `a` is `b` or one of its ancestors.
    pub(crate) support: Arc<[bool]>,
    /// Effective inertia of each body: own plus attached payloads.
    pub(crate) inertias: Vec<Inertia>,
    /// Armature per joint (see [`Joint::armature`]).
    pub(crate) armature: Vec<f64>,
    /// The generated kernels of this structure ([`crate::dynamics::generated`]), when found
    /// and enabled.
    pub(crate) kernel: Option<usize>,
    /// The kernel's terms that depend on the parameters only (inertias, armature,
    /// placements, gravity), refreshed by every method that changes them.
    pub(crate) kernel_constants: Vec<f64>,
    generated_enabled: bool,
    pub(crate) generated_forward: crate::dynamics::generated::GeneratedForward,
    /// The kernel's variant for symmetric bodies applies (its structure has one and the
    /// current inertias fit it); refreshed with the constants.
    pub(crate) kernel_symmetric: bool,
    frictionless: bool,
}

pub(crate) fn frictionless(joints: &[Joint]) -> bool {
    joints
        .iter()
        .all(|j| j.friction.viscous == 0.0 && j.friction.coulomb == 0.0)
}

impl Model {
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of degrees of freedom (= movable joints = bodies).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Length of the full inertial parameter vector `pi`.
    pub fn n_parameters(&self) -> usize {
        PARAMS_PER_BODY * self.dof()
    }
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }
    pub fn joint_index(&self, name: &str) -> Result<usize, ModelError> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| unknown("joint", name, self.joint_names().into_iter()))
    }
    /// Index of the body named `name` (a joint name also works).
    pub fn body_index(&self, name: &str) -> Result<usize, ModelError> {
        self.joints
            .iter()
            .position(|j| j.body == name || j.name == name)
            .ok_or_else(|| unknown("body", name, self.joints.iter().map(|j| j.body.as_str())))
    }
    pub fn parent(&self, body: usize) -> usize {
        self.parents[body]
    }
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    pub fn frame_index(&self, name: &str) -> Result<usize, ModelError> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| unknown("frame", name, self.frames.iter().map(|f| f.name.as_str())))
    }
    /// The frame whose origin is "the tip" (end effector) for tip-path errors and IK.
    pub fn tip_frame(&self) -> usize {
        self.tip
    }
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<(), ModelError> {
        if !(g.x.is_finite() && g.y.is_finite() && g.z.is_finite()) {
            return Err(ModelError::InvalidValue {
                field: "gravity".into(),
                value: format!("{:?}", [g.x, g.y, g.z]),
                expected: "three finite numbers (m/s^2)".into(),
            });
        }
        self.gravity = g;
        self.find_kernel();
        Ok(())
    }
    /// The generated dynamics kernels [`aba`](crate::dynamics::aba()) and
    /// [`rnea`](crate::dynamics::rnea()) run for this model's structure, if any (see
    /// [`crate::dynamics::generated`]).
    pub fn generated_kernel(&self) -> Option<&'static str> {
        self.kernel.map(crate::dynamics::generated::name)
    }
    /// Whether [`aba`](crate::dynamics::aba()) and [`rnea`](crate::dynamics::rnea()) may run
    /// a generated kernel for this structure (the default) or always the generic recursions.
    pub fn set_generated_kernels(&mut self, enabled: bool) {
        self.generated_enabled = enabled;
        self.find_kernel();
    }
    /// Which traced algorithm the generated forward dynamics run (default: the CRBA with its
    /// factorisation, the faster; see [`GeneratedForward`](crate::dynamics::generated::GeneratedForward)).
    pub fn set_generated_forward(&mut self, method: crate::dynamics::generated::GeneratedForward) {
        self.generated_forward = method;
    }
    pub fn generated_forward(&self) -> crate::dynamics::generated::GeneratedForward {
        self.generated_forward
    }
    pub(crate) fn find_kernel(&mut self) {
        self.kernel = if self.generated_enabled {
            crate::dynamics::generated::find(self)
        } else {
            None
        };
        self.refresh_kernel_constants();
    }
    /// Recomputes the kernel's parameter-only terms; allocation-free once sized.
    pub(crate) fn refresh_kernel_constants(&mut self) {
        use crate::dynamics::generated as g;
        if let Some(k) = self.kernel {
            let mut c = std::mem::take(&mut self.kernel_constants);
            g::refresh_constants(k, self, &mut c);
            self.kernel_constants = c;
            self.kernel_symmetric = g::has_symmetric_variant(k) && g::symmetric_bodies(self);
        } else {
            self.kernel_symmetric = false;
        }
    }
    /// Whether the generated kernel runs its variant for bodies symmetric about their frame's
    /// x-y plane (`h_z = I_xz = I_yz = 0` for every body; the thesis arm with its payloads),
    /// which the parameters decide anew on every change.
    pub fn generated_symmetric_variant(&self) -> bool {
        self.kernel.is_some() && self.kernel_symmetric
    }
    /// Consistency notes accepted at construction (see [`ModelBuilder::allow_triangle_violations`]).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Adds consistency notes (loaders use this for what the model cannot represent).
    pub fn with_warnings(mut self, w: Vec<String>) -> Self {
        self.warnings.extend(w);
        self
    }
    fn validate_inertia(&self, body: &str, inertia: &Inertia) -> Result<(), ModelError> {
        if self.lenient {
            inertia.validate_basic(body)
        } else {
            inertia.validate(body)
        }
    }
    /// Effective inertia of body `i` (own + payloads).
    pub fn inertia(&self, i: usize) -> &Inertia {
        &self.inertias[i]
    }
    /// Own inertia of body `i`, without payloads.
    pub fn own_inertia(&self, i: usize) -> &Inertia {
        &self.own[i]
    }
    /// Is `a` an ancestor of `b` or `b` itself?
    #[inline]
    pub fn supports(&self, a: usize, b: usize) -> bool {
        self.support[a * self.dof() + b]
    }

    /// The full parameter vector `pi` (effective: own + payloads), 10 per body.
    pub fn parameters(&self) -> Vec<f64> {
        let mut p = vec![0.0; self.n_parameters()];
        self.write_parameters(&mut p);
        p
    }
    pub fn write_parameters(&self, out: &mut [f64]) {
        for (i, inertia) in self.inertias.iter().enumerate() {
            inertia.write_parameters(&mut out[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
        }
    }
    /// Sets the effective parameters to `pi` (payloads stay attached; the bodies' own
    /// inertias absorb the difference). Each body's result must be physically consistent.
    pub fn set_parameters(&mut self, pi: &[f64]) -> Result<(), ModelError> {
        if pi.len() != self.n_parameters() {
            return Err(ModelError::Length {
                what: "parameter vector".into(),
                got: pi.len(),
                expected: self.n_parameters(),
            });
        }
        for i in 0..self.dof() {
            let eff = Inertia::from_parameters(&pi[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
            self.validate_inertia(&self.joints[i].body, &eff)?;
        }
        for i in 0..self.dof() {
            let eff = Inertia::from_parameters(&pi[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
            self.own[i] = eff.sub(&self.payload_sum(i));
        }
        self.refresh_inertias();
        Ok(())
    }
    /// Sets the effective parameters of body `i` to `p` (10 entries) without any
    /// consistency check and without allocating: for controllers whose model holds
    /// *estimates*, which may leave the physical set during adaptation. The body's own
    /// inertia absorbs the difference from its payloads.
    pub fn set_body_parameters_unchecked(&mut self, i: usize, p: &[f64]) {
        self.set_body_parameters_deferred(i, p);
        self.refresh_kernel_constants();
    }
    /// [`Model::set_body_parameters_unchecked`] without refreshing the kernel constants: for
    /// updates of several bodies at once, which call [`Model::refresh_kernel_constants`] after
    /// the last (the kernels read stale terms until then).
    pub(crate) fn set_body_parameters_deferred(&mut self, i: usize, p: &[f64]) {
        let eff = Inertia::from_parameters(p);
        let mut own = eff;
        for pl in self.payloads.iter().filter(|pl| pl.body == i) {
            own = own.sub(&pl.inertia);
        }
        self.own[i] = own;
        self.inertias[i] = eff;
    }
    /// Sets body `i`'s own inertia (payloads stay attached).
    pub fn set_body_inertia(&mut self, i: usize, inertia: Inertia) -> Result<(), ModelError> {
        self.check_body(i)?;
        self.validate_inertia(&self.joints[i].body, &inertia.add(&self.payload_sum(i)))?;
        self.own[i] = inertia;
        self.refresh_inertias();
        Ok(())
    }
    /// Attaches a payload; returns its index in [`Model::payloads`].
    pub fn attach_payload(&mut self, payload: Payload) -> Result<usize, ModelError> {
        self.check_body(payload.body)?;
        payload.inertia.validate(&payload.name)?;
        if self.payloads.iter().any(|p| p.name == payload.name) {
            return Err(ModelError::DuplicateName {
                what: "payload",
                name: payload.name,
            });
        }
        self.payloads.push(payload);
        self.refresh_inertias();
        Ok(self.payloads.len() - 1)
    }
    /// Detaches the payload named `name` and returns it.
    pub fn detach_payload(&mut self, name: &str) -> Result<Payload, ModelError> {
        let k = self
            .payloads
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                unknown(
                    "payload",
                    name,
                    self.payloads.iter().map(|p| p.name.as_str()),
                )
            })?;
        let p = self.payloads.remove(k);
        self.refresh_inertias();
        Ok(p)
    }
    pub fn payloads(&self) -> &[Payload] {
        &self.payloads
    }
    /// Friction torque `viscous qd + coulomb sign(qd)` per joint (`sign(0) = 0`).
    pub fn friction_torque(&self, qd: &[f64], out: &mut [f64]) {
        for ((o, j), &v) in out.iter_mut().zip(&self.joints).zip(qd) {
            let s = if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            };
            *o = j.friction.viscous * v + j.friction.coulomb * s;
        }
    }
    /// Armature per joint, kg m^2 (see [`Joint::armature`]).
    pub fn armature(&self) -> &[f64] {
        &self.armature
    }
    /// `out[i] += armature_i x[i]`: the armature's share of a torque (`x = qdd`), of a
    /// momentum (`x = qd`) or of a Slotine-Li torque (`x = qdd_r`).
    #[inline]
    pub fn add_armature_times(&self, x: &[f64], out: &mut [f64]) {
        for ((o, &a), &v) in out.iter_mut().zip(&self.armature).zip(x) {
            *o += a * v;
        }
    }
    /// The rotors' kinetic energy `1/2 sum armature_i qd_i^2`.
    pub fn armature_energy(&self, qd: &[f64]) -> f64 {
        self.armature
            .iter()
            .zip(qd)
            .map(|(&a, &v)| 0.5 * a * v * v)
            .sum()
    }
    /// Sets joint `joint`'s armature (a finite number >= 0, kg m^2).
    pub fn set_armature(&mut self, joint: usize, armature: f64) -> Result<(), ModelError> {
        self.check_body(joint)?;
        check_armature(&self.joints[joint].name, armature)?;
        self.joints[joint].armature = armature;
        self.armature[joint] = armature;
        self.refresh_kernel_constants();
        Ok(())
    }
    pub fn set_friction(&mut self, joint: usize, f: Friction) -> Result<(), ModelError> {
        self.check_body(joint)?;
        for (what, v) in [("viscous", f.viscous), ("coulomb", f.coulomb)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::InvalidValue {
                    field: format!("joint '{}' friction.{what}", self.joints[joint].name),
                    value: v.to_string(),
                    expected: "a finite number >= 0".into(),
                });
            }
        }
        self.joints[joint].friction = f;
        self.frictionless = frictionless(&self.joints);
        Ok(())
    }
    /// No joint has friction (every coefficient zero): [`Model::friction_torque`] is zero.
    #[inline]
    /// Whether `other` shares this model's structure (a clone of it, or of a clone): the
    /// parents, placements, axes, joint kinds, supports and frames are one allocation behind
    /// an `Arc`, and only the parameters (inertias, payloads, friction, armature, gravity)
    /// are each owner's.
    pub fn shares_structure_with(&self, other: &Model) -> bool {
        Arc::ptr_eq(&self.parents, &other.parents)
            && Arc::ptr_eq(&self.placements, &other.placements)
            && Arc::ptr_eq(&self.axes, &other.axes)
            && Arc::ptr_eq(&self.support, &other.support)
            && Arc::ptr_eq(&self.frames, &other.frames)
    }
    pub fn frictionless(&self) -> bool {
        self.frictionless
    }

    fn check_body(&self, i: usize) -> Result<(), ModelError> {
        if i >= self.dof() {
            return Err(ModelError::InvalidValue {
                field: "body index".into(),
                value: i.to_string(),
                expected: format!("< {}", self.dof()),
            });
        }
        Ok(())
    }
    fn payload_sum(&self, i: usize) -> Inertia {
        self.payloads
            .iter()
            .filter(|p| p.body == i)
            .fold(Inertia::zero(), |acc, p| acc.add(&p.inertia))
    }
    fn refresh_inertias(&mut self) {
        for i in 0..self.dof() {
            self.inertias[i] = self.own[i].add(&self.payload_sum(i));
        }
        self.refresh_kernel_constants();
    }
}
