//! The plant model of a scenario: the model loaded, with its armature, payload and friction
//! replaced where the scenario says so.

use sacm_core::model::Model;

use crate::check::{field, per_joint, positive};
use crate::scenario::{PayloadSpec, Scenario};
use crate::LoadError;

pub(crate) fn thesis_payload(model: &Model, p: &PayloadSpec) -> sacm_core::model::Inertia {
    sacm_core::config::payload_inertia(model, p)
}

/// The plant model of a scenario at `t = 0`.
pub fn plant_model(s: &Scenario) -> Result<Model, LoadError> {
    let locks: Vec<(String, f64)> = s
        .model
        .lock
        .iter()
        .map(|l| (l.joint.clone(), l.value))
        .collect();
    let mut model = crate::load_model(&s.model.name, &locks)?;
    model.set_generated_kernels(s.model.kernels == crate::scenario::KernelChoice::Generated);
    let n = model.dof();
    if let Some(a) = &s.model.armature {
        per_joint("model.armature", a, n)?;
        for (i, &x) in a.iter().enumerate() {
            model.set_armature(i, x).map_err(|_| {
                field(
                    format!("model.armature[{i}]"),
                    x,
                    "a finite number >= 0 (kg m^2)",
                )
            })?;
        }
    }
    if let Some(p) = &s.plant.payload {
        positive("plant.payload.m", p.m)?;
        let last = n - 1;
        model.set_body_inertia(last, thesis_payload(&model, p))?;
    }
    for (k, (name, v)) in [
        ("plant.viscous", &s.plant.viscous),
        ("plant.coulomb", &s.plant.coulomb),
    ]
    .into_iter()
    .enumerate()
    {
        if let Some(v) = v {
            per_joint(name, v, n)?;
            for (i, &x) in v.iter().enumerate() {
                let mut f = model.joints()[i].friction;
                if k == 0 {
                    f.viscous = x;
                } else {
                    f.coulomb = x;
                }
                model.set_friction(i, f)?;
            }
        }
    }
    Ok(model)
}
