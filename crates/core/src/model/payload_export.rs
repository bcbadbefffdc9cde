//! An identified payload in the forms users paste into their robot.
//!
//! The estimate lives in the tip body's frame `B` (about its origin). Each consumer wants it
//! in a frame `F` of its own on the same body, whose pose in `B` is `X_BF = (R, p)` (a point
//! `x_F` of `F` is `R x_F + p` in `B`): the centre of mass is `c_F = R^T (c_B - p)` and the
//! inertia about the centre of mass `I_F = R^T I_B R` (the same body, turned).
//!
//! - libfranka `Robot::setLoad(load_mass, F_x_Cload, load_inertia)`: `F_x_Cload` the centre
//!   of mass in the flange frame, `load_inertia` the 3 x 3 inertia about the centre of mass in
//!   flange axes, column-major. The flange is `panda_link8` of the Panda's URDF (0.107 m along
//!   `z` of `panda_link7`), libfranka's `F` frame; default frame: `panda_link8` when the
//!   model has it on the tip body, else the tip frame.
//! - UR `set_payload(m, cog)`: `cog` in the tool flange frame, m; the tool flange is `tool0`
//!   of the UR URDFs (`ee_link` is turned by 90 degrees against it, the wrong frame); the
//!   inertia for `set_target_payload(m, cog, inertia)` as `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`
//!   about the centre of mass in the same axes. Default frame: `tool0` when the model has it
//!   on the tip body, else the tip frame.
//! - URDF `<inertial>`: `<origin xyz>` the centre of mass, `rpy="0 0 0"` (inertia axes =
//!   the link's), `<mass>`, `<inertia>` about the centre of mass, in the frame of the link it
//!   is pasted into. Default: the tip frame. Numbers are printed with Rust's shortest
//!   round-trip form, so reading the block back gives the same `f64`s.

use nalgebra::{Matrix3, Vector3};

use super::{Inertia, Model, ModelError};
use crate::spatial::Se3;

/// Mass, centre of mass and inertia about it, in one frame's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadInFrame {
    /// kg.
    pub mass: f64,
    /// m.
    pub com: Vector3<f64>,
    /// kg m^2, about the centre of mass.
    pub inertia_com: Matrix3<f64>,
}

impl PayloadInFrame {
    /// `inertia` (about the body origin, body frame) in the body frame.
    pub fn from_inertia(inertia: &Inertia) -> Self {
        Self {
            mass: inertia.mass,
            com: inertia.com(),
            inertia_com: inertia.inertia_about_com(),
        }
    }

    /// The same payload in frame `F` of the same body, `x_bf` its pose in this frame.
    pub fn in_frame(&self, x_bf: &Se3) -> Self {
        let rt = x_bf.rot.transpose();
        let i = rt * self.inertia_com * x_bf.rot;
        Self {
            mass: self.mass,
            com: rt * (self.com - x_bf.trans),
            inertia_com: 0.5 * (i + i.transpose()),
        }
    }

    /// The inertia about the frame origin (the model's form).
    pub fn to_inertia(&self) -> Inertia {
        Inertia::from_mass_com_inertia(self.mass, self.com, self.inertia_com)
    }
}

/// libfranka `setLoad` arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrankaLoad {
    pub load_mass: f64,
    /// Centre of mass in the flange frame, m.
    pub f_x_cload: [f64; 3],
    /// Inertia about the centre of mass in flange axes, column-major, kg m^2.
    pub load_inertia: [f64; 9],
}

/// URScript `set_payload(m, cog)` (and `set_target_payload(m, cog, inertia)`) arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrPayload {
    pub mass: f64,
    /// Centre of gravity in the tool flange frame, m.
    pub cog: [f64; 3],
    /// `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` about the centre of gravity, tool flange axes, kg m^2.
    pub inertia: [f64; 6],
}

/// The frames (indices into [`Model::frames`]) each export is expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExportFrames {
    pub franka: usize,
    pub ur: usize,
    pub urdf: usize,
}

/// The flange frames of the consumers' URDFs.
pub const FRANKA_FLANGE: &str = "panda_link8";
pub const UR_TOOL_FLANGE: &str = "tool0";

impl ExportFrames {
    /// The defaults (module doc): `panda_link8` for libfranka, `tool0` for UR, when the model
    /// has them on `body`; the tip frame otherwise and for the URDF block.
    pub fn defaults(model: &Model, body: usize) -> Self {
        let tip = model.tip_frame();
        let on_body = |name: &str| {
            model
                .frame_index(name)
                .ok()
                .filter(|&f| model.frames()[f].body == body)
                .unwrap_or(tip)
        };
        Self {
            franka: on_body(FRANKA_FLANGE),
            ur: on_body(UR_TOOL_FLANGE),
            urdf: tip,
        }
    }

