//! URDF models (parsed by `urdf-rs`): revolute, continuous, prismatic and fixed joints.
//!
//! The link tree is walked depth first from its single root (children in file order, as
//! Pinocchio does), so the joint order matches Pinocchio's. Fixed joints and locked joints
//! merge the child link into its parent body (inertia moved into the body frame, the link kept
//! as a named frame). Each movable joint's body frame is its child link's frame. Links fixed
//! to the root belong to the base and carry no dynamics. Mimic tags are read but not enforced:
//! a mimic joint is an independent degree of freedom (as in Pinocchio by default); the model
//! records a warning.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use sacm_core::model::{
    Friction, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder, BASE,
};
use sacm_core::spatial::{axis_angle, rpy, Se3};

use crate::LoadError;

/// Options of the URDF loader.
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// Joints to lock, with their positions (rad or m).
    pub locks: Vec<(String, f64)>,
    /// Link whose frame is the tip (default: the deepest leaf link, first in file order).
    pub tip_link: Option<String>,
    /// Accept inertias that violate the triangle inequalities (recorded as warnings).
    pub allow_triangle_violations: bool,
}

/// Loads a URDF file.
pub fn load_urdf_file(path: &str, opts: &UrdfOptions) -> Result<Model, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
        path: path.into(),
        source: e,
    })?;
    load_urdf_str(&text, path, opts)
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::new(
        rpy(p.rpy[0], p.rpy[1], p.rpy[2]),
        Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    )
}

