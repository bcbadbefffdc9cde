//! What `sacm identify` and `sacm replay` share with the Python package: the options from
//! their names, `identification.json`'s value, the identified URDF's parts, and the replay of a
//! scenario's controller over a log.

use sacm_core::config::EstimateSpec;
use sacm_core::estimation::{FrictionColumns, Unknowns};
use sacm_core::identification::{ConsistentResult, Cutoff, Identification, RobotLog, TorqueTiming};
use sacm_core::model::{Inertia, Model, PARAMS_PER_BODY};
use sacm_core::sim::replay::{replay, ReplayReference};
use sacm_core::sim::RunOutput;
use serde_json::{json, Value};

use crate::resolve::{resolve, Resolved};
use crate::scenario::{load_scenario, LockSpec};
use crate::urdf_export::Identified;
use crate::LoadError;

fn field(field: &str, value: &str, expected: &str) -> LoadError {
    LoadError::Field {
        field: field.into(),
        value: format!("'{value}'"),
        expected: expected.into(),
    }
}

/// `all`, `last-body`, `payload`, `payload-point-mass` (as a scenario's `estimate`), or body
/// names separated by commas.
pub fn parse_estimate(s: &str) -> Unknowns {
    sacm_core::config::unknowns(&EstimateSpec::Named(s.to_string()), "estimate")
        .unwrap_or_else(|_| Unknowns::Bodies(s.split(',').map(|b| b.trim().to_string()).collect()))
}

/// `viscous+coulomb`, `viscous`, `coulomb` or `none`.
pub fn parse_friction(s: &str) -> Result<FrictionColumns, LoadError> {
    let f = |viscous, coulomb| Ok(FrictionColumns { viscous, coulomb });
    match s {
        "viscous+coulomb" => f(true, true),
        "viscous" => f(true, false),
        "coulomb" => f(false, true),
        "none" => f(false, false),
        s => Err(field(
            "friction",
            s,
            "viscous+coulomb, viscous, coulomb or none",
        )),
    }
}

/// `auto`, `none` or a frequency in Hz.
pub fn parse_cutoff(s: &str) -> Result<Cutoff, LoadError> {
    match s {
        "auto" => Ok(Cutoff::Auto),
        "none" => Ok(Cutoff::None),
        s => match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Cutoff::Hz(f)),
            _ => Err(field(
                "cutoff",
                s,
                "auto, none or a positive frequency in Hz",
            )),
        },
    }
}

/// `sampled` or `zero-order-hold`.
pub fn parse_torque_timing(s: &str) -> Result<TorqueTiming, LoadError> {
    match s {
        "sampled" => Ok(TorqueTiming::Sampled),
        "zero-order-hold" => Ok(TorqueTiming::ZeroOrderHold),
        s => Err(field("torque_timing", s, "sampled or zero-order-hold")),
    }
}

/// Where an identification came from, for its report.
pub struct Source<'a> {
    pub model: &'a str,
    pub log: &'a str,
    pub estimate: &'a str,
}

fn per_joint(model: &Model, v: &[f64]) -> Value {
    Value::Object(
        model
            .joints()
            .iter()
            .zip(v)
            .map(|(j, x)| (j.name.clone(), json!(x)))
            .collect(),
    )
}

