//! From a scenario to a ready-to-run [`Simulation`], checking every field and spelling out
//! every default (the resolved scenario is written next to the results).
//!
//! The parts: the plant model in `plant`, the desired motion in `trajectory`, the nominal run
//! that defines the disturbance's reference torque in `nominal`, and here the rest of the
//! simulation (rates, sensors, actuators, disturbance, events, metrics, the controller).

mod events;
mod integrator;
mod nominal;
mod plant;
mod trajectory;

use sacm_core::config::SensorLevels;
use sacm_core::sim::faults::Faults;
use sacm_core::sim::metrics::MetricsConfig;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::{SimConfig, Simulation};

use crate::check::{field, from_control, per_joint, positive};
use crate::scenario::*;
use crate::LoadError;

/// Configurations of the planned path the builders check the derived gains along.
const PATH_SAMPLES: usize = 1000;

pub use nominal::nominal_peak_torque;
pub use plant::plant_model;
pub use trajectory::trajectory;

/// The most control instants a run may have: 2^32 (50 days at 1 kHz).
pub const MAX_STEPS: f64 = 4_294_967_296.0;

/// A resolved scenario and the simulation it describes.
pub struct Resolved {
    pub scenario: Scenario,
    pub simulation: Simulation,
    pub metrics: MetricsConfig,
}

/// Checks a scenario and builds its simulation. Computes the typical maximum control signal
/// (a nominal run) when a disturbance needs it and the scenario does not give it.
pub fn resolve(s: &Scenario) -> Result<Resolved, LoadError> {
    let mut s = s.clone();
    positive("duration", s.duration)?;
    if s.output.record_every == 0 {
        return Err(field(
            "output.record_every",
            0,
            "a whole number of control instants, 1 or more",
        ));
    }
    let (period, _) = s.rates.period_and_substeps().map_err(from_control)?;
    // Every part of a run walks its control instants (the reference-limit check, the nominal
    // run, the loop): a horizon of more instants than this is refused before any of them.
    if s.duration / period > MAX_STEPS {
        return Err(field(
            "duration",
            s.duration,
            format!(
                "at most {MAX_STEPS:e} control periods of {period} s (rates.control_hz): a run's horizon"
            ),
        ));
    }
    let max_velocity = s.limits.max_velocity().map_err(from_control)?;
    let plant = plant_model(&s)?;
    let n = plant.dof();
    s.model.armature = Some(plant.armature().to_vec());
    trajectory::derive_defaults(&mut s, &plant, period)?;
    let mut traj = trajectory(&s, &plant)?;
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    traj.eval(0.0, &mut q, &mut qd, &mut qdd)
        .map_err(|e| field("trajectory", e.to_string(), "a followable trajectory"))?;
    sacm_core::sim::limits::check_reference_limits(&plant, traj.as_mut(), s.duration, period)
        .map_err(|e| {
            field(
                "trajectory",
                e.to_string(),
                "a reference inside the joint limits",
            )
        })?;
    let err0 = s.initial.error.clone().unwrap_or_else(|| vec![0.0; n]);
    per_joint("initial.error", &err0, n)?;
    s.initial.error = Some(err0.clone());
    let q0: Vec<f64> = (0..n).map(|i| q[i] - err0[i]).collect();
    let integrator = integrator::integrator(&mut s, &plant, traj.as_mut(), &q0)?;
    let cfg = SimConfig {
        duration: s.duration,
        control_period: period,
        integrator,
        max_velocity,
        velocity_bound: s.limits.velocity_bound(&plant).map_err(from_control)?,
    };

    s.sensors
        .derive_defaults(&plant, &q0, period)
        .map_err(from_control)?;
    let sensors = s
        .sensors
        .build(n, period, s.seed.wrapping_mul(2).wrapping_add(1))
        .map_err(from_control)?;
    let actuators = s.actuators.build(&plant).map_err(from_control)?;
    // What the sensors resolve and how noisy they are: the guard's tolerances where it does
    // not state them, and the noise burst's unit.
    let levels = SensorLevels::of(&s.sensors, &plant, &q0, period).map_err(from_control)?;
    levels.fill_guard(&mut s.guard, n);
    if s.guard.max_speed.is_empty() {
        s.guard.max_speed = cfg.velocity_bound.clone().unwrap_or(vec![max_velocity; n]);
    }
    let faults = s
        .faults
        .iter()
        .enumerate()
        .map(|(k, f)| f.resolve(k, &plant, s.duration))
        .collect::<Result<Vec<_>, _>>()
        .map_err(from_control)?;
    let (burst_q, burst_qd) = levels.burst_unit();
    let faults = Faults::new(
        faults,
        vec![burst_q; n],
        vec![burst_qd; n],
        s.seed.wrapping_mul(2).wrapping_add(3),
    );
    s.disturbance.check(n).map_err(from_control)?;
    let events = events::events(&mut s, &plant, &q0)?;
    let m = &s.metrics;
    for (k, v) in [
        ("metrics.pre_window", m.pre_window),
        ("metrics.steady_window", m.steady_window),
        ("metrics.band_factor", m.band_factor),
    ] {
        positive(k, v)?;
    }
    positive("metrics.identification_band", m.identification_band)?;
    if !(m.identification_floor.is_finite() && m.identification_floor >= 0.0) {
        return Err(field(
            "metrics.identification_floor",
            m.identification_floor,
            "a fraction >= 0",
        ));
    }
    if !(m.fault_window.is_finite() && m.fault_window >= 0.0) {
        return Err(field(
            "metrics.fault_window",
            m.fault_window,
            "a time >= 0 s",
        ));
    }
    let metrics = MetricsConfig {
        fault_window: m.fault_window,
        pre_window: m.pre_window,
        band_factor: m.band_factor,
        band_floor_mm: m.band_floor_mm,
        steady_window: m.steady_window,
        identification_band: m.identification_band,
        identification_floor: m.identification_floor,
    };

    // The typical maximum control signal, when the disturbance is given in percent of it
    // and the scenario does not give it.
    let nominal = if s.disturbance.needs_reference() && s.disturbance.reference_torque.is_none() {
        Some(nominal_peak_torque(&s, &plant, &cfg, &q0, &qd)?)
    } else {
        None
    };
    let disturbance = s
        .disturbance
        .build(n, nominal, s.seed.wrapping_mul(2).wrapping_add(2))
        .map_err(from_control)?;
    // The planned path the derived gains are checked along: 1000 instants over the horizon
    // (24 ms apart on the 24-s cycle, whose unstable stretch on the xArm7 lasted about 2 s).
    let path = sacm_core::sim::limits::sample_path(traj.as_mut(), s.duration, PATH_SAMPLES)
        .map_err(|e| field("trajectory", e.to_string(), "a followable trajectory"))?;
    let simulation = Simulation {
        cfg,
        controller: crate::resolve_controller::controller(
            &mut s.controller,
            &mut s.guard,
            &plant,
            period,
            &q0,
            s.sensors.acceleration,
            &path,
        )?,
        trajectory: traj,
        sensors,
        actuators,
        disturbance,
        events,
        faults,
        q0,
        qd0: qd,
        plant: Plant::new(plant),
    };
    Ok(Resolved {
        scenario: s,
        simulation,
        metrics,
    })
}
