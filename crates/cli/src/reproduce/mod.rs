//! `sacm reproduce`: every experiment of Sections 4.6 and 5.7 and the switching cycle, each
//! with the thesis's algorithms as written ("faithful") and with our defaults ("default"),
//! on the same trajectory, disturbance seed, torque limits and rates. Writes
//! `reproduction.json` (one row per reported figure) and `REPRODUCTION.md`.

mod experiments;
mod quantities;
mod report;
mod running;

use std::path::PathBuf;

use crate::CliError;
use experiments::EXPERIMENTS;

#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    pub out: String,
    /// The reduced form (CI): one experiment per group and no plots.
    #[arg(long)]
    pub quick: bool,
}

pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    let out = PathBuf::from(&a.out);
    let jobs: Vec<(usize, &str)> = EXPERIMENTS
        .iter()
        .enumerate()
        .filter(|(_, e)| !a.quick || e.quick)
        .flat_map(|(i, _)| [(i, "faithful"), (i, "default")])
        .collect();
    let results = running::run_all(&jobs, &out, !a.quick);
    report::write(a.quick, &out, &jobs, &results)
}
