//! `sacm identify`: the base parameters, friction and offsets of an arm from a robot log, a
//! physically consistent fit, their held-out residuals, and the identified URDF.

use std::path::{Path, PathBuf};

use clap::Args;
use sacm_core::estimation::Unknowns;
use sacm_core::identification::{identify, IdentifyConfig, PrepareConfig};
use sacm_core::Model;
use sacm_io::identify::{
    identification_json, parse_cutoff, parse_estimate, parse_friction, parse_torque_timing,
    write_identification, Source,
};
use sacm_report::LogOptions;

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
            Some(s) => Some(parse_torque_timing(s)?),
        };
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

pub fn run(args: &IdentifyArgs) -> Result<(), CliError> {
    let model = crate::load(&args.model, &args.locks)?;
    let log = args.log.read(&model)?;
    let cfg = IdentifyConfig {
        unknowns: parse_estimate(&args.estimate),
        friction: parse_friction(&args.friction)?,
        offsets: !args.no_offsets,
        train: args.train,
        prepare: PrepareConfig {
            cutoff: parse_cutoff(&args.cutoff)?,
            order: args.order,
        },
        consistent: !args.no_consistent,
    };
    let id = identify(&model, &log, &cfg).map_err(|e| CliError::Identify(Box::new(e)))?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    let log_name = args.log.log.display().to_string();
    let source = Source {
        model: &args.model,
        log: &log_name,
        estimate: &args.estimate,
    };
    let value = identification_json(&model, &id, &source);
    let payload = matches!(cfg.unknowns, Unknowns::Payload);
    write_identification(dir, &args.model, &model, &id, &value, payload)?;
    let joints: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    sacm_report::plot_identification(&id, &joints, dir)?;
    let path = dir.join("identification.json");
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
