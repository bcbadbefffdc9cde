//! The nominal run: the typical maximum control signal that a disturbance given in percent
//! is scaled by, when the scenario does not give it.

use sacm_core::control::{ComputedTorque, ComputedTorqueConfig};
use sacm_core::model::Model;
use sacm_core::sim::actuators::Actuators;
use sacm_core::sim::disturbance::Disturbance;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::sensors::{SensorKind, Sensors};
use sacm_core::sim::{SimConfig, Simulation};

use super::trajectory;
use crate::check::{field, positive};
use crate::scenario::Scenario;
use crate::LoadError;
use sacm_core::sim::tape::{EventRecord, RowSink, Tape};

/// Peak |tau| per joint of the nominal run: computed torque with `nominal_lambda` on the exact
/// plant model, ideal sensors, no torque limits, no disturbance, no events; same trajectory,
/// initial state, horizon and rates.
pub fn nominal_peak_torque(
    s: &Scenario,
    plant: &Model,
    cfg: &SimConfig,
    q0: &[f64],
    qd0: &[f64],
) -> Result<Vec<f64>, LoadError> {
    let n = plant.dof();
    let lambda = s.disturbance.nominal_lambda;
    positive("disturbance.nominal_lambda", lambda)?;
    let ct = ComputedTorque::new(
        ComputedTorqueConfig {
            lambda: vec![lambda; n],
        },
        plant.clone(),
    )
    .map_err(|e| field("disturbance.nominal_lambda", e.to_string(), "> 0"))?;
    let mut sim = Simulation {
        cfg: cfg.clone(),
        plant: Plant::new(plant.clone()),
        controller: Box::new(ct),
        trajectory: trajectory(s, plant)?,
        sensors: Sensors::new(
            SensorKind::Ideal {
                acceleration: false,
            },
            n,
            cfg.control_period,
            0,
        ),
        actuators: Actuators::new(n, None),
        faults: sacm_core::sim::faults::Faults::none(n),
        disturbance: Disturbance::none(n),
        events: vec![],
        q0: q0.to_vec(),
        qd0: qd0.to_vec(),
    };
    // Only the peaks are kept: the run streams (its memory does not grow with the horizon).
    let mut peaks = PeakTorque(vec![0.0; n]);
    let out = sim.run_with(&mut |_| {}, &mut peaks, false);
    if !out.stop.is_horizon() {
        return Err(field(
            "disturbance.reference_torque",
            "absent",
            format!(
                "given explicitly: the nominal run that defines it stopped ({})",
                out.stop.describe()
            ),
        ));
    }
    Ok(peaks.0)
}

/// The largest |tau_i| of the rows that pass.
struct PeakTorque(Vec<f64>);

impl RowSink for PeakTorque {
    fn rows(&mut self, tape: &Tape, rows: std::ops::Range<usize>, _: &[EventRecord]) {
        for (i, peak) in self.0.iter_mut().enumerate() {
            if let Some(c) = tape.column(&format!("tau{}", i + 1)) {
                *peak = c[rows.clone()].iter().fold(*peak, |a, v| a.max(v.abs()));
            }
        }
    }
}
