//! Articulated-body algorithm: forward dynamics `qdd = M^-1 (tau - C qd - g)` in O(n).
//!
//! Featherstone 2008, Table 7.1. Pass 1: velocities `v_i`, bias accelerations
//! `c_i = v_i x S_i qd_i`, articulated inertias `IA_i = I_i` and bias forces
//! `pA_i = v_i x* I_i v_i`. Pass 2 (leaves first): `U = IA S`, `D = S^T U`,
//! `u = tau - S^T pA`, `Ia = IA - U U^T / D` (`D` includes the joint's armature), `pa = pA + Ia c + U u / D`, added to the parent
//! through `pXi* Ia iXp`. Pass 3: `a_i = iXp a_p + c_i`, `qdd_i = (u - U^T a_i) / D`,
//! `a_i += S qdd_i`, with the base accelerating at `-g`.

use super::lanes::aba::{aba as aba_lanes, AbaLanes};
use super::{check_len, check_ws, generated, DynError};
use crate::model::Model;

/// Workspace of the articulated-body family.
#[derive(Clone, Debug)]
pub struct AbaWs {
    pub(crate) lanes: AbaLanes<f64>,
}

impl AbaWs {
    pub fn new(model: &Model) -> Self {
        Self {
            lanes: AbaLanes::new(model.dof()),
        }
    }
}

/// Forward dynamics: joint accelerations `qdd` produced by torques `tau` at `(q, qd)`. Runs
/// the generated kernel of the model's structure when it has one
/// ([`Model::generated_kernel`]).
pub fn aba(
    model: &Model,
    ws: &mut AbaWs,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.lanes.len(), model)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("tau", tau, n)?;
    check_len("qdd", qdd, n)?;
    if let Some(k) = model.kernel {
        return generated::forward_dynamics(k, model, q, qd, tau, qdd).map_err(|(joint, value)| {
            DynError::Singular {
                what: "forward dynamics",
                joint: model.joints()[joint].name.clone(),
                value,
            }
        });
    }
    aba_lanes(model, &mut ws.lanes, q, qd, tau, qdd).map_err(|(joint, _, value)| {
        DynError::Singular {
            what: "forward dynamics",
            joint: model.joints()[joint].name.clone(),
            value,
        }
    })
}
