//! The identified payload as reported: the estimate's payload, whether it is physically
//! consistent, its projection when it is not, what the arm identifies, and the exports
//! ([`crate::model::payload_export`]).

use super::consistency::{point_mass_is_consistent, project_point_mass};
use super::{Parameterization, PayloadKind};
use crate::model::payload_export::{export_payload, ExportFrames, PayloadExports};
use crate::model::{Inertia, Model, ModelError};

/// A payload estimate, ready for the summary.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadReport {
    pub kind: PayloadKind,
    /// The tip body's name.
    pub body: String,
    /// The estimate's payload (dependent columns zero; a point mass with its inertia), tip
    /// body frame, about its origin.
    pub estimate: Inertia,
    /// `estimate` is physically consistent.
    pub consistent: bool,
    /// The payload reported and exported: `estimate`, or its projection when it is not
    /// consistent.
    pub reported: Inertia,
    /// Payload parameters (`m`, `mc_x`, ...) the arm identifies, and those it does not
    /// (reported as zero).
    pub identifiable: Vec<&'static str>,
    pub not_identifiable: Vec<&'static str>,
    pub exports: PayloadExports,
}

impl PayloadKind {
    /// The `estimate` value that selects it.
    pub fn name(self) -> &'static str {
        match self {
            PayloadKind::Rigid => "payload",
            PayloadKind::PointMass => "payload-point-mass",
        }
    }
}

/// The report of estimate `theta` of parameterization `par` (built on `model`'s structure),
/// with the exports in `frames` (default [`ExportFrames::defaults`]). `None` when `par` does
/// not estimate a payload; an error when `theta` is too short or a frame is not on the tip
/// body.
pub fn payload_report(
    par: &Parameterization,
    model: &Model,
    theta: &[f64],
    frames: Option<&ExportFrames>,
) -> Result<Option<PayloadReport>, ModelError> {
    let Some(pl) = par.payload() else {
        return Ok(None);
    };
    if theta.len() < par.rigid_count() {
        return Err(ModelError::Length {
            what: "payload estimate".into(),
            got: theta.len(),
            expected: par.rigid_count(),
        });
    }
    if pl.body >= model.dof() {
        return Err(ModelError::InvalidValue {
            field: "payload body".into(),
            value: pl.body.to_string(),
            expected: format!("< {} (a body of '{}')", model.dof(), model.name()),
        });
    }
    let p = pl.parameters(par, theta);
    let estimate = Inertia::from_parameters(&p);
    let (consistent, reported) = match pl.kind {
        PayloadKind::Rigid => {
            let mut q = p;
            let acted = pl.projection.project(&mut q);
            (!acted, Inertia::from_parameters(&q))
        }
        PayloadKind::PointMass => {
            let mut q = [p[0], p[1], p[2], p[3]];
            let consistent = point_mass_is_consistent(&q);
            project_point_mass(&mut q);
            let mut full = [0.0; crate::model::PARAMS_PER_BODY];
            full[..4].copy_from_slice(&q);
            let d = super::consistency::point_mass_second_moment(q[0], [q[1], q[2], q[3]]);
            full[4..].copy_from_slice(&d);
            (consistent, Inertia::from_parameters(&full))
        }
    };
    let defaults = ExportFrames::defaults(model, pl.body);
    let exports = export_payload(model, pl.body, &reported, frames.unwrap_or(&defaults))?;
    let (identifiable, not_identifiable) = pl.identifiable(par);
    Ok(Some(PayloadReport {
        kind: pl.kind,
        body: model.joints()[pl.body].body.clone(),
        estimate,
        consistent,
        reported,
        identifiable,
        not_identifiable,
        exports,
    }))
}
