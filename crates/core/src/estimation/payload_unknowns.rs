//! The payload on the tip body as the estimated object (`estimate = "payload"` and
//! `"payload-point-mass"`).
//!
//! The tip body is the body of the model's tip frame. Its effective parameters are its own a
//! priori inertia plus the payload, `pi_tip = pi_own + pi_payload`, so the joint torque is
//! `Y pi = Y_known pi_known + Y_tip pi_own + Y_tip pi_payload`: the tip body's own
//! parameters join the known part (the offset) and the payload's columns are the unknowns.
//! The estimate is the payload itself, not link plus payload; the a priori estimate is no
//! payload.
//!
//! - Rigid payload: the 10 parameters (m, m c, I about the tip body's origin), in the tip
//!   body's frame.
//! - Point mass: m and m c (4). Its inertia about the tip body origin, `m [c]x^T [c]x =
//!   (|h|^2 1 - h h^T) / m`, is not linear in `(m, h)`, so it is no regressor column: it is
//!   derived from the estimate. Where the estimate becomes a model (`apply`: the adaptive
//!   computed-torque laws, the switch-back criterion) the model carries it; in the
//!   regressions it is a known term at the current estimate (the torque estimator's filtered
//!   rows, [`super::TorqueLs`]; the Slotine-Li and composite regressors,
//!   [`Parameterization::add_derived_known`]), exact at the fixed point `theta = truth`.
//!   Leaving it out biases the estimate: on the Panda with 1.5 kg at 0.17 m the centre of
//!   mass came out 1.9 cm short; with it, 0.03 mm. The energy estimator has no such term and
//!   refuses the point-mass form.
//!
//! Identifiability: the payload's columns go through the same pivoted QR as every other
//! estimate ([`super::Parameterization`]), with the rest of the arm known. Wherever the tip
//! body moves in space (the thesis arm, the PUMA 560, the Panda, the UR5) all 10 are
//! independent. On a planar arm (every axis along z) only `m`, `mc_x`, `mc_y` and `I_zz` act:
//! the independent columns carry what the arm sees (combinations in general,
//! [`Parameterization::combination`]), the dependent ones are zero in the representative the
//! model and the report use ("a priori zero"), and [`PayloadUnknowns::identifiable`] names
//! both lists (the summary's `identifiable`, `not_identifiable`).
//!
//! Physical consistency ([`super::consistency`]) is imposed where the estimate leaves the
//! estimator, not inside it: when an adaptive law takes the estimator's estimate over
//! ([`Parameterization::project_payload`], counted in `ControllerCounters::
//! consistency_projections`; only when every payload column is independent, so `theta` holds
//! the payload itself), and on the reported payload ([`super::payload_report`]). Projecting the
//! least-squares state in every step, in a metric other than the gain's own, fights the
//! update: clipping the scaled pseudo-inertia (`L` = the link's radius of gyration) on the
//! Panda with a 1.5 kg point mass (a payload on the boundary of the set, J of
//! rank one) it drove the estimate to 21.6 kg, while the unconstrained estimate converged to
//! 1.5000 kg (the identification test).

use super::consistency::{point_mass_second_moment, ConsistencyProjection};
use super::{Parameterization, Unknowns};
use crate::model::{Model, BASE, PARAMETER_NAMES, PARAMS_PER_BODY};
use crate::signals::ControlError;

/// The estimated payload's form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PayloadKind {
    /// 10 parameters.
    Rigid,
    /// Mass and first moment; the inertia follows.
    PointMass,
}

/// The payload estimated on the tip body.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadUnknowns {
    pub kind: PayloadKind,
    /// The tip body (the body of the model's tip frame).
    pub body: usize,
    /// The tip body's own a priori parameters (the known offset; Pinocchio order).
    pub prior: [f64; PARAMS_PER_BODY],
    /// The consistency projection: mass and centre of mass first
    /// ([`ConsistencyProjection::mass_and_com_first`]).
    pub projection: ConsistencyProjection,
}

/// The consistency projection of the payload block of `theta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadConsistency {
    pub kind: PayloadKind,
    pub projection: ConsistencyProjection,
}

impl PayloadUnknowns {
    /// The payload unknowns of `unknowns` on `model` (`None` for the other unknowns).
    pub(crate) fn of(model: &Model, unknowns: &Unknowns) -> Result<Option<Self>, ControlError> {
        let kind = match unknowns {
            Unknowns::Payload => PayloadKind::Rigid,
            Unknowns::PayloadPointMass => PayloadKind::PointMass,
            _ => return Ok(None),
        };
        let tip = &model.frames()[model.tip_frame()];
        if tip.body == BASE {
            return Err(ControlError::Config {
                field: "estimate".into(),
                value: format!("'payload' (tip frame '{}')", tip.name),
                expected: "a tip frame on a moving body (it is on the fixed base)".into(),
            });
        }
        // A payload held at the tip lies within the arm's reach of the tip body's origin.
        Ok(Some(Self {
            kind,
            body: tip.body,
            prior: model.own_inertia(tip.body).parameters(),
            projection: ConsistencyProjection::mass_and_com_first().within(model.reach()),
        }))
    }

    /// Number of payload columns: 10 (rigid) or 4 (point mass).
    pub fn count(&self) -> usize {
        match self.kind {
            PayloadKind::Rigid => PARAMS_PER_BODY,
            PayloadKind::PointMass => 4,
        }
    }

