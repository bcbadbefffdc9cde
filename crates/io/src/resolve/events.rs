//! The scenario's `[[event]]`s as plant events, each checked, their defaults spelt out in
//! the resolved scenario: a payload attached without a mass gets the payload the arm is
//! sized for (`sacm_core::config::payload_scale`), without a position the tip frame's
//! offset, without a body the tip frame's body (the tip link).

use nalgebra::Vector3;
use sacm_core::model::{Friction, Model, Payload};
use sacm_core::sim::events::{Event, EventKind};

use crate::check::{field, from_control, positive};
use crate::scenario::*;
use crate::LoadError;

/// The tip link: the body of the model's tip frame (`model.tip` names another frame).
fn tip_body(model: &Model) -> usize {
    model.frames()[model.tip_frame()].body.min(model.dof() - 1)
}

fn body_index(
    model: &Model,
    body: &Option<String>,
    default: usize,
    what: &str,
) -> Result<usize, LoadError> {
    match body {
        None => Ok(default),
        Some(b) => model
            .body_index(b)
            .map_err(|e| field(what, format!("'{b}'"), e.to_string())),
    }
}

/// The plant events of `s` (defaults written back), `q0` the initial configuration.
pub(super) fn events(s: &mut Scenario, plant: &Model, q0: &[f64]) -> Result<Vec<Event>, LoadError> {
    let n = plant.dof();
    let duration = s.duration;
    let tip = tip_body(plant);
    let tip_offset = {
        let f = &plant.frames()[plant.tip_frame()];
        if f.body == tip {
            f.placement.trans
        } else {
            Vector3::zeros()
        }
    };
    let mut out = vec![];
    for (k, e) in s.events.iter_mut().enumerate() {
        let t = e.t();
        if !(t.is_finite() && (0.0..=duration).contains(&t)) {
            return Err(field(
                format!("event[{k}].t"),
                t,
                format!("a time in [0, {duration}] s"),
            ));
        }
        let kind = match e {
            EventSpec::Payload { m, e, delta, .. } => {
                positive(&format!("event[{k}].m"), *m)?;
                EventKind::ThesisPayload {
                    m: *m,
                    e: *e,
                    delta: *delta,
                }
            }
            EventSpec::Attach {
                name,
                mass,
                position,
                body,
                ..
            } => {
                let m = match mass {
                    Some(m) => *m,
                    None => sacm_core::config::payload_scale(plant, q0).map_err(from_control)?,
                };
                *mass = Some(m);
                positive(&format!("event[{k}].mass"), m)?;
                let b = body_index(plant, body, tip, &format!("event[{k}].body"))?;
                *body = Some(plant.joints()[b].body.clone());
                let p = *position.get_or_insert(if b == tip {
                    tip_offset.into()
                } else {
                    [0.0; 3]
                });
                EventKind::Attach(Payload::point_mass(name, b, m, Vector3::from(p)))
            }
            EventSpec::Detach { name, .. } => EventKind::Detach { name: name.clone() },
            EventSpec::MassDrift {
                rate, until, body, ..
            } => {
                let b = body_index(plant, body, n - 1, &format!("event[{k}].body"))?;
                if until.is_nan() || *until < t {
                    return Err(field(
                        format!("event[{k}].until"),
                        until,
                        format!(">= t = {t}"),
                    ));
                }
                EventKind::MassDrift {
                    body: b,
                    rate: *rate,
                    until: *until,
                }
            }
            EventSpec::Friction {
                viscous,
                coulomb,
                joint,
                ..
            } => {
                if let Some(j) = joint {
                    if *j == 0 || *j > n {
                        return Err(field(
                            format!("event[{k}].joint"),
                            j,
                            format!("a joint number in 1..={n}"),
                        ));
                    }
                }
                EventKind::Friction {
                    joint: joint.map(|j| j - 1),
                    friction: Friction {
                        viscous: *viscous,
                        coulomb: *coulomb,
                    },
                }
            }
        };
        out.push(Event { t, kind });
    }
    Ok(out)
}
