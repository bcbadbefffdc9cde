//! The default of `estimate`: what is unknown depends on the arm.
//!
//! On the thesis arm (and any arm a host builds in code) the unknown is the last body, link
//! and payload together (the thesis's a priori knowledge). On an arm loaded from a URDF or a
//! published description (a real robot: the Panda, a UR, the PUMA 560 built-in, a DH table)
//! the link is known from its description and what changes is what
//! the user attaches: the estimate is the payload on the tip body, `"payload"` (the rigid
//! form: it serves every estimator and law, the point-mass form needs the torque estimator).

use super::EstimateSpec;
use crate::model::{Model, ModelSource};

/// The `estimate` value that stands for the default.
pub const AUTO_ESTIMATE: &str = "auto";

/// Replaces `"auto"` by the default for `model`: `"payload"` on a URDF arm or a published
/// description (the PUMA 560, a DH table), `"last-body"` otherwise (the thesis arm). Any other value is left as it is.
pub fn resolve_estimate(e: &mut EstimateSpec, model: &Model) {
    if *e == EstimateSpec::Named(AUTO_ESTIMATE.into()) {
        let v = match model.source() {
            ModelSource::Urdf | ModelSource::Published => "payload",
            ModelSource::Code => "last-body",
        };
        *e = EstimateSpec::Named(v.into());
    }
}
