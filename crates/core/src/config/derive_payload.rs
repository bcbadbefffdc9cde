//! The payload an arm is sized for, and the precision the supervisor asks of an estimate of
//! it (docs/DEFAULTS.md).
//!
//! **Payload scale `m_s`**, kg: the mass the tip can carry with the actuators at half their
//! effort limits. A mass `m` at the tip loads joint `i` with at most `m g l_i`, `l_i` the
//! length of the chain from joint `i` to the tip frame (its lever in the worst pose; zero
//! for a revolute joint at the root whose axis is vertical). With the arm's own gravity at
//! `q0` taken first, `m_s = min_i (tau_max,i / 2 - |g_i(q0)|) / (g l_i)`. An arm whose model
//! gives no effort limit gets its moving mass over its joint count.
//!
//! **Stationarity tolerance:** a fraction `PRECISION` of the payload's full scales
//! (`m_s`, `m_s r_b`, `m_s r_b^2`, with `r_b` the tip body's size, [`super::tip_body_size`]),
//! and for friction the same fraction of the payload's full-scale torque `m_s g R` (`R` the
//! reach, [`Model::reach`](crate::model::Model::reach): a friction estimate as precise, in torque, as the mass): an
//! estimate that still moves more than that over the window is not yet the payload's value.
//!
//! **Payload inertia ratio `rho_i`**: `H_ii(q0)` with the payload scale `m_s` as a point mass
//! at the tip frame over `H_ii(q0)` without it. An adaptive law's model may carry that
//! payload while the plant has dropped it (or not yet picked it up); its feedback acts
//! through the estimated inertia, so the loop the plant sees is `rho_i` times stiffer than
//! the one designed (the servo-bandwidth bound [`adaptive_servo_factor`] of the adaptive
//! laws' default `lambda`).

use super::derive::{gravity_or_standard, inertias_and_gravity, tip_body_size};
use super::GainByUnit;
use crate::dynamics::kinematics::{forward_kinematics, KinematicsWs};
use crate::model::{Inertia, Model, BASE};
use crate::signals::ControlError;

/// The share of each effort limit the payload and the arm's own weight may use together.
const EFFORT_SHARE: f64 = 0.5;
/// The precision asked of a payload estimate, as a fraction of its full scale: 2 % of the
/// mass (the accuracy a payload identification is expected to reach, issue "Any arm").
pub const PRECISION: f64 = 0.02;

/// Per joint, the length of the chain from the joint to the tip frame, m (0 for joints not
/// on the tip's chain).
pub(super) fn levers(model: &Model) -> Vec<f64> {
    let n = model.dof();
    let tip = &model.frames()[model.tip_frame()];
    let mut l = vec![0.0; n];
    let mut len = tip.placement.trans.norm();
    let mut b = tip.body;
    while b != BASE && b < n {
        l[b] = len;
        len += model.joints()[b].placement.trans.norm();
        b = model.joints()[b].parent;
    }
    l
}

/// `m_s`, kg (module doc).
pub fn payload_scale(model: &Model, q0: &[f64]) -> Result<f64, ControlError> {
    let n = model.dof();
    let (_, _, g_arm) = inertias_and_gravity(model, q0)?;
    let g = gravity_or_standard(model);
    let gdir = if model.gravity().norm() > 0.0 {
        model.gravity().normalize()
    } else {
        nalgebra::Vector3::new(0.0, 0.0, -1.0)
    };
    let mut ws = KinematicsWs::new(model);
    forward_kinematics(model, &mut ws, q0)?;
    let levers = levers(model);
    let mut m_s = f64::INFINITY;
    for (i, j) in model.joints().iter().enumerate() {
        let Some(tau) = j.limits.effort else { continue };
        let vertical_root = j.parent == BASE
            && !model.prismatic[i]
            && (ws.body_pose(i).rot * model.axes[i]).cross(&gdir).norm() < 1e-9;
        if levers[i] <= 1e-3 || vertical_root {
            continue;
        }
        let spare = EFFORT_SHARE * tau - g_arm[i].abs();
        m_s = m_s.min(spare.max(0.0) / (g * levers[i]));
    }
    if m_s.is_finite() && m_s > 0.0 {
        return Ok(m_s);
    }
    let moving: f64 = (0..n).map(|i| model.inertia(i).mass).sum();
    Ok(moving / n.max(1) as f64)
}

/// The switch-back stationarity tolerance by unit (module doc).
pub fn default_tolerance(model: &Model, q0: &[f64]) -> Result<GainByUnit, ControlError> {
    let m = PRECISION * payload_scale(model, q0)?;
    let rb = tip_body_size(model);
    Ok(GainByUnit {
        kg: m,
        kg_m: m * rb,
        kg_m2: m * rb * rb,
        friction: Some(m * gravity_or_standard(model) * model.reach()),
    })
}

/// `rho_i`, per joint (module doc): at least 1.
pub fn payload_inertia_ratio(model: &Model, q0: &[f64]) -> Result<Vec<f64>, ControlError> {
    let (bare, _, _) = inertias_and_gravity(model, q0)?;
    let tip = &model.frames()[model.tip_frame()];
    if tip.body == BASE {
        return Ok(vec![1.0; model.dof()]);
    }
    let m_s = payload_scale(model, q0)?;
    let mut loaded = model.clone();
    let own = model.own_inertia(tip.body);
    loaded
        .set_body_inertia(
            tip.body,
            own.add(&Inertia::point_mass(m_s, tip.placement.trans)),
        )
        .map_err(|e| ControlError::Config {
            field: "model".into(),
            value: e.to_string(),
            expected: "a model that can carry its payload scale at the tip frame".into(),
        })?;
    let (heavy, _, _) = inertias_and_gravity(&loaded, q0)?;
    Ok(heavy
        .iter()
        .zip(&bare)
        .map(|(h, b)| (h / b).max(1.0))
        .collect())
}

/// The factor an adaptive law's servo bandwidth takes on a joint whose estimated inertia may
/// be `rho` times the plant's (module doc), so that the loop the plant sees is no faster than
/// the one designed at the sampling bandwidth:
///
/// - Slotine-Li and composite (`tau = H_hat qdd_r - K_D s`, `K_D = 2 lambda H`): the velocity
///   feedback is `(lambda H_hat + K_D) / H = lambda (rho + 2)`, `3 lambda` as designed, so
///   `3 / (rho + 2)`;
/// - the thesis law and Craig-Hsu-Sastry (`tau = H_hat (qdd_d + 2 lambda ed + lambda^2 e)`):
///   `2 lambda rho` against `2 lambda`, so `1 / rho`.
pub fn adaptive_servo_factor(rho: f64, slotine_li_form: bool) -> f64 {
    if slotine_li_form {
        3.0 / (rho + 2.0)
    } else {
        1.0 / rho
    }
}
