//! Recursive Newton-Euler inverse dynamics: `tau = M(q) qdd + C(q, qd) qd + g(q)`.
//!
//! Forward pass (Featherstone 2008, Table 5.1): `v_i = iXp v_p + S_i qd_i`,
//! `a_i = iXp a_p + S_i qdd_i + v_i x S_i qd_i`, with the base accelerating at `-g` so that
//! gravity enters every body. Body wrench `f_i = I_i a_i + v_i x* I_i v_i`. Backward pass:
//! `tau_i = S_i^T f_i`, `f_p += pXi* f_i`. The joint's armature adds `armature_i qdd_i`
//! wherever the acceleration enters (so `M` here is the mass matrix of [`super::crba()`]).

use super::lanes::rnea::{rnea as rnea_lanes, RneaLanes, Xfs};
use super::{check_len, check_ws, generated, DynError};
use crate::model::Model;
use crate::spatial::Motion;

/// Workspace of the Newton-Euler family.
#[derive(Clone, Debug)]
pub struct RneaWs {
    pub(crate) lanes: RneaLanes<f64>,
    /// Body twists, the energy regressor's scratch.
    pub(crate) twists: Vec<Motion>,
}

impl RneaWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            lanes: RneaLanes::new(n),
            twists: vec![Motion::zero(); n],
        }
    }
}

/// What enters the recursion: velocities, accelerations and gravity can each be switched off.
#[inline]
fn rnea_impl(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
    tau: &mut [f64],
) -> Result<(), DynError> {
    check_len("q", q, model.dof())?;
    rnea_poses(model, ws, Xfs::At(q), qd, qdd, gravity, tau)
}

#[inline]
pub(crate) fn rnea_poses(
    model: &Model,
    ws: &mut RneaWs,
    poses: Xfs<f64>,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
    tau: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.lanes.len(), model)?;
    if let Some(qd) = qd {
        check_len("qd", qd, n)?;
    }
    if let Some(qdd) = qdd {
        check_len("qdd", qdd, n)?;
    }
    check_len("tau", tau, n)?;
    rnea_lanes(model, &mut ws.lanes, poses, qd, qdd, gravity, tau);
    Ok(())
}

/// Inverse dynamics `tau = M qdd + C qd + g` (rigid-body terms; friction is separate).
pub fn rnea(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), DynError> {
    if let Some(k) = model.kernel {
        let n = model.dof();
        check_ws(ws.lanes.len(), model)?;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        check_len("qdd", qdd, n)?;
        check_len("tau", tau, n)?;
        generated::inverse_dynamics(k, model, q, qd, qdd, tau);
        return Ok(());
    }
    rnea_impl(model, ws, q, Some(qd), Some(qdd), true, tau)
}

/// Nonlinear effects `C(q, qd) qd + g(q)`.
pub fn nonlinear_effects(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, Some(qd), None, true, out)
}

/// Gravity torque `g(q)`.
pub fn gravity_torque(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, None, None, true, out)
}

/// Velocity-product torque `C(q, qd) qd` (no gravity).
pub fn velocity_torque(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, Some(qd), None, false, out)
}

/// `M(q) qdd` alone (no velocity, no gravity).
pub fn mass_times(
    model: &Model,
    ws: &mut RneaWs,
    q: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    rnea_impl(model, ws, q, None, Some(qdd), false, out)
}