/// `identification.json`: the residuals (`test_residual_rms`, `consistent_test_residual_rms`,
/// `model_residual_rms`, `ols_test_residual_rms`), the base parameters with names,
/// combinations and deviations, friction, offsets, the filter's choices and the consistent
/// fit's bodies.
pub fn identification_json(model: &Model, id: &Identification, source: &Source) -> Value {
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    let base: Vec<Value> = (0..id.rigid)
        .map(|k| {
            json!({"name": id.names[k], "combination": id.combinations[k],
                   "value": id.theta[k], "std": id.std[k]})
        })
        .collect();
    let tail = |x: &[f64], prefix: usize| -> (Value, Value, Value) {
        let find = |suffix: &str| -> Vec<Option<f64>> {
            names
                .iter()
                .map(|j| {
                    let key = format!("{j}.{suffix}");
                    id.names
                        .iter()
                        .position(|s| *s == key)
                        .map(|k| x[k - id.rigid + prefix])
                })
                .collect()
        };
        let obj = |v: Vec<Option<f64>>| -> Value {
            if v.iter().all(|x| x.is_none()) {
                Value::Null
            } else {
                Value::Object(
                    names
                        .iter()
                        .zip(v)
                        .map(|(j, x)| (j.to_string(), json!(x)))
                        .collect(),
                )
            }
        };
        (
            obj(find("viscous")),
            obj(find("coulomb")),
            obj(find("offset")),
        )
    };
    let (visc, coul, off) = tail(&id.theta, id.rigid);
    let mut out = json!({
        "model": source.model,
        "log": source.log,
        "estimate": source.estimate,
        "test_residual_rms": id.test_residual_rms,
        "model_residual_rms": id.model_residual_rms,
        "train_residual_rms": id.train_residual_rms,
        "ols_test_residual_rms": id.ols_test_residual_rms,
        "error_bound_if_model_true": id.truth_bound,
        "joints": names,
        "base_parameters": base,
        "friction": {"viscous": visc, "coulomb": coul},
        "offsets": off,
        "noise_std": per_joint(model, &id.noise),
        "condition_number": id.condition_number,
        "samples": {"train": id.train_samples, "test": id.test_samples},
        "filter": {
            "cutoff_hz": id.filter.cutoff_hz,
            "joint_cutoffs_hz": id.filter.joint_cutoffs_hz.as_ref().map(|v| v.iter().map(|x| if x.is_finite() { json!(x) } else { Value::Null }).collect::<Vec<_>>()),
            "order": id.filter.order,
            "sample_interval_s": id.filter.h,
            "resampled": id.filter.resampled,
            "trimmed_samples_each_end": id.filter.trimmed,
            "torque_zero_order_hold": id.filter.hold,
            "velocity_from_log": id.filter.velocity_from_log,
            "velocity_lag_s": id.filter.velocity_lag_s,
        },
    });
    if let Some(c) = &id.consistent {
        let bodies: Vec<Value> = c
            .bodies
            .iter()
            .map(|(b, p)| {
                let i = Inertia::from_parameters(p);
                let com = i.com();
                let ic = i.inertia_about_com();
                json!({"body": model.joints()[*b].body, "mass": p[0],
                       "com": [com.x, com.y, com.z],
                       "inertia_com": [[ic[(0,0)], ic[(0,1)], ic[(0,2)]], [ic[(1,0)], ic[(1,1)], ic[(1,2)]], [ic[(2,0)], ic[(2,1)], ic[(2,2)]]],
                       "parameters": p.to_vec()})
            })
            .collect();
        let full = c.x.len();
        let k0 = full - (id.theta.len() - id.rigid);
        let (visc, coul, off) = tail(&c.x, k0);
        out["consistent_test_residual_rms"] = json!(c.test_residual_rms);
        out["consistent"] = json!({
            "base_parameters": (0..id.rigid).map(|k| json!({"name": id.names[k], "value": c.base[k]})).collect::<Vec<_>>(),
            "bodies": bodies,
            "friction": {"viscous": visc, "coulomb": coul},
            "offsets": off,
            "objective_gap_bound": c.gap_bound,
            "min_pseudo_inertia_eigenvalue": c.min_eigenvalue,
        });
    }
    out
}

/// The parts of the identified URDF: the consistent fit's bodies (or, for a payload, the
/// payload alone) and friction.
pub fn urdf_parts(
    model: &Model,
    id: &Identification,
    c: &ConsistentResult,
    payload: bool,
) -> Identified {
    let n = model.dof();
    let k0 = c.x.len() - (id.theta.len() - id.rigid);
    let find = |suffix: &str, j: usize| {
        let key = format!("{}.{suffix}", model.joints()[j].name);
        id.names
            .iter()
            .position(|s| *s == key)
            .map(|k| c.x[k - id.rigid + k0])
    };
    let friction = (0..n)
        .map(|j| (j, find("viscous", j), find("coulomb", j)))
        .filter(|f| f.1.is_some() || f.2.is_some())
        .collect();
    let mut out = Identified {
        bodies: Vec::new(),
        friction,
        payload: None,
    };
    if payload {
        if let Some((b, _)) = c.bodies.first() {
            let mut p = [0.0; PARAMS_PER_BODY];
            p.copy_from_slice(&c.x[..PARAMS_PER_BODY]);
            out.payload = Some((*b, p));
        }
    } else {
        out.bodies = c.bodies.clone();
    }
    out
}