    /// The payload's columns in the full parameter vector.
    pub fn columns(&self) -> impl Iterator<Item = usize> {
        let first = PARAMS_PER_BODY * self.body;
        first..first + self.count()
    }

    /// The payload's 10 parameters (tip body frame, about its origin) that `theta` stands
    /// for: `theta` on the independent columns, zero on the dependent ones; a point mass's
    /// inertia from its `m` and `h`. No allocation.
    pub fn parameters(&self, par: &Parameterization, theta: &[f64]) -> [f64; PARAMS_PER_BODY] {
        let first = PARAMS_PER_BODY * self.body;
        let mut p = [0.0; PARAMS_PER_BODY];
        for (i, &c) in par.independent().iter().enumerate() {
            p[c - first] = theta[i];
        }
        if self.kind == PayloadKind::PointMass {
            let d = point_mass_second_moment(p[0], [p[1], p[2], p[3]]);
            p[4..].copy_from_slice(&d);
        }
        p
    }

    /// The tip body's effective parameters: its own a priori ones plus the payload.
    pub(crate) fn body_parameters(
        &self,
        par: &Parameterization,
        theta: &[f64],
    ) -> [f64; PARAMS_PER_BODY] {
        let mut p = self.parameters(par, theta);
        for (x, o) in p.iter_mut().zip(&self.prior) {
            *x += o;
        }
        p
    }

    /// The payload parameters this arm identifies (independent columns, each possibly a
    /// combination, [`Parameterization::combination`]) and those it does not (dependent:
    /// zero in the reported payload), by name (`m`, `mc_x`, ...).
    pub fn identifiable(&self, par: &Parameterization) -> (Vec<&'static str>, Vec<&'static str>) {
        let first = PARAMS_PER_BODY * self.body;
        let name = |c: &usize| PARAMETER_NAMES[c - first];
        (
            par.independent().iter().map(name).collect(),
            par.base().dependent.iter().map(name).collect(),
        )
    }

    /// The per-step projection of the payload block `theta[..count]`, when every payload
    /// column is independent (so `theta` holds the payload itself).
    pub fn consistency(&self, par: &Parameterization) -> Option<PayloadConsistency> {
        (par.rigid_count() == self.count()).then_some(PayloadConsistency {
            kind: self.kind,
            projection: self.projection,
        })
    }
}

impl PayloadConsistency {
    /// Projects the payload block at the start of `theta` onto the consistent payloads;
    /// returns whether it acted. No allocation.
    pub fn enforce(&self, theta: &mut [f64]) -> bool {
        match self.kind {
            PayloadKind::Rigid => {
                let mut p = [0.0; PARAMS_PER_BODY];
                p.copy_from_slice(&theta[..PARAMS_PER_BODY]);
                let acted = self.projection.project(&mut p);
                if acted {
                    theta[..PARAMS_PER_BODY].copy_from_slice(&p);
                }
                acted
            }
            PayloadKind::PointMass => {
                let mut p = [0.0; 4];
                p.copy_from_slice(&theta[..4]);
                let acted = super::consistency::project_point_mass(&mut p);
                if acted {
                    theta[..4].copy_from_slice(&p);
                }
                acted
            }
        }
    }
}

impl Parameterization {
    /// Projects a payload estimate `theta` (its payload block) onto the physically
    /// consistent payloads when every payload column is identifiable; returns whether it
    /// acted (never for other estimates). No allocation.
    pub fn project_payload(&self, theta: &mut [f64]) -> bool {
        self.payload()
            .and_then(|p| p.consistency(self))
            .is_some_and(|c| c.enforce(theta))
    }
}

/// The point-mass payload's inertia, derived from the estimate (module doc): where it enters
/// the regressions as a known term at the current estimate.
impl Parameterization {
    /// For a point-mass payload, the full-vector index of the tip body's `I_xx` (its six
    /// inertia columns follow, in [`crate::model::PARAMETER_NAMES`] order).
    pub fn derived_inertia_columns(&self) -> Option<usize> {
        self.payload()
            .filter(|p| p.kind == PayloadKind::PointMass)
            .map(|p| PARAMS_PER_BODY * p.body + 4)
    }

    /// The point mass's inertia about the tip body origin at estimate `theta` (`I_xx, I_xy,
    /// I_yy, I_xz, I_yz, I_zz`; zero for other estimates). No allocation.
    pub fn derived_inertia(&self, theta: &[f64]) -> [f64; 6] {
        match self.payload() {
            Some(p) if p.kind == PayloadKind::PointMass => {
                let q = p.parameters(self, theta);
                [q[4], q[5], q[6], q[7], q[8], q[9]]
            }
            _ => [0.0; 6],
        }
    }

    /// `known += Y[:, derived columns] I_o(theta)`: the share of the point mass's derived
    /// inertia in a regressor's rows at the estimate `theta`. Nothing for other estimates. No
    /// allocation.
    pub fn add_derived_known(&self, y: &nalgebra::DMatrix<f64>, theta: &[f64], known: &mut [f64]) {
        let Some(c0) = self.derived_inertia_columns() else {
            return;
        };
        let d = self.derived_inertia(theta);
        for (r, k) in known.iter_mut().enumerate() {
            for (j, dj) in d.iter().enumerate() {
                *k += y[(r, c0 + j)] * dj;
            }
        }
    }
}
