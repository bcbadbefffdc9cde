//! The default of `estimate`: what is unknown depends on the arm.
//!
//! On the thesis arm (and any arm built in code) the unknown is the last body, link and
//! payload together (the thesis's a priori knowledge). On an arm loaded from a URDF (a real
//! robot: the Panda, a UR) the link is known from its description and what changes is what
//! the user attaches: the estimate is the payload on the tip body, `"payload"` (the rigid
//! form: it serves every estimator and law, the point-mass form needs the torque estimator).

use super::EstimateSpec;
use crate::model::{Model, ModelSource};

/// The `estimate` value that stands for the default.
pub const AUTO_ESTIMATE: &str = "auto";

/// Replaces `"auto"` by the default for `model`: `"payload"` on a URDF arm, `"last-body"`
/// otherwise. Any other value is left as it is.
pub fn resolve_estimate(e: &mut EstimateSpec, model: &Model) {
    if *e == EstimateSpec::Named(AUTO_ESTIMATE.into()) {
        let v = match model.source() {
            ModelSource::Urdf => "payload",
            ModelSource::Code => "last-body",
        };
        *e = EstimateSpec::Named(v.into());
    }
}
