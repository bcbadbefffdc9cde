//! Any model as URDF: the identified arm of a built-in or a DH table (`sacm identify` on a
//! model that has no source file to edit). A base link `sacm_base`, then per joint its body as
//! a link (its `<inertial>` the body's own parameters, or the identified ones) and the joint
//! (placement as `<origin xyz rpy>`, axis, limits, `<dynamics damping friction>`), the named
//! frames as fixed links, a payload as the link `sacm_payload`. Loading it gives the same
//! rigid-body dynamics (tested against the model's own RNEA; URDF has no armature, which is
//! left out). URDF has no gravity: the file assumes the
//! standard `(0, 0, -9.81)` m/s^2 the loader gives, and says so in a comment when the model's
//! differs.

use std::fmt::Write;

use nalgebra::Matrix3;
use sacm_core::model::{JointKind, Model, BASE, PARAMS_PER_BODY};

use crate::urdf_export::{inertial_xml, num, Identified};

const BASE_LINK: &str = "sacm_base";

/// Roll, pitch, yaw with `R = Rz(yaw) Ry(pitch) Rx(roll)` (URDF's convention).
fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    if r[(2, 0)].abs() < 1.0 - 1e-12 {
        [
            r[(2, 1)].atan2(r[(2, 2)]),
            pitch,
            r[(1, 0)].atan2(r[(0, 0)]),
        ]
    } else {
        // Gimbal lock: yaw 0, the rest in roll.
        [(-r[(1, 2)]).atan2(r[(1, 1)]), pitch, 0.0]
    }
}

fn origin(x: &sacm_core::spatial::Se3) -> String {
    let r = rpy_of(&x.rot);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        num(x.trans.x),
        num(x.trans.y),
        num(x.trans.z),
        num(r[0]),
        num(r[1]),
        num(r[2])
    )
}

/// The URDF of `model` with `id` written in (bodies' parameters, friction, a payload).
pub fn model_urdf(model: &Model, id: &Identified) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- model '{}' written by sacm (its identified parameters where given) -->",
        model.name()
    );
    let g = model.gravity();
    if (g - nalgebra::Vector3::new(0.0, 0.0, -9.81)).norm() > 0.0 {
        let _ = writeln!(
            out,
            "<!-- the model's gravity is ({}, {}, {}) m/s^2; a URDF loader assumes its own -->",
            g.x, g.y, g.z
        );
    }
    let _ = writeln!(out, "<robot name=\"{}\">", model.name());
    let _ = writeln!(out, "  <link name=\"{BASE_LINK}\"/>");
    let link_of = |b: usize| {
        if b == BASE {
            BASE_LINK.to_string()
        } else {
            model.joints()[b].body.clone()
        }
    };
    for (b, j) in model.joints().iter().enumerate() {
        let params = id
            .bodies
            .iter()
            .find(|(k, _)| *k == b)
            .map(|(_, p)| *p)
            .unwrap_or_else(|| model.inertia(b).parameters());
        let _ = writeln!(
            out,
            "  <link name=\"{}\">\n    {}\n  </link>",
            j.body,
            inertial_xml(&params, "    ")
        );
        let kind = match (j.kind, j.limits.lower, j.limits.upper) {
            (JointKind::Prismatic, _, _) => "prismatic",
            (JointKind::Revolute, Some(_), Some(_)) => "revolute",
            _ => "continuous",
        };
        let (viscous, coulomb) = id.friction.iter().find(|f| f.0 == b).map_or(
            (j.friction.viscous, j.friction.coulomb),
            |f| {
                (
                    f.1.unwrap_or(j.friction.viscous),
                    f.2.unwrap_or(j.friction.coulomb),
                )
            },
        );
        let _ = writeln!(out, "  <joint name=\"{}\" type=\"{kind}\">", j.name);
        let _ = writeln!(out, "    <parent link=\"{}\"/>", link_of(j.parent));
        let _ = writeln!(out, "    <child link=\"{}\"/>", j.body);
        let _ = writeln!(out, "    {}", origin(&j.placement));
        let _ = writeln!(
            out,
            "    <axis xyz=\"{} {} {}\"/>",
            num(j.axis.x),
            num(j.axis.y),
            num(j.axis.z)
        );
        if kind != "continuous" || j.limits.effort.is_some() || j.limits.velocity.is_some() {
            let lim = |v: Option<f64>, d: f64| num(v.unwrap_or(d));
            let (lo, hi) = match kind {
                "continuous" => (String::new(), String::new()),
                _ => (
                    format!(" lower=\"{}\"", lim(j.limits.lower, -1e3)),
                    format!(" upper=\"{}\"", lim(j.limits.upper, 1e3)),
                ),
            };
            let _ = writeln!(
                out,
                "    <limit{lo}{hi} effort=\"{}\" velocity=\"{}\"/>",
                lim(j.limits.effort, 0.0),
                lim(j.limits.velocity, 0.0)
            );
        }
        let _ = writeln!(
            out,
            "    <dynamics damping=\"{}\" friction=\"{}\"/>\n  </joint>",
            num(viscous),
            num(coulomb)
        );
    }
    let names: Vec<&str> = model.joints().iter().map(|j| j.body.as_str()).collect();
    for f in model.frames() {
        if names.contains(&f.name.as_str()) || f.name == BASE_LINK {
            continue;
        }
        let _ = writeln!(
            out,
            "  <link name=\"{}\"/>\n  <joint name=\"{}_fixed\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n  </joint>",
            f.name,
            f.name,
            link_of(f.body),
            f.name,
            origin(&f.placement)
        );
    }
    if let Some((b, p)) = &id.payload {
        let mut q = [0.0; PARAMS_PER_BODY];
        q.copy_from_slice(p);
        let _ = writeln!(
            out,
            "  <link name=\"sacm_payload\">\n    {}\n  </link>\n  <joint name=\"sacm_payload_joint\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"sacm_payload\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n  </joint>",
            inertial_xml(&q, "    "),
            link_of(*b)
        );
    }
    out.push_str("</robot>\n");
    out
}