/// Writes `identification.json` (`value`) into `dir` (created) and, with a consistent fit,
/// `STEM.identified.urdf`: for a URDF model its source file `model_path` with the fit written
/// in, for a built-in or a DH table the model written out ([`crate::urdf_write`]); a payload
/// as its own link when `payload`.
pub fn write_identification(
    dir: &std::path::Path,
    model_path: &str,
    model: &Model,
    id: &Identification,
    value: &Value,
    payload: bool,
) -> Result<(), LoadError> {
    let io = |path: &std::path::Path, e| LoadError::Io {
        path: path.display().to_string(),
        source: e,
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let path = dir.join("identification.json");
    let text = serde_json::to_string_pretty(value).expect("a JSON value serialises") + "\n";
    std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    if let Some(c) = &id.consistent {
        let parts = urdf_parts(model, id, c, payload);
        // A URDF model: its file with the fit written in; any other: the model written out.
        let urdf = if model_path.ends_with(".urdf") {
            let source = std::fs::read_to_string(model_path)
                .map_err(|e| io(std::path::Path::new(model_path), e))?;
            crate::urdf_export::identified_urdf(&source, model_path, model, &parts)?
        } else {
            crate::urdf_write::model_urdf(model, &parts)
        };
        // A file's stem; a built-in's whole name (`thesis-arm-5.40`).
        let file = model_path.ends_with(".urdf") || model_path.ends_with(".toml");
        let stem = match std::path::Path::new(model_path)
            .file_stem()
            .and_then(|s| s.to_str())
        {
            Some(s) if file => s,
            _ => model_path,
        };
        let path = dir.join(format!("{stem}.identified.urdf"));
        std::fs::write(&path, urdf).map_err(|e| io(&path, e))?;
    }
    Ok(())
}

/// What a replay asks for.
pub struct ReplaySpec<'a> {
    /// A scenario file or a built-in name; its controller is replayed.
    pub scenario: &'a str,
    pub sets: &'a [String],
    /// The arm (wins over the scenario's).
    pub model: &'a str,
    /// Joints locked at a position (rad or m).
    pub locks: &'a [(String, f64)],
    /// `log` or `scenario`.
    pub reference: &'a str,
}

/// A replay's output, its `summary.json` value and the resolved scenario.
pub struct ReplayReport {
    pub output: RunOutput,
    pub summary: Value,
    pub resolved: Resolved,
}

/// The scenario's model with `spec.model` and its locks, resolved (its joints name the log's
/// columns).
pub fn replay_scenario(spec: &ReplaySpec) -> Result<Resolved, LoadError> {
    let mut scenario = load_scenario(spec.scenario, spec.sets)?;
    scenario.model.name = spec.model.to_string();
    if !spec.locks.is_empty() {
        scenario.model.lock = spec
            .locks
            .iter()
            .map(|(joint, value)| LockSpec {
                joint: joint.clone(),
                value: *value,
            })
            .collect();
    }
    resolve(&scenario)
}

/// Replays `log` through `resolved`'s controller (`sacm replay`).
pub fn replay_log(
    mut resolved: Resolved,
    log: &RobotLog,
    spec: &ReplaySpec,
    log_name: &str,
) -> Result<ReplayReport, LoadError> {
    let sim = &mut resolved.simulation;
    let joints: Vec<(String, bool)> = sim
        .plant
        .model
        .joints()
        .iter()
        .map(|j| (j.name.clone(), j.kind.is_prismatic()))
        .collect();
    let reference = match spec.reference {
        "log" => ReplayReference::Log,
        "scenario" => ReplayReference::Trajectory(sim.trajectory.as_mut()),
        s => return Err(field("reference", s, "log or scenario")),
    };
    let period = sim.cfg.control_period;
    let output = replay(sim.controller.as_mut(), &joints, log, period, reference).map_err(|e| {
        LoadError::Field {
            field: "log".into(),
            value: log_name.into(),
            expected: e.to_string(),
        }
    })?;
    let switches: Vec<f64> = output
        .events
        .iter()
        .filter(|e| e.kind == "controller:switch")
        .map(|e| e.t)
        .collect();
    let estimate: serde_json::Map<String, Value> = sim
        .controller
        .parameterization()
        .zip(sim.controller.estimate())
        .map(|(p, e)| {
            p.names()
                .iter()
                .cloned()
                .zip(e.iter().map(|v| json!(v)))
                .collect()
        })
        .unwrap_or_default();
    let summary = json!({
        "scenario": resolved.scenario.name,
        "model": spec.model,
        "log": log_name,
        "samples": output.tape.len(),
        "stop": output.stop.describe(),
        "controller": sim.controller.name(),
        "switch_times": switches,
        "events": output.events.len(),
        "final_estimate": estimate,
    });
    Ok(ReplayReport {
        output,
        summary,
        resolved,
    })
}
