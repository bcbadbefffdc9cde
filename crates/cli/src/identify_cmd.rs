//! `sacm identify`: the base parameters, friction and offsets of an arm from a robot log, a
//! physically consistent fit, their held-out residuals, and the identified URDF.

use std::path::{Path, PathBuf};

use clap::Args;
use sacm_core::estimation::{FrictionColumns, Unknowns};
use sacm_core::identification::{
    identify, Cutoff, Identification, IdentifyConfig, PrepareConfig, TorqueTiming,
};
use sacm_core::Model;
use sacm_report::LogOptions;
use serde_json::{json, Value};

use crate::CliError;

/// How a log is read (shared with `sacm replay`).
#[derive(Args, Clone)]
pub struct LogArgs {
    /// The robot log (.csv or .parquet): t, q1.., [qd1..], tau1.., [q_d1.., qd_d1.., qdd_d1..].
    #[arg(long)]
    pub log: PathBuf,
    /// Map a log column to a sacm name, LOG=SACM (e.g. joint1_pos=q1); repeatable.
    #[arg(long = "column", value_name = "LOG=SACM")]
    pub columns: Vec<String>,
    /// Angles in the log are in degrees (rad by default).
    #[arg(long)]
    pub degrees: bool,
    /// Factor from the log's torque unit to N m (0.001 for mN m).
    #[arg(long, default_value_t = 1.0)]
    pub torque_scale: f64,
    /// Factor from the log's time unit to s (0.001 for ms).
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// How the torque relates to the samples: sampled or zero-order-hold (default: the file's
    /// metadata, which sacm's log.parquet sets; else sampled).
    #[arg(long)]
    pub torque_timing: Option<String>,
}

impl LogArgs {
    pub fn options(&self) -> Result<LogOptions, CliError> {
        let rename = self
            .columns
            .iter()
            .map(|s| {
                s.split_once('=')
                    .map(|(a, b)| (a.trim().to_string(), b.trim().to_string()))
                    .ok_or_else(|| arg("--column", s, "LOG=SACM"))
            })
            .collect::<Result<_, _>>()?;
        let timing = match self.torque_timing.as_deref() {
            None => None,
            Some("sampled") => Some(TorqueTiming::Sampled),
            Some("zero-order-hold") => Some(TorqueTiming::ZeroOrderHold),
            Some(s) => return Err(arg("--torque-timing", s, "sampled or zero-order-hold")),
        };
        for (name, v) in [
            ("--torque-scale", self.torque_scale),
            ("--time-scale", self.time_scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(arg(name, &v.to_string(), "a positive number"));
            }
        }
        Ok(LogOptions {
            rename,
            degrees: self.degrees,
            torque_scale: self.torque_scale,
            time_scale: self.time_scale,
            torque_timing: timing,
        })
    }

    pub fn read(&self, model: &Model) -> Result<sacm_core::identification::RobotLog, CliError> {
        let prismatic: Vec<bool> = model
            .joints()
            .iter()
            .map(|j| j.kind.is_prismatic())
            .collect();
        Ok(sacm_report::read_robot_log(
            &self.log,
            &prismatic,
            &self.options()?,
        )?)
    }
}

pub(crate) fn arg(field: &str, value: &str, expected: &str) -> CliError {
    CliError::Arg {
        field: field.into(),
        value: format!("'{value}'"),
        expected: expected.into(),
    }
}

#[derive(Args)]
pub struct IdentifyArgs {
    /// The arm: a built-in name, a .urdf file or a DH .toml file.
    #[arg(long)]
    pub model: String,
    #[command(flatten)]
    pub log: LogArgs,
    /// Lock a joint at a position, JOINT=VALUE (rad or m); repeatable.
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/identify")]
    pub out: PathBuf,
    /// What is estimated: all, last-body, payload, or body names separated by commas.
    #[arg(long, default_value = "all")]
    pub estimate: String,
    /// Friction columns: viscous+coulomb, viscous, coulomb or none.
    #[arg(long, default_value = "viscous+coulomb")]
    pub friction: String,
    /// Leave out the per-joint torque offsets.
    #[arg(long)]
    pub no_offsets: bool,
    /// Leading share of the log fitted; the rest tests.
    #[arg(long, default_value_t = 0.5)]
    pub train: f64,
    /// The low-pass cutoff: auto (from the spectrum), none, or a frequency in Hz.
    #[arg(long, default_value = "auto")]
    pub cutoff: String,
    /// Butterworth order (even, 2-8), applied forward and backward.
    #[arg(long, default_value_t = sacm_core::identification::signal::DEFAULT_ORDER)]
    pub order: usize,
    /// Skip the physically consistent fit.
    #[arg(long)]
    pub no_consistent: bool,
}

fn unknowns(s: &str) -> Unknowns {
    match s {
        "all" => Unknowns::AllBodies,
        "last-body" => Unknowns::LastBody,
        "payload" => Unknowns::Payload,
        "payload-point-mass" => Unknowns::PayloadPointMass,
        list => Unknowns::Bodies(list.split(',').map(|b| b.trim().to_string()).collect()),
    }
}

