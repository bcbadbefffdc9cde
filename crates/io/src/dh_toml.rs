//! DH tables in TOML.
//!
//! ```toml
//! name = "puma560"
//! convention = "standard"          # or "modified" (Craig)
//! gravity = [0.0, 0.0, -9.81]      # optional, m/s^2
//! base = { xyz = [0, 0, 0], rpy = [0, 0, 0] }   # optional pose of frame 0 in the world
//! tool = { xyz = [0, 0, 0], rpy = [0, 0, 0] }   # optional tip pose in the last DH frame
//! allow_triangle_violations = false # optional: accept published, inconsistent inertias
//!
//! [[link]]
//! name = "joint1"                  # optional, default joint<i>
//! type = "revolute"                # or "prismatic"
//! dh = [0.0, 0.0, 0.0, 1.5707963267948966]   # theta, d, a, alpha (rad, m)
//! mass = 0.0                       # kg
//! com = [0.0, 0.0, 0.0]            # centre of mass in the DH link frame, m
//! inertia = [0.0, 0.35, 0.0, 0.0, 0.0, 0.0]  # about the com: Ixx Iyy Izz Ixy Iyz Ixz
//! limits = [-2.79, 2.79]           # optional
//! viscous = 0.0                    # optional, joint-side
//! coulomb = 0.0                    # optional, joint-side
//! armature = 0.0                   # optional: reflected rotor inertia Jm G^2, kg m^2
//! ```
//! Unknown keys are rejected; `theta` of a revolute row and `d` of a prismatic row are offsets
//! added to the joint variable.

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use sacm_core::model::dh::{model_from_dh_with, DhConvention, DhLink};
use sacm_core::model::{Friction, JointKind, JointLimits, Model, ModelBuilder};
use sacm_core::spatial::{rpy, Se3};

use crate::LoadError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DhFile {
    name: Option<String>,
    convention: String,
    gravity: Option<Vec<f64>>,
    base: Option<PoseToml>,
    tool: Option<PoseToml>,
    #[serde(default)]
    allow_triangle_violations: bool,
    link: Vec<LinkToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseToml {
    #[serde(default)]
    xyz: Vec<f64>,
    #[serde(default)]
    rpy: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkToml {
    name: Option<String>,
    #[serde(rename = "type", default = "revolute")]
    kind: String,
    dh: Vec<f64>,
    #[serde(default)]
    mass: f64,
    #[serde(default)]
    com: Option<Vec<f64>>,
    #[serde(default)]
    inertia: Option<Vec<f64>>,
    limits: Option<Vec<f64>>,
    #[serde(default)]
    viscous: f64,
    #[serde(default)]
    coulomb: f64,
    #[serde(default)]
    armature: f64,
}

fn revolute() -> String {
    "revolute".into()
}

fn fixed<const N: usize>(field: String, v: &[f64], what: &str) -> Result<[f64; N], LoadError> {
    if v.len() != N {
        return Err(LoadError::Field {
            field,
            value: format!("{v:?} ({} numbers)", v.len()),
            expected: format!("{N} numbers: {what}"),
        });
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(LoadError::Field {
            field,
            value: x.to_string(),
            expected: "finite numbers".into(),
        });
    }
    let mut out = [0.0; N];
    out.copy_from_slice(v);
    Ok(out)
}

fn pose(field: &str, p: &Option<PoseToml>) -> Result<Se3, LoadError> {
    let Some(p) = p else {
        return Ok(Se3::identity());
    };
    let xyz = if p.xyz.is_empty() {
        [0.0; 3]
    } else {
        fixed::<3>(format!("{field}.xyz"), &p.xyz, "x, y, z (m)")?
    };
    let r = if p.rpy.is_empty() {
        [0.0; 3]
    } else {
        fixed::<3>(format!("{field}.rpy"), &p.rpy, "roll, pitch, yaw (rad)")?
    };
    Ok(Se3::new(rpy(r[0], r[1], r[2]), Vector3::from(xyz)))
}

/// Loads a DH table from a TOML file.
pub fn load_dh_file(path: &str) -> Result<Model, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
        path: path.into(),
        source: e,
    })?;
    load_dh_str(&text, path)
}

