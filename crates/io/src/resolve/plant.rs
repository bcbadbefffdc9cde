//! The plant model of a scenario: the model loaded, with its armature, payload and friction
//! replaced where the scenario says so.

use sacm_core::model::Model;

use crate::check::{field, from_control, per_joint};
use crate::scenario::Scenario;
use crate::LoadError;

/// The plant model of a scenario at `t = 0`.
pub fn plant_model(s: &Scenario) -> Result<Model, LoadError> {
    let locks: Vec<(String, f64)> = s
        .model
        .lock
        .iter()
        .map(|l| (l.joint.clone(), l.value))
        .collect();
    let mut model = match &s.model.tip {
        None => crate::load_model(&s.model.name, &locks)?,
        Some(tip) if s.model.name.to_ascii_lowercase().ends_with(".urdf") => {
            crate::urdf::load_urdf_file(
                &s.model.name,
                &crate::urdf::UrdfOptions {
                    locks,
                    tip_link: Some(tip.clone()),
                    ..Default::default()
                },
            )
            .map_err(|e| field("model.tip", format!("'{tip}'"), e.to_string()))?
        }
        Some(tip) => {
            return Err(field(
                "model.tip",
                format!("'{tip}'"),
                format!(
                    "no tip link: it applies to URDF models, '{}' is not one",
                    s.model.name
                ),
            ))
        }
    };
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
    s.plant.apply(&mut model).map_err(from_control)?;
    Ok(model)
}
