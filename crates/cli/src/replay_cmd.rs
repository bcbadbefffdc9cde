//! `sacm replay`: a scenario's controller (its estimator and change detector) run open loop
//! over a robot log.

use std::path::PathBuf;

use clap::Args;
use sacm_core::sim::replay::{replay, ReplayReference};
use sacm_io::resolve::resolve;
use sacm_io::scenario::{load_scenario, LockSpec, DEFAULT_SCENARIO};
use serde_json::json;

use crate::identify_cmd::{arg, LogArgs};
use crate::CliError;

#[derive(Args)]
pub struct ReplayArgs {
    /// A scenario file (.toml) or a built-in name: its controller is replayed (default: the
    /// built-in default scenario).
    pub scenario: Option<String>,
    /// The arm (wins over the scenario's model): a built-in name, a .urdf or a DH .toml file.
    #[arg(long)]
    pub model: String,
    #[command(flatten)]
    pub log: LogArgs,
    /// Lock a joint at a position, JOINT=VALUE (rad or m); repeatable.
    #[arg(long = "lock", value_name = "JOINT=VALUE")]
    pub locks: Vec<String>,
    /// Override a scenario value: key.path=value (TOML syntax), repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// Where the reference comes from: log (its q_d, qd_d, qdd_d columns) or scenario (the
    /// scenario's trajectory at the log's times).
    #[arg(long, default_value = "log")]
    pub reference: String,
    /// Output directory.
    #[arg(long, default_value = "out/replay")]
    pub out: PathBuf,
}

pub fn run(args: &ReplayArgs) -> Result<(), CliError> {
    let name = args
        .scenario
        .clone()
        .unwrap_or_else(|| DEFAULT_SCENARIO.to_string());
    let mut scenario = load_scenario(&name, &args.sets)?;
    scenario.model.name = args.model.clone();
    if !args.locks.is_empty() {
        scenario.model.lock = args
            .locks
            .iter()
            .map(|s| sacm_io::parse_lock(s).map(|(joint, value)| LockSpec { joint, value }))
            .collect::<Result<_, _>>()?;
    }
    let mut resolved = resolve(&scenario)?;
    let sim = &mut resolved.simulation;
    let model = &sim.plant.model;
    let joints: Vec<(String, bool)> = model
        .joints()
        .iter()
        .map(|j| (j.name.clone(), j.kind.is_prismatic()))
        .collect();
    let log = args.log.read(model)?;
    let reference = match args.reference.as_str() {
        "log" => ReplayReference::Log,
        "scenario" => ReplayReference::Trajectory(sim.trajectory.as_mut()),
        s => return Err(arg("--reference", s, "log or scenario")),
    };
    let period = sim.cfg.control_period;
    let out = replay(sim.controller.as_mut(), &joints, &log, period, reference)
        .map_err(|e| CliError::Identify(Box::new(e)))?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| CliError::Write {
        path: dir.display().to_string(),
        source: e,
    })?;
    let kinds = |k: &str| -> Vec<f64> {
        out.events
            .iter()
            .filter(|e| e.kind == k)
            .map(|e| e.t)
            .collect()
    };
    let estimate: serde_json::Map<String, serde_json::Value> = sim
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
        "model": args.model,
        "log": args.log.log.display().to_string(),
        "samples": out.tape.len(),
        "stop": out.stop.describe(),
        "controller": sim.controller.name(),
        "switch_times": kinds("controller:switch"),
        "events": out.events.len(),
        "final_estimate": estimate,
    });
    let path = dir.join("summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&summary).expect("JSON") + "\n",
    )
    .map_err(|e| CliError::Write {
        path: path.display().to_string(),
        source: e,
    })?;
    sacm_report::write_events_json(&out.events, dir.join("events.json"))?;
    sacm_report::write_parquet(&out.tape, dir.join("timeseries.parquet"))?;
    if resolved.scenario.output.plots {
        sacm_report::plot_run(
            &out.tape,
            &out.events,
            dir,
            &format!("replay of {}", args.log.log.display()),
        )?;
    }
    outln!(
        "replay: {} ({} samples, {} events, switches at {:?}) -> {}",
        out.stop.describe(),
        out.tape.len(),
        out.events.len(),
        kinds("controller:switch"),
        dir.display()
    );
    Ok(())
}