/// Parses DH TOML text; `path` names it in messages.
pub fn load_dh_str(text: &str, path: &str) -> Result<Model, LoadError> {
    dh_model(text, path).map_err(|e| e.in_file(path))
}

fn dh_model(text: &str, path: &str) -> Result<Model, LoadError> {
    let file: DhFile = toml::from_str(text).map_err(|e| LoadError::Toml {
        path: path.into(),
        message: e.to_string(),
    })?;
    let convention = match file.convention.as_str() {
        "standard" => DhConvention::Standard,
        "modified" => DhConvention::Modified,
        other => {
            return Err(LoadError::Field {
                field: "convention".into(),
                value: format!("'{other}'"),
                expected: "'standard' or 'modified'".into(),
            })
        }
    };
    let gravity = match &file.gravity {
        Some(g) => Vector3::from(fixed::<3>("gravity".into(), g, "gx, gy, gz (m/s^2)")?),
        None => Vector3::new(0.0, 0.0, -9.81),
    };
    let mut links = Vec::with_capacity(file.link.len());
    for (i, l) in file.link.iter().enumerate() {
        let f = |k: &str| format!("link[{i}].{k}");
        let kind = match l.kind.as_str() {
            "revolute" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                return Err(LoadError::Field {
                    field: f("type"),
                    value: format!("'{other}'"),
                    expected: "'revolute' or 'prismatic'".into(),
                })
            }
        };
        let [theta, d, a, alpha] = fixed::<4>(f("dh"), &l.dh, "theta, d, a, alpha")?;
        let com = match &l.com {
            Some(c) => Vector3::from(fixed::<3>(f("com"), c, "x, y, z in the DH link frame (m)")?),
            None => Vector3::zeros(),
        };
        let ii = match &l.inertia {
            Some(v) => fixed::<6>(
                f("inertia"),
                v,
                "Ixx, Iyy, Izz, Ixy, Iyz, Ixz about the centre of mass (kg m^2)",
            )?,
            None => [0.0; 6],
        };
        let inertia = Matrix3::new(
            ii[0], ii[3], ii[5], ii[3], ii[1], ii[4], ii[5], ii[4], ii[2],
        );
        if !(l.mass.is_finite() && l.mass >= 0.0) {
            return Err(LoadError::Field {
                field: f("mass"),
                value: l.mass.to_string(),
                expected: "a finite mass >= 0 (kg)".into(),
            });
        }
        for (k, v) in [
            ("viscous", l.viscous),
            ("coulomb", l.coulomb),
            ("armature", l.armature),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(LoadError::Field {
                    field: f(k),
                    value: v.to_string(),
                    expected: "a finite number >= 0".into(),
                });
            }
        }
        let limits = match &l.limits {
            Some(v) => {
                let [lo, hi] = fixed::<2>(f("limits"), v, "lower, upper")?;
                if lo > hi {
                    return Err(LoadError::Field {
                        field: f("limits"),
                        value: format!("{v:?}"),
                        expected: "lower <= upper".into(),
                    });
                }
                JointLimits {
                    lower: Some(lo),
                    upper: Some(hi),
                    ..Default::default()
                }
            }
            None => JointLimits::default(),
        };
        links.push(DhLink {
            name: l.name.clone().unwrap_or_else(|| format!("joint{}", i + 1)),
            kind,
            theta,
            d,
            a,
            alpha,
            mass: l.mass,
            com,
            inertia,
            limits,
            friction: Friction {
                viscous: l.viscous,
                coulomb: l.coulomb,
            },
            armature: l.armature,
        });
    }
    let name = file.name.clone().unwrap_or_else(|| {
        std::path::Path::new(path)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "dh".into())
    });
    let builder = ModelBuilder::new(&name)
        .gravity(gravity)
        .allow_triangle_violations(file.allow_triangle_violations);
    model_from_dh_with(
        builder,
        convention,
        &links,
        pose("base", &file.base)?,
        pose("tool", &file.tool)?,
    )
    .map(|m| m.with_source(sacm_core::model::ModelSource::Published))
    .map_err(|e| LoadError::InModel {
        path: path.into(),
        source: e,
    })
}
