//! An identified arm written back as URDF: the source file with each identified body's
//! `<inertial>` and each joint's `<dynamics>` replaced, everything else as it was (byte
//! ranges from the XML parser, so comments, meshes and formatting survive).
//!
//! A body of the model is its moving link plus every link fixed (or locked) to it. The
//! identified parameters are the body's; the moving link gets them less what the fixed links
//! contribute (the given model's body less the link's own `<inertial>`), so loading the
//! written file gives the identified body exactly (to rounding). A payload becomes its own link,
//! `sacm_payload`, fixed to the tip body's link.

use nalgebra::Matrix3;
use sacm_core::model::{Inertia, Model, PARAMS_PER_BODY};
use sacm_core::spatial::rpy;

use crate::LoadError;

/// What to write.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Identified {
    /// `(body index, effective parameters in the body frame)`.
    pub bodies: Vec<(usize, [f64; PARAMS_PER_BODY])>,
    /// `(joint index, viscous N m s/rad, Coulomb N m)`; `None` keeps the file's value.
    pub friction: Vec<(usize, Option<f64>, Option<f64>)>,
    /// A payload on the tip body (its parameters in the tip body's frame).
    pub payload: Option<(usize, [f64; PARAMS_PER_BODY])>,
}

pub(crate) fn num(v: f64) -> String {
    // Shortest round-trip form: reading it back gives the same f64.
    format!("{v:?}")
}

pub(crate) fn inertial_xml(p: &[f64; PARAMS_PER_BODY], indent: &str) -> String {
    let body = Inertia::from_parameters(p);
    let (m, c, i) = (p[0], body.com(), body.inertia_about_com());
    format!(
        "<inertial>\n{indent}  <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n{indent}  <mass value=\"{}\"/>\n{indent}  <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n{indent}</inertial>",
        num(c.x),
        num(c.y),
        num(c.z),
        num(m),
        num(i[(0, 0)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 1)]),
        num(i[(1, 2)]),
        num(i[(2, 2)])
    )
}

fn attr3(n: &roxmltree::Node, name: &str) -> [f64; 3] {
    let mut v = [0.0; 3];
    if let Some(s) = n.attribute(name) {
        for (o, x) in v.iter_mut().zip(s.split_whitespace()) {
            *o = x.parse().unwrap_or(0.0);
        }
    }
    v
}

