//! The terms an adaptive computed-torque step needs at one state, sharing the joint
//! transforms (one `sin_cos` per joint instead of one per joint and algorithm; Pinocchio's
//! `computeAllTerms` idea): `H(q)` (CRBA), `h(q, qd) = C(q, qd) qd + g(q)` (RNEA with zero
//! acceleration) and the joint-torque regressor `Y(q, qd, qdd)` of chosen bodies. Each term
//! equals the standalone algorithm's result exactly (same operations in the same order).

use nalgebra::DMatrix;

use super::crba::{crba_poses, CrbaWs};
use super::lanes::rnea::Xfs;
use super::lanes::xf::JointXf;
use super::regressor::{regressor_poses, RegressorWs};
use super::rnea::{rnea_poses, RneaWs};
use super::{check_body_mask, check_len, DynError};
use crate::model::Model;

/// Workspace of [`all_terms`].
#[derive(Clone, Debug)]
pub struct AllTermsWs {
    pub(crate) poses: Vec<JointXf<f64>>,
    pub crba: CrbaWs,
    pub rnea: RneaWs,
    pub regressor: RegressorWs,
}

impl AllTermsWs {
    pub fn new(model: &Model) -> Self {
        Self {
            poses: vec![JointXf::zero(); model.dof()],
            crba: CrbaWs::new(model),
            rnea: RneaWs::new(model),
            regressor: RegressorWs::new(model),
        }
    }
}

/// Which terms to compute.
pub struct Terms<'a> {
    /// `H(q)` into this matrix.
    pub mass_matrix: Option<&'a mut DMatrix<f64>>,
    /// `C(q, qd) qd + g(q)` into this vector.
    pub nonlinear: Option<&'a mut [f64]>,
    /// `Y(q, qd, qdd)` columns of the bodies with `bodies[i]`, at this `qdd`.
    pub regressor: Option<(&'a [f64], &'a [bool], &'a mut DMatrix<f64>)>,
}

/// Computes the requested terms at `(q, qd)` with the joint transforms computed once.
pub fn all_terms(
    model: &Model,
    ws: &mut AllTermsWs,
    q: &[f64],
    qd: &[f64],
    terms: Terms,
) -> Result<(), DynError> {
    let n = model.dof();
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    if ws.poses.len() != n {
        return Err(DynError::Workspace {
            got: ws.poses.len(),
            expected: n,
        });
    }
    Xfs::At(q).fill(model, &mut ws.poses);
    let poses = Xfs::Given(&ws.poses);
    if let Some(m) = terms.mass_matrix {
        crba_poses(model, &mut ws.crba, poses, m)?;
    }
    if let Some(h) = terms.nonlinear {
        rnea_poses(model, &mut ws.rnea, poses, Some(qd), None, true, h)?;
    }
    if let Some((qdd, bodies, y)) = terms.regressor {
        check_body_mask(model, bodies)?;
        regressor_poses(model, &mut ws.regressor, poses, qd, qdd, Some(bodies), y)?;
    }
    Ok(())
}

/// `C(q, qd) qd + g(q)` at the joint transforms of the last [`all_terms`] call (same `q`),
/// with the model as it is now (e.g. after its parameters changed).
pub fn nonlinear_effects_at_poses(
    model: &Model,
    ws: &mut AllTermsWs,
    qd: &[f64],
    out: &mut [f64],
) -> Result<(), DynError> {
    check_len("qd", qd, model.dof())?;
    rnea_poses(
        model,
        &mut ws.rnea,
        Xfs::Given(&ws.poses),
        Some(qd),
        None,
        true,
        out,
    )
}