fn friction(s: &str) -> Result<FrictionColumns, CliError> {
    let f = |viscous, coulomb| Ok(FrictionColumns { viscous, coulomb });
    match s {
        "viscous+coulomb" => f(true, true),
        "viscous" => f(true, false),
        "coulomb" => f(false, true),
        "none" => f(false, false),
        s => Err(arg(
            "--friction",
            s,
            "viscous+coulomb, viscous, coulomb or none",
        )),
    }
}

fn cutoff(s: &str) -> Result<Cutoff, CliError> {
    match s {
        "auto" => Ok(Cutoff::Auto),
        "none" => Ok(Cutoff::None),
        s => match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Cutoff::Hz(f)),
            _ => Err(arg(
                "--cutoff",
                s,
                "auto, none or a positive frequency in Hz",
            )),
        },
    }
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

fn report(model: &Model, id: &Identification, args: &IdentifyArgs) -> Value {
    let n = model.dof();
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
        "model": args.model,
        "log": args.log.log.display().to_string(),
        "estimate": args.estimate,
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
            "joint_spectrum_minima_hz": id.filter.joint_minima_hz.as_ref().map(|v| v.iter().map(|x| if x.is_finite() { json!(x) } else { Value::Null }).collect::<Vec<_>>()),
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
                let i = sacm_core::model::Inertia::from_parameters(p);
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
    let _ = n;
    out
}

pub fn run(args: &IdentifyArgs) -> Result<(), CliError> {
    let model = crate::load(&args.model, &args.locks)?;
    let log = args.log.read(&model)?;
    let cfg = IdentifyConfig {
        unknowns: unknowns(&args.estimate),
        friction: friction(&args.friction)?,
        offsets: !args.no_offsets,
        train: args.train,
        prepare: PrepareConfig {
            cutoff: cutoff(&args.cutoff)?,
            order: args.order,
        },
        consistent: !args.no_consistent,
    };
    let id = identify(&model, &log, &cfg).map_err(|e| CliError::Identify(Box::new(e)))?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    let value = report(&model, &id, args);
    let path = dir.join("identification.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&value).expect("JSON") + "\n",
    )
    .map_err(|e| write_err(&path, e))?;
    // The identified URDF (for a URDF model): the consistent fit's bodies and friction.
    if args.model.ends_with(".urdf") {
        if let Some(c) = &id.consistent {
            write_urdf(&model, args, &id, c, dir)?;
        }
    }
    let joints: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let mut preds: Vec<(&str, &[f64])> = vec![("plain fit", &id.prediction)];
    if let Some(c) = &id.consistent {
        preds.push(("consistent fit", &c.prediction));
    }
    preds.push(("given model", &id.model_prediction));
    sacm_report::plot_torque_fit(
        &id.test_t,
        &joints,
        &id.test_tau,
        &preds,
        dir,
        "measured and predicted torque (held-out samples)",
    )?;
    let rms = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    outln!(
        "test residual RMS per joint (N m): plain {}",
        rms(&id.test_residual_rms)
    );
    if let Some(c) = &id.consistent {
        outln!(
            "test residual RMS per joint (N m): consistent {}",
            rms(&c.test_residual_rms)
        );
    }
    outln!(
        "test residual RMS per joint (N m): given model {}",
        rms(&id.model_residual_rms)
    );
    outln!(
        "filter: cutoff {}, {} base parameters, condition number {:.3e}; wrote {}",
        id.filter
            .cutoff_hz
            .map_or("none".to_string(), |f| format!("{f:.2} Hz")),
        id.rigid,
        id.condition_number,
        path.display()
    );
    Ok(())
}

fn write_err(path: &Path, e: std::io::Error) -> CliError {
    CliError::Write {
        path: path.display().to_string(),
        source: e,
    }
}

fn write_urdf(
    model: &Model,
    args: &IdentifyArgs,
    id: &Identification,
    c: &sacm_core::identification::ConsistentResult,
    dir: &Path,
) -> Result<(), CliError> {
    let text =
        std::fs::read_to_string(&args.model).map_err(|e| write_err(Path::new(&args.model), e))?;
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
    let payload = matches!(unknowns(&args.estimate), Unknowns::Payload);
    let mut out = sacm_io::urdf_export::Identified {
        bodies: Vec::new(),
        friction,
        payload: None,
    };
    if payload {
        if let Some((b, _)) = c.bodies.first() {
            let mut p = [0.0; sacm_core::model::PARAMS_PER_BODY];
            p.copy_from_slice(&c.x[..sacm_core::model::PARAMS_PER_BODY]);
            out.payload = Some((*b, p));
        }
    } else {
        out.bodies = c.bodies.clone();
    }
    let urdf = sacm_io::urdf_export::identified_urdf(&text, &args.model, model, &out)?;
    let stem = Path::new(&args.model)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    let path = dir.join(format!("{stem}.identified.urdf"));
    std::fs::write(&path, urdf).map_err(|e| write_err(&path, e))
}
