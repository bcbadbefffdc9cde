//! `sacm replay`: a scenario's controller (its estimator and change detector) run open loop
//! over a robot log.

use std::path::PathBuf;

use clap::Args;
use sacm_io::identify::{replay_log, replay_scenario, ReplaySpec};
use sacm_io::scenario::DEFAULT_SCENARIO;

use crate::identify_cmd::LogArgs;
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
    let locks = args
        .locks
        .iter()
        .map(|s| sacm_io::parse_lock(s))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = ReplaySpec {
        scenario: &name,
        sets: &args.sets,
        model: &args.model,
        locks: &locks,
        reference: &args.reference,
    };
    let resolved = replay_scenario(&spec)?;
    let log = args.log.read(&resolved.simulation.plant.model)?;
    let log_name = args.log.log.display().to_string();
    let rep = replay_log(resolved, &log, &spec, &log_name)?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| CliError::Write {
        path: dir.display().to_string(),
        source: e,
    })?;
    let path = dir.join("summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&rep.summary).expect("JSON") + "\n",
    )
    .map_err(|e| CliError::Write {
        path: path.display().to_string(),
        source: e,
    })?;
    let out = &rep.output;
    sacm_report::write_events_json(&out.events, dir.join("events.json"))?;
    sacm_report::write_parquet(&out.tape, dir.join("timeseries.parquet"))?;
    if rep.resolved.scenario.output.plots {
        sacm_report::plot_run(
            &out.tape,
            &out.events,
            dir,
            &format!("replay of {log_name}"),
        )?;
    }
    outln!(
        "replay: {} ({} samples, {} events, switches at {}) -> {}",
        out.stop.describe(),
        out.tape.len(),
        out.events.len(),
        rep.summary["switch_times"],
        dir.display()
    );
    Ok(())
}
