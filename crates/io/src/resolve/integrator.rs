//! The plant's integrator, `rates.integrator`: "rk4", "dopri5", "implicit", or "auto" (the
//! default), resolved by `sacm_core::sim::integrator_choice` (docs/PLANT.md) to "rk4" or
//! "implicit" and written back: the plant with the largest friction any friction event
//! gives each joint, assessed at the integration step at the initial configuration and the
//! reference's configuration at every control instant (where a controlled arm is).

use sacm_core::model::Model;
use sacm_core::sim::runner::IntegratorKind;
use sacm_core::sim::trajectory::Trajectory;

use crate::check::{field, from_control};
use crate::scenario::{EventSpec, IntegratorChoice, Scenario};
use crate::LoadError;

/// The plant with each joint's largest viscous and Coulomb coefficient over the run (events
/// with a bad joint number are left to the events' own check).
fn stiffest(plant: &Model, events: &[EventSpec]) -> Model {
    let mut m = plant.clone();
    let n = m.dof();
    for e in events {
        if let EventSpec::Friction {
            viscous,
            coulomb,
            joint,
            ..
        } = e
        {
            let joints = match joint {
                None => 0..n,
                Some(j) if (1..=n).contains(j) => j - 1..*j,
                Some(_) => 0..0,
            };
            for i in joints {
                let mut f = m.joints()[i].friction;
                f.viscous = f.viscous.max(*viscous);
                f.coulomb = f.coulomb.max(*coulomb);
                // A bad value fails here and again, reported, when the event applies.
                let _ = m.set_friction(i, f);
            }
        }
    }
    m
}

/// The integrator of scenario `s` (`auto` resolved in place, by the core's
/// [`RatesSpec::build`](sacm_core::config::RatesSpec::build)).
pub(super) fn integrator(
    s: &mut Scenario,
    plant: &Model,
    traj: &mut dyn Trajectory,
    q0: &[f64],
) -> Result<IntegratorKind, LoadError> {
    // `auto` is assessed on the plant with its stiffest friction, along the reference when
    // only the damping decides (Coulomb friction alone already takes the implicit step).
    let mut qs = vec![q0.to_vec()];
    let auto = s.rates.integrator == IntegratorChoice::Auto;
    let model = if auto {
        stiffest(plant, &s.events)
    } else {
        plant.clone()
    };
    let damped = model.joints().iter().any(|j| j.friction.viscous > 0.0);
    let coulomb = model.joints().iter().any(|j| j.friction.coulomb > 0.0);
    if auto && damped && !coulomb {
        let period = 1.0 / s.rates.control_hz;
        let n = plant.dof();
        let steps = (s.duration / period).round() as usize;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..=steps {
            traj.eval(k as f64 * period, &mut q, &mut qd, &mut qdd)
                .map_err(|e| field("trajectory", e.to_string(), "a followable trajectory"))?;
            qs.push(q.clone());
        }
        traj.reset();
    }
    let (_, kind) = s
        .rates
        .build(&model, qs.iter().map(|q| q.as_slice()))
        .map_err(from_control)?;
    Ok(kind)
}