/// Loads URDF text; `path` is only used in messages.
pub fn load_urdf_str(text: &str, path: &str, opts: &UrdfOptions) -> Result<Model, LoadError> {
    let bad = |message: String| LoadError::UnsupportedUrdf {
        path: path.into(),
        message,
    };
    // Which links really declare an <inertial> (urdf-rs fills in a zero default).
    let doc = roxmltree::Document::parse(text).map_err(|e| LoadError::Urdf {
        path: path.into(),
        message: e.to_string(),
    })?;
    let has_inertial: std::collections::HashSet<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("link") && n.children().any(|c| c.has_tag_name("inertial")))
        .filter_map(|n| n.attribute("name").map(String::from))
        .collect();
    let robot = urdf_rs::read_from_string(text).map_err(|e| LoadError::Urdf {
        path: path.into(),
        message: e.to_string(),
    })?;

    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    if link_index.len() != robot.links.len() {
        return Err(bad("two links share a name".into()));
    }
    let mut child_joints: Vec<Vec<usize>> = vec![vec![]; robot.links.len()];
    let mut has_parent = vec![false; robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        let p = *link_index.get(j.parent.link.as_str()).ok_or_else(|| {
            bad(format!(
                "joint '{}' names unknown parent link '{}'",
                j.name, j.parent.link
            ))
        })?;
        let c = *link_index.get(j.child.link.as_str()).ok_or_else(|| {
            bad(format!(
                "joint '{}' names unknown child link '{}'",
                j.name, j.child.link
            ))
        })?;
        if has_parent[c] {
            return Err(bad(format!(
                "link '{}' is the child of more than one joint (not a tree)",
                j.child.link
            )));
        }
        has_parent[c] = true;
        child_joints[p].push(k);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&i| !has_parent[i]).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(bad(format!(
            "expected exactly one root link, found {}: {names:?}",
            roots.len()
        )));
    }
    for (name, _) in &opts.locks {
        match robot.joints.iter().find(|j| &j.name == name) {
            None => {
                return Err(LoadError::Field {
                    field: "--lock".into(),
                    value: name.clone(),
                    expected: format!(
                        "a joint of '{path}': {}",
                        robot
                            .joints
                            .iter()
                            .map(|j| j.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })
            }
            Some(j) if matches!(j.joint_type, urdf_rs::JointType::Fixed) => {
                return Err(LoadError::Field {
                    field: "--lock".into(),
                    value: name.clone(),
                    expected: "a movable joint (this one is fixed)".into(),
                })
            }
            _ => {}
        }
    }
    let locks: HashMap<&str, f64> = opts.locks.iter().map(|(n, v)| (n.as_str(), *v)).collect();

    let mut b =
        ModelBuilder::new(&robot.name).allow_triangle_violations(opts.allow_triangle_violations);
    let mut specs: Vec<JointSpec> = vec![];
    let mut body_has_inertial: Vec<bool> = vec![];
    let mut frames: Vec<(String, usize, Se3, usize)> = vec![]; // name, body, pose, depth
    let mut warnings = vec![];
    // Depth-first walk in file order. A stack item is a link to visit, in a body, at a pose
    // in that body's frame; a movable joint creates its body when its child link is visited,
    // so body indices follow the pre-order (Pinocchio's order).
    enum Item {
        Link {
            link: usize,
            body: usize,
            x_bl: Se3,
            depth: usize,
        },
        Joint {
            k: usize,
            body: usize,
            x_bl: Se3,
            depth: usize,
        },
    }
    let mut stack = vec![Item::Link {
        link: roots[0],
        body: BASE,
        x_bl: Se3::identity(),
        depth: 0,
    }];
    while let Some(item) = stack.pop() {
        let (link, body, x_bl, depth) = match item {
            Item::Link {
                link,
                body,
                x_bl,
                depth,
            } => (link, body, x_bl, depth),
            Item::Joint {
                k,
                body,
                x_bl,
                depth,
            } => {
                let j = &robot.joints[k];
                let child = link_index[j.child.link.as_str()];
                let origin = x_bl.compose(&pose(&j.origin));
                let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let kind = match j.joint_type {
                    urdf_rs::JointType::Fixed => None,
                    urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
                    urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
                    urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
                    ref other => {
                        return Err(bad(format!(
                            "joint '{}' has type {other:?}: supported are revolute, continuous, prismatic and fixed",
                            j.name
                        )))
                    }
                };
                if kind.is_some() && (axis.norm().is_nan() || axis.norm() <= 1e-12) {
                    return Err(bad(format!(
                        "joint '{}' has a zero axis {:?}",
                        j.name, j.axis.xyz.0
                    )));
                }
                match (kind, locks.get(j.name.as_str()).copied()) {
                    (None, _) => (child, body, origin, depth + 1),
                    (Some(kind), Some(v)) => {
                        let u = axis.normalize();
                        let motion = if kind == JointKind::Prismatic {
                            Se3::translation(u * v)
                        } else {
                            Se3::rotation(axis_angle(&u, v))
                        };
                        let (lo, hi) = (j.limit.lower, j.limit.upper);
                        if kind != JointKind::Continuous && lo < hi && !(lo..=hi).contains(&v) {
                            return Err(LoadError::Field {
                                field: format!("--lock {}", j.name),
                                value: v.to_string(),
                                expected: format!(
                                    "a position within the joint's limits [{lo}, {hi}]"
                                ),
                            });
                        }
                        (child, body, origin.compose(&motion), depth + 1)
                    }
                    (Some(kind), None) => {
                        if j.mimic.is_some() {
                            warnings.push(format!(
                                "joint '{}' mimics another joint; it is treated as an independent degree of freedom",
                                j.name
                            ));
                        }
                        let positive = |v: f64| Some(v).filter(|v| *v > 0.0);
                        let (lower, upper) = if kind == JointKind::Continuous {
                            (None, None)
                        } else {
                            (Some(j.limit.lower), Some(j.limit.upper))
                        };
                        let limits = JointLimits {
                            lower,
                            upper,
                            velocity: positive(j.limit.velocity),
                            effort: positive(j.limit.effort),
                        };
                        let friction = j
                            .dynamics
                            .as_ref()
                            .map(|d| Friction {
                                viscous: d.damping,
                                coulomb: d.friction,
                            })
                            .unwrap_or_default();
                        specs.push(JointSpec {
                            name: j.name.clone(),
                            body: j.child.link.clone(),
                            kind,
                            parent: body,
                            placement: origin,
                            axis,
                            limits,
                            friction,
                            // URDF has no armature; a scenario's model.armature sets it.
                            armature: 0.0,
                            inertia: Inertia::zero(),
                        });
                        body_has_inertial.push(false);
                        (child, specs.len() - 1, Se3::identity(), depth + 1)
                    }
                }
            }
        };
        let l = &robot.links[link];
        frames.push((l.name.clone(), body, x_bl, depth));
        if has_inertial.contains(&l.name) && body != BASE {
            let i = &l.inertial;
            let m = i.mass.value;
            let ip = &i.inertia;
            let ic = Matrix3::new(
                ip.ixx, ip.ixy, ip.ixz, ip.ixy, ip.iyy, ip.iyz, ip.ixz, ip.iyz, ip.izz,
            );
            let xi = pose(&i.origin);
            let local =
                Inertia::from_mass_com_inertia(m, xi.trans, xi.rot * ic * xi.rot.transpose());
            let in_model = |e| LoadError::InModel {
                path: path.into(),
                source: e,
            };
            local.validate_basic(&l.name).map_err(in_model)?;
            if !opts.allow_triangle_violations {
                if let Some(w) = local.triangle_violation() {
                    return Err(in_model(sacm_core::ModelError::InvalidInertia {
                        body: l.name.clone(),
                        reason: w,
                    }));
                }
            }
            specs[body].inertia = specs[body].inertia.add(&local.transformed(&x_bl));
            body_has_inertial[body] = true;
        }
        for &k in child_joints[link].iter().rev() {
            stack.push(Item::Joint {
                k,
                body,
                x_bl,
                depth,
            });
        }
    }
    // The walk is depth first, so every parent precedes its children.
    for (k, s) in specs.iter().enumerate() {
        if !body_has_inertial[k] {
            return Err(LoadError::MissingInertial {
                path: path.into(),
                link: s.body.clone(),
                joint: s.name.clone(),
            });
        }
    }
    if specs.is_empty() {
        return Err(bad(
            "no movable joint (every joint is fixed or locked)".into()
        ));
    }
    for s in specs {
        b.add_joint(s);
    }
    let tip = match &opts.tip_link {
        Some(t) => {
            if !frames.iter().any(|f| &f.0 == t) {
                return Err(LoadError::Field {
                    field: "tip link".into(),
                    value: t.clone(),
                    expected: "a link of the URDF".into(),
                });
            }
            t.clone()
        }
        None => {
            let leaves: Vec<&(String, usize, Se3, usize)> = frames
                .iter()
                .filter(|f| child_joints[link_index[f.0.as_str()]].is_empty() && f.1 != BASE)
                .collect();
            let deepest = leaves.iter().map(|f| f.3).max().unwrap_or(0);
            leaves
                .iter()
                .find(|f| f.3 == deepest)
                .map(|f| f.0.clone())
                .unwrap_or_else(|| frames.last().unwrap().0.clone())
        }
    };
    for (name, body, x, _) in &frames {
        b.add_frame(name, *body, *x);
    }
    b.set_tip(&tip);
    let model = b.build().map_err(|e| LoadError::InModel {
        path: path.into(),
        source: e,
    })?;
    Ok(model
        .with_warnings(warnings)
        .with_source(sacm_core::model::ModelSource::Urdf))
}
