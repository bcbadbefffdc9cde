//! Timed events on the plant: payload attach, drop or change (the thesis's `m, e, delta`),
//! slow mass drift, friction change. An event due at `t` applies at the first control
//! instant `>= t`; the controller's model is never touched.

use crate::control::PlantChange;
use crate::model::{Friction, Inertia, Model, ModelError, Payload};

/// What happens.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// The last link with its payload becomes a point mass `m` at `e`, misaligned by `delta`
    /// (the thesis's grasp / drop: "the total mass of the last link and the payload").
    ThesisPayload { m: f64, e: f64, delta: f64 },
    /// Attach a payload.
    Attach(Payload),
    /// Detach the payload with this name.
    Detach { name: String },
    /// From this event until `until`, body `body`'s own inertia scales so that its mass
    /// changes at `rate` kg/s (all ten parameters scale together).
    MassDrift { body: usize, rate: f64, until: f64 },
    /// New friction on one joint (or all when `None`).
    Friction {
        joint: Option<usize>,
        friction: Friction,
    },
}

/// An event at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub t: f64,
    pub kind: EventKind,
}

/// An active drift: start time, body, the body's own inertia at the start, rate, end.
#[derive(Clone, Debug)]
pub struct Drift {
    pub t0: f64,
    pub body: usize,
    pub start: Inertia,
    pub rate: f64,
    pub until: f64,
}

impl Drift {
    /// Applies the drift at time `t` (clamped to its end).
    pub fn apply(&self, model: &mut Model, t: f64) -> Result<(), ModelError> {
        let m0 = self.start.mass;
        if m0 <= 0.0 {
            return Ok(());
        }
        let tt = t.min(self.until) - self.t0;
        let k = ((m0 + self.rate * tt) / m0).max(0.0);
        // Applied every control step of the drift: scale in place, no allocation.
        let p = self.start.parameters().map(|x| x * k);
        model.set_body_inertia(self.body, Inertia::from_parameters(&p))
    }
}

impl Event {
    /// Applies the event to the plant model; returns a description for the event log and a
    /// drift to keep applying, if any.
    pub fn apply(
        &self,
        model: &mut Model,
    ) -> Result<(String, Option<Drift>, PlantChange), ModelError> {
        let last = model.dof() - 1;
        match &self.kind {
            EventKind::ThesisPayload { m, e, delta } => {
                let p = Payload::thesis("thesis-payload", last, *m, *e, *delta);
                model.set_body_inertia(last, p.inertia)?;
                Ok((
                    format!("last link and payload: m = {m} kg, e = {e} m, delta = {delta} rad"),
                    None,
                    PlantChange::Payload {
                        body: last,
                        m: *m,
                        e: *e,
                        delta: *delta,
                    },
                ))
            }
            EventKind::Attach(p) => {
                model.attach_payload(p.clone())?;
                Ok((
                    format!(
                        "attach '{}' ({} kg) to body {}",
                        p.name, p.inertia.mass, p.body
                    ),
                    None,
                    PlantChange::Attach {
                        body: p.body,
                        mass: p.inertia.mass,
                    },
                ))
            }
            EventKind::Detach { name } => {
                let p = model.detach_payload(name)?;
                Ok((
                    format!("detach '{}' ({} kg)", p.name, p.inertia.mass),
                    None,
                    PlantChange::Detach {
                        body: p.body,
                        mass: p.inertia.mass,
                    },
                ))
            }
            EventKind::MassDrift { body, rate, until } => {
                let d = Drift {
                    t0: self.t,
                    body: *body,
                    start: *model.own_inertia(*body),
                    rate: *rate,
                    until: *until,
                };
                Ok((
                    format!("mass drift of body {body}: {rate} kg/s until {until} s"),
                    Some(d),
                    PlantChange::MassDrift {
                        body: *body,
                        rate: *rate,
                        until: *until,
                    },
                ))
            }
            EventKind::Friction { joint, friction } => {
                let joints: Vec<usize> = match joint {
                    Some(j) => vec![*j],
                    None => (0..model.dof()).collect(),
                };
                for j in joints {
                    model.set_friction(j, *friction)?;
                }
                Ok((
                    format!(
                        "friction: viscous {} , coulomb {} on {}",
                        friction.viscous,
                        friction.coulomb,
                        joint.map_or("all joints".to_string(), |j| format!("joint {}", j + 1))
                    ),
                    None,
                    PlantChange::Friction {
                        joint: *joint,
                        viscous: friction.viscous,
                        coulomb: friction.coulomb,
                    },
                ))
            }
        }
    }
}