/// The `<inertial>` of a link element as parameters in the link frame (zero when absent).
fn own_inertial(link: &roxmltree::Node) -> [f64; PARAMS_PER_BODY] {
    let Some(inertial) = link.children().find(|c| c.has_tag_name("inertial")) else {
        return [0.0; PARAMS_PER_BODY];
    };
    let child = |t: &str| inertial.children().find(|c| c.has_tag_name(t));
    let (xyz, r) = child("origin").map_or(([0.0; 3], [0.0; 3]), |o| {
        (attr3(&o, "xyz"), attr3(&o, "rpy"))
    });
    let m = child("mass")
        .and_then(|c| c.attribute("value"))
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let g = |k: &str| {
        child("inertia")
            .and_then(|c| c.attribute(k))
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    let ic = Matrix3::new(
        g("ixx"),
        g("ixy"),
        g("ixz"),
        g("ixy"),
        g("iyy"),
        g("iyz"),
        g("ixz"),
        g("iyz"),
        g("izz"),
    );
    let rot = rpy(r[0], r[1], r[2]);
    Inertia::from_mass_com_inertia(m, nalgebra::Vector3::from(xyz), rot * ic * rot.transpose())
        .parameters()
}

fn indent_of(text: &str, pos: usize) -> String {
    let line = text[..pos].rfind('\n').map_or(0, |k| k + 1);
    text[line..pos]
        .chars()
        .take_while(|c| c.is_whitespace())
        .collect()
}

/// The URDF `text` (the file `model` was loaded from, `path` for messages) with `id` written
/// in.
pub fn identified_urdf(
    text: &str,
    path: &str,
    model: &Model,
    id: &Identified,
) -> Result<String, LoadError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| LoadError::Urdf {
        path: path.into(),
        message: e.to_string(),
    })?;
    let missing = |what: &str, name: &str| LoadError::UnsupportedUrdf {
        path: path.into(),
        message: format!("no {what} named '{name}' (the model was not loaded from this file?)"),
    };
    let find = |tag: &str, name: &str| {
        doc.root_element()
            .children()
            .find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    };
    // (start, end, replacement), applied from the back.
    let mut edits: Vec<(usize, usize, String)> = Vec::new();
    for (b, p) in &id.bodies {
        let name = &model.joints()[*b].body;
        let link = find("link", name).ok_or_else(|| missing("link", name))?;
        let own = own_inertial(&link);
        let given = model.inertia(*b).parameters();
        let mut new = [0.0; PARAMS_PER_BODY];
        for k in 0..PARAMS_PER_BODY {
            new[k] = p[k] - (given[k] - own[k]);
        }
        match link.children().find(|c| c.has_tag_name("inertial")) {
            Some(old) => {
                let r = old.range();
                edits.push((
                    r.start,
                    r.end,
                    inertial_xml(&new, &indent_of(text, r.start)),
                ));
            }
            None => {
                let r = link.range();
                let open = text[r.clone()].find('>').map_or(r.start, |k| r.start + k);
                let ind = indent_of(text, r.start) + "  ";
                if text[..open].ends_with('/') {
                    // <link name="x"/>: open it.
                    edits.push((
                        open - 1,
                        open + 1,
                        format!(
                            ">\n{ind}{}\n{}</link>",
                            inertial_xml(&new, &ind),
                            indent_of(text, r.start)
                        ),
                    ));
                } else {
                    edits.push((
                        open + 1,
                        open + 1,
                        format!("\n{ind}{}", inertial_xml(&new, &ind)),
                    ));
                }
            }
        }
    }
    for (j, viscous, coulomb) in &id.friction {
        let name = &model.joints()[*j].name;
        let joint = find("joint", name).ok_or_else(|| missing("joint", name))?;
        let old = joint.children().find(|c| c.has_tag_name("dynamics"));
        let get = |k: &str| {
            old.and_then(|d| d.attribute(k))
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(0.0)
        };
        let xml = format!(
            "<dynamics damping=\"{}\" friction=\"{}\"/>",
            num(viscous.unwrap_or_else(|| get("damping"))),
            num(coulomb.unwrap_or_else(|| get("friction")))
        );
        match old {
            Some(d) => edits.push((d.range().start, d.range().end, xml)),
            None => {
                let r = joint.range();
                let close = text[r.clone()]
                    .rfind("</joint>")
                    .map(|k| r.start + k)
                    .ok_or_else(|| LoadError::UnsupportedUrdf {
                        path: path.into(),
                        message: format!("joint '{name}' has no closing tag"),
                    })?;
                let ind = indent_of(text, r.start);
                edits.push((close, close, format!("  {xml}\n{ind}")));
            }
        }
    }
    if let Some((b, p)) = &id.payload {
        let parent = &model.joints()[*b].body;
        let close = text
            .rfind("</robot>")
            .ok_or_else(|| LoadError::UnsupportedUrdf {
                path: path.into(),
                message: "no closing </robot>".into(),
            })?;
        edits.push((
            close,
            close,
            format!(
                "  <!-- the payload identified by sacm -->\n  <link name=\"sacm_payload\">\n    {}\n  </link>\n  <joint name=\"sacm_payload_joint\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"sacm_payload\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n",
                inertial_xml(p, "    ")
            ),
        ));
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    let mut out = text.to_string();
    for (s, e, r) in edits {
        out.replace_range(s..e, &r);
    }
    Ok(out)
}
