//! From a scenario to a ready-to-run [`Simulation`], checking every field and spelling out
//! every default (the resolved scenario is written next to the results).

use nalgebra::Vector3;
use sacm_core::control::{ComputedTorque, ComputedTorqueConfig};
use sacm_core::dynamics::thesis_kinematics::ThesisGeometry;
use sacm_core::model::{Friction, Model, Payload};
use sacm_core::sim::actuators::Actuators;
use sacm_core::sim::disturbance::{Disturbance, Pulse};
use sacm_core::sim::events::{Event, EventKind};
use sacm_core::sim::metrics::MetricsConfig;
use sacm_core::sim::plant::Plant;
use sacm_core::sim::runner::IntegratorKind;
use sacm_core::sim::sensors::{SensorKind, Sensors};
use sacm_core::sim::trajectory::{
    CartesianPath, CartesianShape, Harmonic, Quintic, SetPoint, Trajectory, THESIS_MULTIPLIERS,
};
use sacm_core::sim::{SimConfig, Simulation};

use crate::scenario::*;
use crate::LoadError;

pub(crate) fn field(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> LoadError {
    LoadError::Field {
        field: field.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

pub(crate) fn positive(name: &str, v: f64) -> Result<(), LoadError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(field(name, v, "a finite number > 0"))
    }
}

pub(crate) fn per_joint(name: &str, v: &[f64], n: usize) -> Result<(), LoadError> {
    if v.len() != n {
        return Err(field(
            name,
            format!("{v:?} ({} entries)", v.len()),
            format!("{n} entries (one per joint)"),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(field(name, x, "finite numbers"));
    }
    Ok(())
}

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

/// The thesis arm's geometry read off a 3-dof model (link 3's offset and the tip offset),
/// checked against its forward kinematics.
fn thesis_geometry(model: &Model) -> Result<ThesisGeometry, LoadError> {
    let bad = || {
        field(
            "trajectory.kind",
            "a Cartesian path",
            format!("a thesis-arm model (got '{}')", model.name()),
        )
    };
    if model.dof() != 3 {
        return Err(bad());
    }
    let a2 = model.joints()[2].placement.trans.norm();
    let a3 = model.frames()[model.tip_frame()].placement.trans.norm();
    let geo = ThesisGeometry::new(a2, a3);
    let mut ws = sacm_core::dynamics::kinematics::KinematicsWs::new(model);
    for q in [[0.3, 0.4, -0.7], [-1.2, -0.3, 1.1]] {
        let p =
            sacm_core::dynamics::kinematics::tip_position(model, &mut ws, &q).map_err(|_| bad())?;
        if (p - geo.forward(&q)).norm() > 1e-9 {
            return Err(bad());
        }
    }
    Ok(geo)
}

/// Builds the trajectory (fresh state) of a scenario for a model with `n` joints.
pub fn trajectory(s: &Scenario, model: &Model) -> Result<Box<dyn Trajectory>, LoadError> {
    let n = model.dof();
    let terr = |e: sacm_core::sim::trajectory::TrajectoryError| {
        field("trajectory", e.to_string(), "a followable trajectory")
    };
    Ok(match &s.trajectory {
        TrajectorySpec::Harmonic {
            a,
            b,
            phi,
            omega,
            multipliers,
        } => {
            per_joint("trajectory.A", a, n)?;
            per_joint("trajectory.B", b, n)?;
            per_joint("trajectory.phi", phi, n)?;
            let k = match multipliers {
                Some(k) => k.clone(),
                None if n == 3 => THESIS_MULTIPLIERS.to_vec(),
                None => {
                    return Err(field(
                        "trajectory.multipliers",
                        "absent",
                        format!("{n} frequency pairs (Eq. 4.80 defines them for 3 joints only)"),
                    ))
                }
            };
            Box::new(Harmonic::new(a.clone(), b.clone(), phi.clone(), *omega, k).map_err(terr)?)
        }
        TrajectorySpec::Setpoint { q } => {
            per_joint("trajectory.q", q, n)?;
            Box::new(SetPoint { q: q.clone() })
        }
        TrajectorySpec::Quintic { from, to, t0, t1 } => {
            per_joint("trajectory.from", from, n)?;
            per_joint("trajectory.to", to, n)?;
            Box::new(Quintic::new(from.clone(), to.clone(), *t0, *t1).map_err(terr)?)
        }
        TrajectorySpec::CartesianCircle {
            center,
            radius,
            plane,
            omega,
            phase,
        } => {
            let geo = thesis_geometry(model)?;
            positive("trajectory.radius", *radius)?;
            positive("trajectory.omega", *omega)?;
            let (u, v) = match plane.as_str() {
                "xy" => (Vector3::x(), Vector3::y()),
                "xz" => (Vector3::x(), Vector3::z()),
                "yz" => (Vector3::y(), Vector3::z()),
                other => {
                    return Err(field(
                        "trajectory.plane",
                        format!("'{other}'"),
                        "'xy', 'xz' or 'yz'",
                    ))
                }
            };
            let shape = CartesianShape::Circle {
                center: Vector3::from(*center),
                radius: *radius,
                u,
                v,
                omega: *omega,
                phase: *phase,
            };
            Box::new(
                CartesianPath::new(geo, shape, [0.0, 0.4, -0.9], s.duration, 1e-3).map_err(terr)?,
            )
        }
        TrajectorySpec::CartesianLine { from, to, t0, t1 } => {
            let geo = thesis_geometry(model)?;
            if t1.is_nan() || t0.is_nan() || t1 <= t0 {
                return Err(field("trajectory.t1", t1, format!("> t0 = {t0}")));
            }
            let shape = CartesianShape::Line {
                p0: Vector3::from(*from),
                p1: Vector3::from(*to),
                t0: *t0,
                t1: *t1,
            };
            Box::new(
                CartesianPath::new(geo, shape, [0.0, 0.4, -0.9], s.duration, 1e-3).map_err(terr)?,
            )
        }
    })
}

fn body_index(model: &Model, body: &Option<String>, what: &str) -> Result<usize, LoadError> {
    match body {
        None => Ok(model.dof() - 1),
        Some(b) => model
            .body_index(b)
            .map_err(|e| field(what, format!("'{b}'"), e.to_string())),
    }
}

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
    positive("rates.control_hz", s.rates.control_hz)?;
    let integration_hz = s.rates.integration_hz.unwrap_or(s.rates.control_hz);
    positive("rates.integration_hz", integration_hz)?;
    let ratio = integration_hz / s.rates.control_hz;
    let substeps = ratio.round();
    if substeps < 1.0 || (ratio - substeps).abs() > 1e-9 * ratio {
        return Err(field(
            "rates.integration_hz",
            integration_hz,
            format!("a whole multiple of rates.control_hz = {} (the control period must be a whole number of integration steps)", s.rates.control_hz),
        ));
    }
    s.rates.integration_hz = Some(integration_hz);
    let period = 1.0 / s.rates.control_hz;
    let integrator = match s.rates.integrator.as_str() {
        "rk4" => IntegratorKind::Rk4 {
            substeps: substeps as usize,
        },
        "dopri5" => {
            positive("rates.rtol", s.rates.rtol)?;
            positive("rates.atol", s.rates.atol)?;
            IntegratorKind::DormandPrince {
                rtol: s.rates.rtol,
                atol: s.rates.atol,
            }
        }
        other => {
            return Err(field(
                "rates.integrator",
                format!("'{other}'"),
                "'rk4' or 'dopri5'",
            ))
        }
    };
    positive("limits.max_velocity", s.limits.max_velocity)?;
    let plant = plant_model(&s)?;
    let n = plant.dof();
    s.model.armature = Some(plant.armature().to_vec());
    let mut traj = trajectory(&s, &plant)?;
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    traj.eval(0.0, &mut q, &mut qd, &mut qdd)
        .map_err(|e| field("trajectory", e.to_string(), "a followable trajectory"))?;
    let err0 = s.initial.error.clone().unwrap_or_else(|| vec![0.0; n]);
    per_joint("initial.error", &err0, n)?;
    s.initial.error = Some(err0.clone());
    let q0: Vec<f64> = (0..n).map(|i| q[i] - err0[i]).collect();
    let cfg = SimConfig {
        duration: s.duration,
        control_period: period,
        integrator,
        max_velocity: s.limits.max_velocity,
    };

    let sensors = match s.sensors.kind.as_str() {
        "ideal" => SensorKind::Ideal {
            acceleration: s.sensors.acceleration,
        },
        "realistic" => {
            let cpr = s.sensors.counts_per_rev.ok_or_else(|| {
                field(
                    "sensors.counts_per_rev",
                    "absent",
                    "encoder counts per revolution (> 0) for realistic sensors",
                )
            })?;
            positive("sensors.counts_per_rev", cpr)?;
            let fc = s.sensors.velocity_cutoff_hz.ok_or_else(|| {
                field(
                    "sensors.velocity_cutoff_hz",
                    "absent",
                    "the velocity filter's cut-off (> 0 Hz)",
                )
            })?;
            positive("sensors.velocity_cutoff_hz", fc)?;
            for (k, v) in [
                ("sensors.noise_q", s.sensors.noise_q),
                ("sensors.noise_qd", s.sensors.noise_qd),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(field(k, v, "a standard deviation >= 0"));
                }
            }
            if s.sensors.acceleration {
                return Err(field(
                    "sensors.acceleration",
                    true,
                    "false: realistic sensors measure no acceleration",
                ));
            }
            SensorKind::Realistic {
                counts_per_rev: cpr,
                velocity_cutoff_hz: fc,
                noise_q: s.sensors.noise_q,
                noise_qd: s.sensors.noise_qd,
            }
        }
        other => {
            return Err(field(
                "sensors.kind",
                format!("'{other}'"),
                "'ideal' or 'realistic'",
            ))
        }
    };
    if let Some(l) = &s.actuators.torque_limit {
        per_joint("actuators.torque_limit", l, n)?;
        for (i, &x) in l.iter().enumerate() {
            positive(&format!("actuators.torque_limit[{i}]"), x)?;
        }
    }
    let d = s.disturbance.clone();
    if !(d.amplitude_percent.is_finite() && d.amplitude_percent >= 0.0) {
        return Err(field(
            "disturbance.amplitude_percent",
            d.amplitude_percent,
            "a percentage >= 0",
        ));
    }
    positive("disturbance.bandwidth_hz", d.bandwidth_hz)?;
    let mut pulses = vec![];
    for (k, p) in d.pulse.iter().enumerate() {
        if p.joint == 0 || p.joint > n {
            return Err(field(
                format!("disturbance.pulse[{k}].joint"),
                p.joint,
                format!("a joint number in 1..={n}"),
            ));
        }
        positive(&format!("disturbance.pulse[{k}].duration"), p.duration)?;
        pulses.push(Pulse {
            t: p.t,
            duration: p.duration,
            joint: p.joint - 1,
            torque: p.torque,
        });
    }
    let mut events = vec![];
    for (k, e) in s.events.iter().enumerate() {
        let t = e.t();
        if !(t.is_finite() && (0.0..=s.duration).contains(&t)) {
            return Err(field(
                format!("event[{k}].t"),
                t,
                format!("a time in [0, {}] s", s.duration),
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
                positive(&format!("event[{k}].mass"), *mass)?;
                let b = body_index(&plant, body, &format!("event[{k}].body"))?;
                EventKind::Attach(Payload::point_mass(
                    name,
                    b,
                    *mass,
                    Vector3::from(*position),
                ))
            }
            EventSpec::Detach { name, .. } => EventKind::Detach { name: name.clone() },
            EventSpec::MassDrift {
                rate, until, body, ..
            } => {
                let b = body_index(&plant, body, &format!("event[{k}].body"))?;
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
        events.push(Event { t, kind });
    }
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
    let metrics = MetricsConfig {
        pre_window: m.pre_window,
        band_factor: m.band_factor,
        band_floor_mm: m.band_floor_mm,
        steady_window: m.steady_window,
        identification_band: m.identification_band,
        identification_floor: m.identification_floor,
    };

    // The typical maximum control signal, when the disturbance is given in percent of it.
    let amplitude = if d.amplitude_percent > 0.0 {
        let reference = match &d.reference_torque {
            Some(r) => {
                per_joint("disturbance.reference_torque", r, n)?;
                r.clone()
            }
            None => nominal_peak_torque(&s, &plant, &cfg, &q0, &qd)?,
        };
        s.disturbance.reference_torque = Some(reference.clone());
        reference
            .iter()
            .map(|r| r * d.amplitude_percent / 100.0)
            .collect()
    } else {
        vec![0.0; n]
    };
    let seed = s.seed;
    let simulation = Simulation {
        cfg,
        controller: crate::resolve_controller::controller(
            &mut s.controller,
            &plant,
            period,
            &q0,
            s.sensors.acceleration,
        )?,
        trajectory: traj,
        sensors: Sensors::new(sensors, n, period, seed.wrapping_mul(2).wrapping_add(1)),
        actuators: Actuators::new(n, s.actuators.torque_limit.clone()),
        disturbance: Disturbance::new(
            amplitude,
            s.disturbance.bandwidth_hz,
            pulses,
            seed.wrapping_mul(2).wrapping_add(2),
        ),
        events,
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
        disturbance: Disturbance::none(n),
        events: vec![],
        q0: q0.to_vec(),
        qd0: qd0.to_vec(),
    };
    let out = sim.run(&mut |_| {});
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
    Ok((1..=n)
        .map(|i| {
            out.tape
                .column(&format!("tau{i}"))
                .unwrap()
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()))
        })
        .collect())
}