    /// Frames by name (`None`: the default); each must be a frame on `body`.
    pub fn named(
        model: &Model,
        body: usize,
        franka: Option<&str>,
        ur: Option<&str>,
        urdf: Option<&str>,
    ) -> Result<Self, ModelError> {
        let d = Self::defaults(model, body);
        let pick = |field: &str, name: Option<&str>, default: usize| match name {
            None => Ok(default),
            Some(n) => frame_on_body(model, body, field, n),
        };
        Ok(Self {
            franka: pick("payload export frame (franka)", franka, d.franka)?,
            ur: pick("payload export frame (ur)", ur, d.ur)?,
            urdf: pick("payload export frame (urdf)", urdf, d.urdf)?,
        })
    }
}

/// The index of frame `name`, which must be on `body` (its pose there does not move).
pub fn frame_on_body(
    model: &Model,
    body: usize,
    field: &str,
    name: &str,
) -> Result<usize, ModelError> {
    let on: Vec<&str> = model
        .frames()
        .iter()
        .filter(|f| f.body == body)
        .map(|f| f.name.as_str())
        .collect();
    let expected = || {
        format!(
            "a frame on the tip body '{}': {}",
            model.joints().get(body).map_or("?", |j| j.body.as_str()),
            on.join(", ")
        )
    };
    let f = model
        .frame_index(name)
        .map_err(|_| ModelError::InvalidValue {
            field: field.into(),
            value: format!("'{name}'"),
            expected: expected(),
        })?;
    if model.frames()[f].body != body {
        return Err(ModelError::InvalidValue {
            field: field.into(),
            value: format!("'{name}'"),
            expected: expected(),
        });
    }
    Ok(f)
}

/// Everything the report gives of a payload.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadExports {
    /// In the model's tip frame.
    pub tip: PayloadInFrame,
    pub tip_frame: String,
    pub franka: FrankaLoad,
    pub franka_frame: String,
    pub ur: UrPayload,
    pub ur_frame: String,
    /// The `<inertial>` block.
    pub urdf: String,
    pub urdf_frame: String,
}

/// The payload `inertia` on `body` (its frame, about its origin) in the frames `frames`.
pub fn export_payload(
    model: &Model,
    body: usize,
    inertia: &Inertia,
    frames: &ExportFrames,
) -> Result<PayloadExports, ModelError> {
    let in_b = PayloadInFrame::from_inertia(inertia);
    let at = |f: usize, what: &str| -> Result<(PayloadInFrame, String), ModelError> {
        let frame = model
            .frames()
            .get(f)
            .ok_or_else(|| ModelError::InvalidValue {
                field: format!("payload export frame ({what})"),
                value: f.to_string(),
                expected: format!("< {} (a frame index)", model.frames().len()),
            })?;
        let idx = frame_on_body(
            model,
            body,
            &format!("payload export frame ({what})"),
            &frame.name,
        )?;
        Ok((
            in_b.in_frame(&model.frames()[idx].placement),
            frame.name.clone(),
        ))
    };
    let (tip, tip_frame) = at(model.tip_frame(), "tip")?;
    let (fr, franka_frame) = at(frames.franka, "franka")?;
    let (ur, ur_frame) = at(frames.ur, "ur")?;
    let (ud, urdf_frame) = at(frames.urdf, "urdf")?;
    Ok(PayloadExports {
        tip,
        tip_frame,
        franka: franka_load(&fr),
        franka_frame,
        ur: ur_payload(&ur),
        ur_frame,
        urdf: urdf_inertial(&ud, &urdf_frame),
        urdf_frame,
    })
}

/// libfranka's arguments from the payload in the flange frame.
pub fn franka_load(p: &PayloadInFrame) -> FrankaLoad {
    let mut load_inertia = [0.0; 9];
    // Column-major: column c, row r at 3 c + r.
    for c in 0..3 {
        for r in 0..3 {
            load_inertia[3 * c + r] = p.inertia_com[(r, c)];
        }
    }
    FrankaLoad {
        load_mass: p.mass,
        f_x_cload: [p.com.x, p.com.y, p.com.z],
        load_inertia,
    }
}

/// UR's arguments from the payload in the tool flange frame.
pub fn ur_payload(p: &PayloadInFrame) -> UrPayload {
    let i = &p.inertia_com;
    UrPayload {
        mass: p.mass,
        cog: [p.com.x, p.com.y, p.com.z],
        inertia: [
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)],
        ],
    }
}

/// The URDF `<inertial>` block of the payload in the frame of link `link`.
pub fn urdf_inertial(p: &PayloadInFrame, link: &str) -> String {
    let i = &p.inertia_com;
    format!(
        "<!-- payload identified by sacm, in the frame of link '{link}' -->\n<inertial>\n  <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n  <mass value=\"{}\"/>\n  <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n</inertial>\n",
        p.com.x,
        p.com.y,
        p.com.z,
        p.mass,
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)]
    )
}
