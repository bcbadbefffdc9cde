//! Building and validating a [`Model`].

use nalgebra::Vector3;
use std::sync::Arc;

use super::{
    unknown, Frame, Friction, Inertia, Joint, JointKind, JointLimits, Model, ModelError, BASE,
};
use crate::spatial::Se3;

/// What a loader says about one movable joint and its body.
#[derive(Clone, Debug)]
pub struct JointSpec {
    pub name: String,
    pub body: String,
    pub kind: JointKind,
    /// Parent body index or [`BASE`].
    pub parent: usize,
    pub placement: Se3,
    pub axis: Vector3<f64>,
    pub limits: JointLimits,
    pub friction: Friction,
    /// Reflected rotor inertia (see [`super::Joint::armature`]).
    pub armature: f64,
    /// Inertia of the body in its own (joint) frame.
    pub inertia: Inertia,
}

impl JointSpec {
    /// A joint with no limits and no friction.
    pub fn new(
        name: &str,
        kind: JointKind,
        parent: usize,
        placement: Se3,
        axis: Vector3<f64>,
        inertia: Inertia,
    ) -> Self {
        Self {
            name: name.into(),
            body: format!("{name}_body"),
            kind,
            parent,
            placement,
            axis,
            limits: JointLimits::default(),
            friction: Friction::default(),
            armature: 0.0,
            inertia,
        }
    }
}

/// Collects joints and frames, then validates everything at once in [`ModelBuilder::build`].
#[derive(Clone, Debug)]
pub struct ModelBuilder {
    name: String,
    joints: Vec<JointSpec>,
    frames: Vec<Frame>,
    tip: Option<String>,
    gravity: Vector3<f64>,
    lenient: bool,
}

