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
mod error;
mod friction_armature;
pub(crate) use friction_armature::sign as friction_sign;
mod geometry;
mod inertia;
mod joint;
mod kernel;
mod parameters;
mod payload;
pub mod payload_export;

pub use builder::{JointSpec, ModelBuilder};
pub use error::ModelError;
pub(crate) use error::{check_armature, unknown};
pub(crate) use friction_armature::sign;
pub(crate) use geometry::{JointGeom, JointMotion, PlaceRot};
pub use inertia::{Inertia, PARAMETER_NAMES, PARAMS_PER_BODY};
pub(crate) use joint::{frictionless, AxisKind};
pub use joint::{Frame, Friction, Joint, JointKind, JointLimits};
pub use payload::Payload;

use nalgebra::Vector3;
use std::sync::Arc;

use crate::spatial::Se3;

/// Index of a body (and of the joint that moves it).
pub type BodyId = usize;
/// Marks "no parent": the body hangs from the fixed base.
pub const BASE: usize = usize::MAX;

/// Where a model's description came from; some defaults follow from it (on a URDF arm the
/// estimate defaults to the payload, [`crate::config::resolve_estimate`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ModelSource {
    /// Built in code (the thesis arm, a host's [`ModelBuilder`]).
    #[default]
    Code,
    /// Loaded from a URDF: a real arm whose tip carries what the user attaches.
    Urdf,
    /// A real arm's published description in code or a DH table (the PUMA 560 built-in, a
    /// DH TOML file): like a URDF, its links are known and its tip carries what the user
    /// attaches.
    Published,
}

/// A validated kinematic tree with its current inertial parameters.
#[derive(Clone, Debug)]
pub struct Model {
    name: String,
    source: ModelSource,
    /// The joint table (names, bodies, kinds, limits, friction, armature), shared by every
    /// clone until one changes a joint's friction or armature: that owner then copies it
    /// (copy on write, [`Arc::make_mut`]).
    joints: Arc<[Joint]>,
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
    /// Each joint's transform classified for the recursions ([`JointGeom`]).
    pub(crate) geometry: Arc<[JointGeom]>,
    /// `support[a * n + b]`: body `a` is `b` or one of its ancestors.
    pub(crate) support: Arc<[bool]>,
    /// `subtree_end[b]`: body `b`'s subtree is `b .. subtree_end[b]` (a depth-first order);
    /// `None` when some subtree is not such a range.
    pub(crate) subtree_end: Option<Arc<[usize]>>,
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
    /// The arm's reach, m: the lengths of the joint placements along the chain from the tip
    /// frame's body to the base, plus the tip frame's offset (an upper bound of the tip's
    /// distance from the first joint in any configuration). At least 1 mm.
    pub fn reach(&self) -> f64 {
        let tip = &self.frames()[self.tip_frame()];
        let mut r = tip.placement.trans.norm();
        let mut b = tip.body;
        while b < self.dof() {
            let j = &self.joints()[b];
            if j.parent < self.dof() {
                r += j.placement.trans.norm();
            }
            b = j.parent;
        }
        r.max(1e-3)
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
    /// Consistency notes accepted at construction (see [`ModelBuilder::allow_triangle_violations`]).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    pub fn source(&self) -> ModelSource {
        self.source
    }
    /// The model, marked as coming from `source` (the loaders' mark).
    pub fn with_source(mut self, source: ModelSource) -> Self {
        self.source = source;
        self
    }
    /// Adds consistency notes (loaders use this for what the model cannot represent).
    pub fn with_warnings(mut self, w: Vec<String>) -> Self {
        self.warnings.extend(w);
        self
    }
    /// Is `a` an ancestor of `b` or `b` itself?
    #[inline]
    pub fn supports(&self, a: usize, b: usize) -> bool {
        self.support[a * self.dof() + b]
    }
    /// Whether `other` shares this model's structure (a clone of it, or of a clone): the
    /// parents, placements, axes, joint kinds, supports, frames and the joint table (with the
    /// joint and body names) are one allocation behind an `Arc`, and only the parameters
    /// (inertias, payloads, gravity) are each owner's. Friction and armature are each
    /// owner's too, but live in the joint table: changing one copies the table for that
    /// owner, which then no longer shares it.
    pub fn shares_structure_with(&self, other: &Model) -> bool {
        Arc::ptr_eq(&self.joints, &other.joints)
            && Arc::ptr_eq(&self.parents, &other.parents)
            && Arc::ptr_eq(&self.placements, &other.placements)
            && Arc::ptr_eq(&self.axes, &other.axes)
            && Arc::ptr_eq(&self.support, &other.support)
            && Arc::ptr_eq(&self.frames, &other.frames)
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
}
