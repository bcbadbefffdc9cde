//! `sacm`: switching adaptive control of manipulators, command line.
#![allow(clippy::needless_range_loop)]

/// Writes a line to standard output. A closed pipe (`sacm model show | head -1`) ends the
/// program quietly with status 0, as the reader asked for no more; another write error is
/// reported (status 2). `println!` would panic on either.
macro_rules! outln {
    () => { $crate::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}
/// [`outln!`] without the newline.
macro_rules! out {
    ($($arg:tt)*) => { $crate::write_stdout(format_args!($($arg)*)) };
}
/// Writes a line to standard error; a write error is ignored (nowhere left to report it),
/// where `eprintln!` would panic.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod bench;
mod dynamics_cmd;
mod identify_cmd;
mod model_cmd;
mod payload_summary;
mod replay_cmd;
mod reproduce;
mod run_cmd;
mod sweep_cmd;
mod sweep_files;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "sacm",
    version,
    about = "Switching adaptive control of manipulators: simulation, models, dynamics and benchmarks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (a .toml file or a built-in name; default: the built-in default) and
    /// write its results to a directory.
    Run(run_cmd::RunArgs),
    /// Run every experiment of Sections 4.6 and 5.7 and the switching cycle, faithful and
    /// default, and write reproduction.json and REPRODUCTION.md.
    Reproduce(reproduce::ReproduceArgs),
    /// Run a sweep file: a base scenario over axes of scenario keys (grid, random or Latin
    /// hypercube), every case in parallel, resumable; results.parquet and summary.json.
    Sweep(sweep_cmd::SweepArgs),
    /// Join the folders of a sharded sweep (`sacm sweep --shard I/N`) into one table.
    SweepMerge(sweep_cmd::MergeArgs),
    /// Name the built-in scenarios.
    List,
    /// Inspect models (built-in names, .urdf files, DH .toml files).
    Model {
        #[command(subcommand)]
        command: ModelCommand,
    },
    /// Identify an arm's base parameters, friction and offsets (and a physically consistent
    /// fit) from a robot log; write identification.json, the identified URDF and plots.
    Identify(identify_cmd::IdentifyArgs),
    /// Run a scenario's controller (its estimator and change detector) open loop over a robot
    /// log: estimates, detector signal and threshold, events.
    Replay(replay_cmd::ReplayArgs),
    /// Evaluate every dynamics quantity at the states of a JSON file.
    Dynamics(dynamics_cmd::DynamicsArgs),
    /// Measure speed.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Subcommand)]
enum ModelCommand {
    /// Print joints, bodies, masses, parameter and base-parameter counts.
    Show(model_cmd::ShowArgs),
    /// Name the built-in models.
    List,
    /// Print the kinematic structure as JSON (the input of `scripts/codegen_dynamics.py`).
    Structure(model_cmd::StructureArgs),
}

#[derive(Subcommand)]
enum BenchCommand {
    /// ns per call of rnea, crba, aba, regressor, fk and jacobian (median over repetitions of
    /// one pass over N random states).
    Dynamics(bench::BenchArgs),
    /// Simulated seconds per wall second of a scenario (`real-time factor N`).
    Sim(run_cmd::BenchSimArgs),
    /// ns per control step of each adaptive law and per update of each estimator
    /// (`MODEL CASE N ns`).
    Control(bench::ControlBenchArgs),
}

/// mimalloc keeps the pages a run freed for the next (see BENCHMARKS.md, "Allocator").
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => match run_cmd::run(&a) {
            Ok(0) => Ok(()),
            Ok(code) => std::process::exit(code),
            Err(e) => Err(e),
        },
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Sweep(a) => sweep_cmd::sweep(&a),
        Command::SweepMerge(a) => sweep_cmd::merge(&a),
        Command::List => {
            run_cmd::list();
            Ok(())
        }
        Command::Bench {
            command: BenchCommand::Sim(a),
        } => run_cmd::bench(&a),
        Command::Model {
            command: ModelCommand::Show(a),
        } => model_cmd::show(&a),
        Command::Model {
            command: ModelCommand::Structure(a),
        } => model_cmd::structure(&a),
        Command::Model {
            command: ModelCommand::List,
        } => {
            model_cmd::list();
            Ok(())
        }
        Command::Dynamics(a) => dynamics_cmd::run(&a),
        Command::Identify(a) => identify_cmd::run(&a),
        Command::Replay(a) => replay_cmd::run(&a),
        Command::Bench {
            command: BenchCommand::Dynamics(a),
        } => bench::run(&a),
        Command::Bench {
            command: BenchCommand::Control(a),
        } => bench::run_control(&a),
    };
    if let Err(e) = result {
        errln!("error: {e}");
        std::process::exit(2);
    }
}

/// The body of [`outln!`] and [`out!`].
pub fn write_stdout(args: std::fmt::Arguments) {
    use std::io::Write as _;
    if let Err(e) = std::io::stdout().lock().write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        errln!("error: cannot write to standard output: {e}");
        std::process::exit(2);
    }
}

/// Errors of the command line: wrapped, not stringified, from the layers below.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Load(#[from] sacm_io::LoadError),
    #[error(transparent)]
    Model(#[from] sacm_core::ModelError),
    #[error(transparent)]
    Dynamics(#[from] sacm_core::dynamics::DynError),
    #[error(transparent)]
    Report(#[from] sacm_report::ReportError),
    #[error(transparent)]
    RunDir(#[from] sacm_io::run_dir::RunDirError),
    #[error(transparent)]
    Reproduce(#[from] sacm_reproduce::ReproduceError),
    #[error("cannot write '{path}': {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
    #[error("sweep case {id} ({sets}): {source}")]
    Case {
        id: String,
        sets: String,
        source: Box<sacm_io::LoadError>,
    },
    #[error(transparent)]
    Identify(Box<sacm_core::identification::IdentError>),
    #[error("{field} is {value}, expected {expected}")]
    Arg {
        field: String,
        value: String,
        expected: String,
    },
}

/// Loads the model named on the command line, with its locks.
pub fn load(model: &str, locks: &[String]) -> Result<sacm_core::Model, CliError> {
    let locks = locks
        .iter()
        .map(|s| sacm_io::parse_lock(s))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(sacm_io::load_model(model, &locks)?)
}