impl ModelBuilder {
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            joints: vec![],
            frames: vec![],
            tip: None,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            lenient: false,
        }
    }
    pub fn gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = g;
        self
    }
    /// Accept bodies whose principal moments violate the triangle inequalities (as some
    /// published parameter sets do); each is recorded in [`Model::warnings`]. Negative masses
    /// and indefinite inertias are still rejected.
    pub fn allow_triangle_violations(mut self, allow: bool) -> Self {
        self.lenient = allow;
        self
    }
    /// Adds a joint and its body; returns the body index.
    pub fn add_joint(&mut self, spec: JointSpec) -> usize {
        self.joints.push(spec);
        self.joints.len() - 1
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
    /// Adds a named frame on body `body` (or [`BASE`]).
    pub fn add_frame(&mut self, name: &str, body: usize, placement: Se3) {
        self.frames.push(Frame {
            name: name.into(),
            body,
            placement,
        });
    }
    /// Names the tip frame (default: a frame `tip` at the last body's origin).
    pub fn set_tip(&mut self, frame: &str) {
        self.tip = Some(frame.into());
    }

    pub fn build(self) -> Result<Model, ModelError> {
        let n = self.joints.len();
        if n == 0 {
            return Err(ModelError::NoJoints { model: self.name });
        }
        let finite3 = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        let mut names = std::collections::HashSet::new();
        let mut bodies = std::collections::HashSet::new();
        let mut joints = Vec::with_capacity(n);
        let mut own = Vec::with_capacity(n);
        let mut warnings = Vec::new();
        for (i, s) in self.joints.into_iter().enumerate() {
            if !names.insert(s.name.clone()) {
                return Err(ModelError::DuplicateName {
                    what: "joint",
                    name: s.name,
                });
            }
            if !bodies.insert(s.body.clone()) {
                return Err(ModelError::DuplicateName {
                    what: "body",
                    name: s.body,
                });
            }
            if s.parent != BASE && s.parent >= i {
                return Err(ModelError::BadParent {
                    joint: s.name,
                    parent: s.parent,
                });
            }
            let norm = s.axis.norm();
            if !(norm.is_finite() && norm > 1e-12) {
                return Err(ModelError::ZeroAxis {
                    joint: s.name,
                    axis: [s.axis.x, s.axis.y, s.axis.z],
                });
            }
            check_pose(&format!("joint '{}' placement", s.name), &s.placement)?;
            if self.lenient {
                s.inertia.validate_basic(&s.body)?;
                if let Some(w) = s.inertia.triangle_violation() {
                    warnings.push(format!("body '{}': {w}", s.body));
                }
            } else {
                s.inertia.validate(&s.body)?;
            }
            if let (Some(lo), Some(hi)) = (s.limits.lower, s.limits.upper) {
                if lo.is_nan() || hi.is_nan() || lo > hi {
                    return Err(ModelError::InvalidValue {
                        field: format!("joint '{}' limits", s.name),
                        value: format!("lower {lo} > upper {hi}"),
                        expected: "lower <= upper".into(),
                    });
                }
            }
            for (what, v) in [
                ("viscous", s.friction.viscous),
                ("coulomb", s.friction.coulomb),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ModelError::InvalidValue {
                        field: format!("joint '{}' friction.{what}", s.name),
                        value: v.to_string(),
                        expected: "a finite number >= 0".into(),
                    });
                }
            }
            super::check_armature(&s.name, s.armature)?;
            own.push(s.inertia);
            joints.push(Joint {
                name: s.name,
                body: s.body,
                kind: s.kind,
                parent: s.parent,
                placement: s.placement,
                axis: s.axis / norm,
                limits: s.limits,
                friction: s.friction,
                armature: s.armature,
            });
        }
        if !finite3(&self.gravity) {
            return Err(ModelError::InvalidValue {
                field: "gravity".into(),
                value: format!("{:?}", [self.gravity.x, self.gravity.y, self.gravity.z]),
                expected: "three finite numbers (m/s^2)".into(),
            });
        }
        let mut frames = self.frames;
        let mut fnames = std::collections::HashSet::new();
        for f in &frames {
            if !fnames.insert(f.name.clone()) {
                return Err(ModelError::DuplicateName {
                    what: "frame",
                    name: f.name.clone(),
                });
            }
            if f.body != BASE && f.body >= n {
                return Err(ModelError::InvalidValue {
                    field: format!("frame '{}' body", f.name),
                    value: f.body.to_string(),
                    expected: format!("a body index < {n}"),
                });
            }
            check_pose(&format!("frame '{}' placement", f.name), &f.placement)?;
        }
        let tip = match self.tip {
            Some(t) => frames.iter().position(|f| f.name == t).ok_or_else(|| {
                unknown("frame", t.clone(), frames.iter().map(|f| f.name.as_str()))
            })?,
            None => match frames.iter().position(|f| f.name == "tip") {
                Some(k) => k,
                None => {
                    frames.push(Frame {
                        name: "tip".into(),
                        body: n - 1,
                        placement: Se3::identity(),
                    });
                    frames.len() - 1
                }
            },
        };
        let parents: Vec<usize> = joints.iter().map(|j| j.parent).collect();
        let placements: Vec<_> = joints.iter().map(|j| j.placement).collect();
        let axes: Vec<_> = joints.iter().map(|j| j.axis).collect();
        let prismatic: Vec<_> = joints
            .iter()
            .map(|j| j.kind == JointKind::Prismatic)
            .collect();
        let axis_kind: Vec<_> = joints
            .iter()
            .map(|j| super::AxisKind::of(&j.axis))
            .collect();
        let armature = joints.iter().map(|j| j.armature).collect();
        let geometry: Vec<_> = joints
            .iter()
            .map(|j| super::JointGeom::new(&j.placement, &j.axis, j.kind == JointKind::Prismatic))
            .collect();
        let mut support = vec![false; n * n];
        for b in 0..n {
            let mut k = b;
            while k != BASE {
                support[k * n + b] = true;
                k = joints[k].parent;
            }
        }
        // Each body's subtree as the range `b .. subtree_end[b]` when the order is depth-first
        // (as the loaders make it); `None` otherwise.
        let mut end: Vec<usize> = (1..=n).collect();
        for b in (0..n).rev() {
            let p = joints[b].parent;
            if p != BASE {
                end[p] = end[p].max(end[b]);
            }
        }
        let contiguous = (0..n).all(|b| (b..end[b]).all(|j| support[b * n + j]));
        let subtree_end: Option<Arc<[usize]>> = contiguous.then(|| end.into());
        let frictionless = super::frictionless(&joints);
        let mut model = Model {
            name: self.name,
            source: Default::default(),
            joints: joints.into(),
            frames: frames.into(),
            tip,
            gravity: self.gravity,
            inertias: own.clone(),
            own,
            payloads: vec![],
            lenient: self.lenient,
            warnings,
            parents: parents.into(),
            placements: placements.into(),
            axes: axes.into(),
            prismatic: prismatic.into(),
            axis_kind: axis_kind.into(),
            geometry: geometry.into(),
            support: support.into(),
            subtree_end,
            armature,
            kernel: None,
            kernel_constants: Vec::new(),
            generated_enabled: true,
            generated_forward: Default::default(),
            kernel_symmetric: false,
            frictionless,
        };
        model.find_kernel();
        Ok(model)
    }
}

fn check_pose(what: &str, x: &Se3) -> Result<(), ModelError> {
    if !(x.rot.iter().all(|v| v.is_finite()) && x.trans.iter().all(|v| v.is_finite())) {
        return Err(ModelError::InvalidValue {
            field: what.into(),
            value: format!("{x:?}"),
            expected: "finite numbers".into(),
        });
    }
    let err = (x.rot.transpose() * x.rot - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err > 1e-9 || x.rot.determinant() < 0.0 {
        return Err(ModelError::InvalidValue {
            field: format!("{what} rotation"),
            value: format!("{:?}", x.rot),
            expected: "a proper rotation matrix".into(),
        });
    }
    Ok(())
}
