//! Built-in models by name: the thesis arm (Table 4.1, Figure 4.3, parameter sets 4.79, 4.81
//! and 5.40 of ERRATA) and the PUMA 560 (Corke & Armstrong-Helouvry 1994, as in the Robotics
//! Toolbox `mdl_puma560`).

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix3, Vector3};

use super::dh::{model_from_dh, model_from_dh_with, DhConvention, DhLink};
use super::{Friction, JointLimits, Model, ModelBuilder, ModelError};
use crate::spatial::Se3;

/// Standard gravity used by the built-ins, m/s^2.
pub const G: f64 = 9.81;

/// The thesis arm's point-mass parameters (Figure 4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThesisArmParams {
    pub m2: f64,
    pub m3: f64,
    pub a2: f64,
    pub a3: f64,
    pub e2: f64,
    pub e3: f64,
}

/// Parameter set of Eq. 4.79 (Chapter 4).
pub const SET_4_79: ThesisArmParams = ThesisArmParams {
    m2: 10.0,
    m3: 5.0,
    a2: 1.0,
    a3: 0.6,
    e2: 0.6,
    e3: 0.25,
};
/// Parameter set of Eq. 4.81 (the second arm of Section 4.6.5).
pub const SET_4_81: ThesisArmParams = ThesisArmParams {
    m2: 20.0,
    m3: 15.0,
    a2: 1.5,
    a3: 1.0,
    e2: 0.7,
    e3: 0.4,
};
/// Parameter set of Eq. 5.40 (Chapter 5).
pub const SET_5_40: ThesisArmParams = ThesisArmParams {
    m2: 10.0,
    m3: 15.0,
    a2: 1.0,
    a3: 0.6,
    e2: 0.6,
    e3: 0.25,
};

/// Names accepted by [`builtin`], with one line each.
pub const BUILTINS: [(&str, &str); 6] = [
    ("thesis-arm", "the thesis's 3-dof test arm, point masses, parameter set 4.79 (alias of thesis-arm-4.79)"),
    ("thesis-arm-4.79", "thesis arm, set 4.79: m2 10 kg, m3 5 kg, a2 1.0 m, a3 0.6 m, e2 0.6 m, e3 0.25 m"),
    ("thesis-arm-4.81", "thesis arm, set 4.81: m2 20 kg, m3 15 kg, a2 1.5 m, a3 1.0 m, e2 0.7 m, e3 0.4 m"),
    ("thesis-arm-5.40", "thesis arm, set 5.40: m2 10 kg, m3 15 kg, a2 1.0 m, a3 0.6 m, e2 0.6 m, e3 0.25 m"),
    ("puma560", "PUMA 560, standard DH, Corke & Armstrong-Helouvry 1994 link parameters, motor armature Jm G^2, joint-side friction"),
    ("puma560-rigid", "the PUMA 560 without motor armature (rigid links and friction only)"),
];

/// A built-in model by name.
pub fn builtin(name: &str) -> Result<Model, ModelError> {
    match name {
        "thesis-arm" | "thesis-arm-4.79" => thesis_arm(name, &SET_4_79),
        "thesis-arm-4.81" => thesis_arm(name, &SET_4_81),
        "thesis-arm-5.40" => thesis_arm(name, &SET_5_40),
        "puma560" | "puma-560" => puma560(),
        "puma560-rigid" => puma560_rigid(),
        _ => Err(ModelError::Unknown {
            what: "built-in model",
            name: name.into(),
            known: BUILTINS.iter().map(|b| b.0).collect::<Vec<_>>().join(", "),
        }),
    }
}

/// The thesis arm: DH table 4.1 (standard convention), link 1 massless, link 2 a point mass
/// `m2` at `e2` from joint 2, link 3 (with its payload) a point mass `m3` at `e3` from joint 3,
/// tip at `a3` from joint 3. Gravity along -z. Body frames are the joint frames, so link 3's
/// point mass sits at `(e3, 0, 0)` in body 3 (ERRATA: `P5 = m e cos(delta)`).
pub fn thesis_arm(name: &str, p: &ThesisArmParams) -> Result<Model, ModelError> {
    let z = Matrix3::zeros();
    let links = [
        DhLink::revolute("joint1", 0.0, 0.0, 0.0, FRAC_PI_2),
        DhLink::revolute("joint2", 0.0, 0.0, p.a2, 0.0).with_dynamics(
            p.m2,
            Vector3::new(p.e2 - p.a2, 0.0, 0.0),
            z,
        ),
        DhLink::revolute("joint3", 0.0, 0.0, p.a3, 0.0).with_dynamics(
            p.m3,
            Vector3::new(p.e3 - p.a3, 0.0, 0.0),
            z,
        ),
    ];
    model_from_dh(
        name,
        DhConvention::Standard,
        &links,
        Se3::identity(),
        Se3::identity(),
        Vector3::new(0.0, 0.0, -G),
    )
}

