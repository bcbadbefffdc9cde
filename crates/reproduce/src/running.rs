//! Running the experiments: every (experiment, variant) job in parallel, each run's files
//! written to its own directory, and the figures read off it.

use std::path::Path;

use rayon::prelude::*;
use sacm_io::resolve::resolve;
use sacm_io::scenario::load_scenario;

use crate::experiments::{Exp, EXPERIMENTS};
use crate::ReproduceError;

/// What the report needs of one run.
pub(crate) struct RunResult {
    pub values: Vec<Option<f64>>,
    pub stop: String,
}

/// Runs `jobs` (experiment index, variant) in parallel into `out/<id>-<variant>`, with plots
/// when `plots`; the results in the order of `jobs`. `progress` gets each finished run's name.
pub(crate) fn run_all(
    jobs: &[(usize, &str)],
    out: &Path,
    plots: bool,
    progress: &(dyn Fn(&str) + Sync),
) -> Vec<Result<RunResult, ReproduceError>> {
    jobs.par_iter()
        .map(|&(i, v)| {
            let e = &EXPERIMENTS[i];
            let r = run_one(e, v, &out.join(format!("{}-{v}", e.id)), plots);
            progress(&format!("{} {v}", e.id));
            r
        })
        .collect()
}

fn run_one(e: &Exp, variant: &str, dir: &Path, plots: bool) -> Result<RunResult, ReproduceError> {
    let s = load_scenario(&format!("{}/{variant}", e.id), &[])?;
    let mut r = resolve(&s)?;
    let run = sacm_io::run_summary::run_resolved(&mut r, &mut |_| {})?;
    let (out, sum) = (&run.output, &run.summary);
    std::fs::create_dir_all(dir).map_err(|source| ReproduceError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let text = toml::to_string(&r.scenario).expect("scenario serialises");
    std::fs::write(dir.join("scenario.toml"), text).map_err(|source| ReproduceError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let js = &run.json;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&js).expect("json"),
    )
    .map_err(|source| ReproduceError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    sacm_report::write_events_json(&out.events, dir.join("events.json"))?;
    if plots {
        sacm_report::plot_run(
            &out.tape,
            &out.events,
            dir,
            &format!("{} ({variant})", e.id),
        )?;
    }
    Ok(RunResult {
        values: e.figures.iter().map(|(q, _)| q.read(out, sum)).collect(),
        stop: out.stop.describe(),
    })
}