/// PUMA 560 (Robotics Toolbox `mdl_puma560`: standard DH, Corke & Armstrong-Helouvry 1994).
/// Link masses, centres of mass and inertias verbatim as published. Two of them are not
/// physically consistent (link 1: only `I_yy = 0.35`; link 3: `0.066 + 0.0125 < 0.086`), so
/// the model is built with [`ModelBuilder::allow_triangle_violations`] and lists both in
/// [`Model::warnings`]. Everything is moved to the joint side: the motors' armature
/// `Jm G^2` (Jm = 200e-6 kg m^2 for joints 1-3, 33e-6 for 4-6, as the Toolbox's `rne`
/// includes it: 0.78, 2.33, 0.58, 0.19, 0.17, 0.19 kg m^2; without it the wrist's `M_ii` are
/// about 0.002 kg m^2), viscous friction `B G^2`, Coulomb friction the mean of `|Tc+|, |Tc-|`
/// times `|G|`. [`puma560_rigid`] is the same arm without the armature.
pub fn puma560() -> Result<Model, ModelError> {
    puma560_with("puma560", true)
}

/// [`puma560`] without the motors' armature: the rigid links alone (as Pinocchio or a URDF
/// would describe them).
pub fn puma560_rigid() -> Result<Model, ModelError> {
    puma560_with("puma560-rigid", false)
}

fn puma560_with(name: &str, armature: bool) -> Result<Model, ModelError> {
    let deg = std::f64::consts::PI / 180.0;
    // d, a, alpha, m, r, (Ixx, Iyy, Izz), G, B, Tc+, Tc-, qlim (deg)
    #[allow(clippy::type_complexity)]
    #[rustfmt::skip]
    let rows: [(f64, f64, f64, f64, [f64; 3], [f64; 3], f64, f64, f64, f64, [f64; 2], f64); 6] = [
        (0.0, 0.0, FRAC_PI_2, 0.0, [0.0, 0.0, 0.0], [0.0, 0.35, 0.0], -62.6111, 1.48e-3, 0.395, -0.435, [-160.0, 160.0], 200e-6),
        (0.0, 0.4318, 0.0, 17.4, [-0.3638, 0.006, 0.2275], [0.13, 0.524, 0.539], 107.815, 0.817e-3, 0.126, -0.071, [-45.0, 225.0], 200e-6),
        (0.15005, 0.0203, -FRAC_PI_2, 4.8, [-0.0203, -0.0141, 0.070], [0.066, 0.086, 0.0125], -53.7063, 1.38e-3, 0.132, -0.105, [-225.0, 45.0], 200e-6),
        (0.4318, 0.0, FRAC_PI_2, 0.82, [0.0, 0.019, 0.0], [1.8e-3, 1.3e-3, 1.8e-3], 76.0364, 71.2e-6, 11.2e-3, -16.9e-3, [-110.0, 170.0], 33e-6),
        (0.0, 0.0, -FRAC_PI_2, 0.34, [0.0, 0.0, 0.0], [0.3e-3, 0.4e-3, 0.3e-3], 71.923, 82.6e-6, 9.26e-3, -14.5e-3, [-100.0, 100.0], 33e-6),
        (0.0, 0.0, 0.0, 0.09, [0.0, 0.0, 0.032], [0.15e-3, 0.15e-3, 0.04e-3], 76.686, 36.7e-6, 3.96e-3, -10.5e-3, [-266.0, 266.0], 33e-6),
    ];
    let links: Vec<DhLink> = rows
        .iter()
        .enumerate()
        .map(|(i, &(d, a, alpha, m, r, ii, g, b, tcp, tcn, ql, jm))| {
            let mut l = DhLink::revolute(&format!("joint{}", i + 1), 0.0, d, a, alpha)
                .with_dynamics(
                    m,
                    Vector3::from(r),
                    Matrix3::from_diagonal(&Vector3::from(ii)),
                );
            l.limits = JointLimits {
                lower: Some(ql[0] * deg),
                upper: Some(ql[1] * deg),
                velocity: None,
                effort: None,
            };
            l.friction = Friction {
                viscous: b * g * g,
                coulomb: 0.5 * (tcp.abs() + tcn.abs()) * g.abs(),
            };
            if armature {
                l.armature = jm * g * g;
            }
            l
        })
        .collect();
    let b = ModelBuilder::new(name)
        .gravity(Vector3::new(0.0, 0.0, -G))
        .allow_triangle_violations(true);
    Ok(model_from_dh_with(
        b,
        DhConvention::Standard,
        &links,
        Se3::identity(),
        Se3::identity(),
    )?
    .with_source(super::ModelSource::Published))
}
